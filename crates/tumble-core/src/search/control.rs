//! External control of a running plan: an interrupt flag and a progress callback, shared by
//! every planner.

use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

use super::Progress;

/// Progress callback: return `false` to interrupt the plan.
pub type ProgressFn<'a> = dyn FnMut(&Progress) -> bool + 'a;

/// External control of a running plan: an interrupt flag and a progress callback.
pub struct Control<'a> {
    /// Checked before every trial; when set, the plan ends `Interrupted`.
    pub interrupt: Option<Arc<AtomicBool>>,
    /// Called about every `progress_interval` of wall time and once at the end.
    pub progress: Option<&'a mut ProgressFn<'a>>,
    pub progress_interval: Duration,
    /// When the callback was last called (or the first tick came).
    last_report: Option<Instant>,
}

impl Default for Control<'_> {
    fn default() -> Self {
        Control {
            interrupt: None,
            progress: None,
            progress_interval: Duration::from_millis(100),
            last_report: None,
        }
    }
}

impl<'a> Control<'a> {
    /// No interrupt flag, no callback.
    pub fn new() -> Self {
        Self::default()
    }

    pub fn with_interrupt(mut self, flag: Arc<AtomicBool>) -> Self {
        self.interrupt = Some(flag);
        self
    }

    pub fn with_progress(mut self, callback: &'a mut ProgressFn<'a>) -> Self {
        self.progress = Some(callback);
        self
    }

    pub fn with_progress_interval(mut self, interval: Duration) -> Self {
        self.progress_interval = interval;
        self
    }

    /// Whether the interrupt flag is set.
    pub fn interrupted(&self) -> bool {
        self.interrupt
            .as_ref()
            .is_some_and(|f| f.load(Ordering::Relaxed))
    }

    /// Called by a planner after each trial: calls the callback when `progress_interval` has
    /// passed since the last call (the first tick starts the clock); `false` when the callback
    /// asks to stop.
    pub fn tick(&mut self, progress: impl FnOnce() -> Progress) -> bool {
        let Some(callback) = self.progress.as_mut() else {
            return true;
        };
        let now = Instant::now();
        let last = *self.last_report.get_or_insert(now);
        if now.duration_since(last) < self.progress_interval {
            return true;
        }
        self.last_report = Some(now);
        callback(&progress())
    }

    /// Called by a planner once when its plan has ended.
    pub fn end(&mut self, progress: &Progress) {
        if let Some(callback) = self.progress.as_mut() {
            callback(progress);
        }
    }
}
