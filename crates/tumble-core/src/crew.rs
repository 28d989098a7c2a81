//! A crew of threads kept between batches of short work, for the parallel search.
//!
//! The parallel search hands its threads a batch of stages every few hundred microseconds (16
//! acrobot stages are about 0.3 ms of work). A thread pool whose idle threads sleep (rayon's)
//! must wake them for every batch, and on this project's machines that cost about 30 us a batch,
//! a tenth of the work. A crew's helpers spin for a while after a batch, waiting for the next
//! one, and only then sleep; the calling thread works as one of the crew instead of waiting.
//!
//! [`Crew::run`] runs `work(k)` once for each member `k` in `0..size` (the caller is member 0) and
//! returns when every member has returned: like [`std::thread::scope`], it borrows what it
//! likes, since nothing it is given outlives the call.
use std::panic::{catch_unwind, resume_unwind, AssertUnwindSafe};
use std::sync::atomic::{AtomicBool, AtomicU64, AtomicUsize, Ordering};
use std::sync::{Arc, Condvar, Mutex};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

/// How long an idle helper waits awake before it sleeps: spinning for `SPIN`, then yielding
/// its core to any other thread that wants it until `AWAKE`. The search's work between two
/// batches (choosing and drawing, inserting the children) is tens of microseconds.
const SPIN: Duration = Duration::from_micros(50);
const AWAKE: Duration = Duration::from_millis(1);

/// The cores this process may run on (1 when the system cannot say).
pub fn cores() -> usize {
    static CORES: std::sync::OnceLock<usize> = std::sync::OnceLock::new();
    *CORES.get_or_init(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
}

/// The work of one batch, its lifetime erased (see [`Crew::run`] for why that is sound).
#[derive(Clone, Copy)]
struct Work(*const (dyn Fn(usize) + Sync + 'static));

// SAFETY: the pointee is `Sync`, and `Crew::run` keeps it alive until every helper is done with it.
unsafe impl Send for Work {}

struct Shared {
    /// bumped for every batch; a helper runs a batch when it sees a new value
    batch: AtomicU64,
    work: Mutex<Option<Work>>,
    /// helpers still working on the current batch
    busy: AtomicUsize,
    /// a helper's work panicked in the current batch
    panicked: AtomicBool,
    stop: AtomicBool,
    /// helpers asleep (or about to be) on `wake`
    sleepers: AtomicUsize,
    lock: Mutex<()>,
    wake: Condvar,
}

/// The caller and `size - 1` helper threads.
pub struct Crew {
    shared: Arc<Shared>,
    helpers: Vec<JoinHandle<()>>,
}

impl Crew {
    /// A crew of `size` members (at least 1): the caller and `size - 1` threads; `None` when
    /// the system will not start them (those started are stopped again).
    pub fn new(size: usize) -> Option<Crew> {
        let shared = Arc::new(Shared {
            batch: AtomicU64::new(0),
            work: Mutex::new(None),
            busy: AtomicUsize::new(0),
            panicked: AtomicBool::new(false),
            stop: AtomicBool::new(false),
            sleepers: AtomicUsize::new(0),
            lock: Mutex::new(()),
            wake: Condvar::new(),
        });
        let mut crew = Crew { shared, helpers: Vec::new() };
        for k in 1..size.max(1) {
            let shared = Arc::clone(&crew.shared);
            // on failure the crew's drop stops the helpers already started
            let helper = std::thread::Builder::new().name(format!("tumble-crew-{k}")).spawn(move || helper(&shared, k)).ok()?;
            crew.helpers.push(helper);
        }
        Some(crew)
    }

    /// The members: the caller and the helpers.
    pub fn size(&self) -> usize {
        self.helpers.len() + 1
    }

    /// `work(k)` on every member `k` at once, the caller's `work(0)` on this thread; returns
    /// when all have returned. A panic in any member's work is raised here, after every
    /// member has stopped.
    pub fn run(&mut self, work: &(dyn Fn(usize) + Sync)) {
        let shared = &*self.shared;
        let helpers = self.helpers.len();
        if helpers > 0 {
            // SAFETY: only the lifetime is erased. The helpers call the pointer only while
            // `busy` counts them, and this function does not return, nor unwind, before `busy`
            // is back at 0 (the guard below waits in its drop); `&mut self` keeps another
            // `run` from replacing the work meanwhile.
            let erased: *const (dyn Fn(usize) + Sync + '_) = work;
            let erased: *const (dyn Fn(usize) + Sync + 'static) = unsafe { std::mem::transmute(erased) };
            *shared.work.lock().unwrap_or_else(|e| e.into_inner()) = Some(Work(erased));
            shared.panicked.store(false, Ordering::Relaxed);
            shared.busy.store(helpers, Ordering::SeqCst);
            shared.batch.fetch_add(1, Ordering::SeqCst);
            if shared.sleepers.load(Ordering::SeqCst) > 0 {
                let _held = shared.lock.lock().unwrap_or_else(|e| e.into_inner());
                shared.wake.notify_all();
            }
        }
        let wait = WaitForHelpers(shared);
        work(0);
        drop(wait);
        if shared.panicked.load(Ordering::Acquire) {
            resume_unwind(Box::new("a thread of the parallel search panicked"));
        }
    }
}

/// Waits, when dropped (also while the caller's own work unwinds), until no helper works.
struct WaitForHelpers<'a>(&'a Shared);

impl Drop for WaitForHelpers<'_> {
    fn drop(&mut self) {
        // a helper still on its last stage finishes within microseconds, unless it lost its
        // core to another process: then give the core away rather than spin against it
        let since = Instant::now();
        let mut spins = 0u32;
        while self.0.busy.load(Ordering::Acquire) > 0 {
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(64) || since.elapsed() < SPIN {
                std::hint::spin_loop();
            } else {
                std::thread::yield_now();
            }
        }
        *self.0.work.lock().unwrap_or_else(|e| e.into_inner()) = None;
    }
}

impl Drop for Crew {
    fn drop(&mut self) {
        self.shared.stop.store(true, Ordering::SeqCst);
        {
            let _held = self.shared.lock.lock().unwrap_or_else(|e| e.into_inner());
            self.shared.wake.notify_all();
        }
        for h in self.helpers.drain(..) {
            let _ = h.join();
        }
    }
}

fn helper(shared: &Shared, k: usize) {
    let mut seen = 0u64;
    loop {
        let since = Instant::now();
        let mut spins = 0u32;
        loop {
            if shared.stop.load(Ordering::Acquire) {
                return;
            }
            let now = shared.batch.load(Ordering::Acquire);
            if now != seen {
                seen = now;
                break;
            }
            spins = spins.wrapping_add(1);
            if !spins.is_multiple_of(64) {
                std::hint::spin_loop();
                continue;
            }
            let waited = since.elapsed();
            if waited < SPIN {
                continue;
            }
            if waited < AWAKE {
                std::thread::yield_now();
                continue;
            }
            // asleep until the next batch: counted first, so that `run` wakes us if it posts
            // the batch after our check below
            let mut held = shared.lock.lock().unwrap_or_else(|e| e.into_inner());
            shared.sleepers.fetch_add(1, Ordering::SeqCst);
            while shared.batch.load(Ordering::SeqCst) == seen && !shared.stop.load(Ordering::SeqCst) {
                held = shared.wake.wait(held).unwrap_or_else(|e| e.into_inner());
            }
            shared.sleepers.fetch_sub(1, Ordering::SeqCst);
        }
        let work = *shared.work.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(Work(work)) = work {
            // SAFETY: `run` keeps the work alive until `busy` is 0, which this helper's
            // decrement below is part of
            let work = unsafe { &*work };
            if let Err(payload) = catch_unwind(AssertUnwindSafe(|| work(k))) {
                shared.panicked.store(true, Ordering::Release);
                // not dropped: a payload whose drop panicked would end this thread before it
                // told `run` it is done
                std::mem::forget(payload);
            }
        }
        shared.busy.fetch_sub(1, Ordering::AcqRel);
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::sync::atomic::AtomicU32;

    #[test]
    fn every_member_runs_each_batch_once_and_borrows_are_safe() {
        let mut crew = Crew::new(3).expect("threads");
        assert_eq!(crew.size(), 3);
        for round in 0..2_000u32 {
            let counts: Vec<AtomicU32> = (0..3).map(|_| AtomicU32::new(0)).collect();
            let local = [round; 3];
            crew.run(&|k| {
                counts[k].fetch_add(local[k] + 1, Ordering::Relaxed);
            });
            for c in &counts {
                assert_eq!(c.load(Ordering::Relaxed), round + 1);
            }
            if round % 500 == 0 {
                // let the helpers fall asleep, so that waking them is tested too
                std::thread::sleep(AWAKE * 3);
            }
        }
    }

    #[test]
    fn a_helper_panic_is_raised_by_run_and_the_crew_goes_on() {
        let mut crew = Crew::new(2).expect("threads");
        let r = catch_unwind(AssertUnwindSafe(|| crew.run(&|k| assert_ne!(k, 1, "member 1 fails"))));
        assert!(r.is_err());
        let n = AtomicU32::new(0);
        crew.run(&|_| {
            n.fetch_add(1, Ordering::Relaxed);
        });
        assert_eq!(n.load(Ordering::Relaxed), 2);
    }

    #[test]
    fn a_panic_whose_payload_panics_when_dropped_does_not_stop_the_crew() {
        struct Bomb;
        impl Drop for Bomb {
            fn drop(&mut self) {
                panic!("the payload's own drop");
            }
        }
        // on a thread of its own, so that a crew that hangs fails the test instead
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let mut crew = Crew::new(2).expect("threads");
            let r = catch_unwind(AssertUnwindSafe(|| {
                crew.run(&|k| {
                    if k == 1 {
                        std::panic::panic_any(Bomb);
                    }
                })
            }));
            let n = AtomicU32::new(0);
            crew.run(&|_| {
                n.fetch_add(1, Ordering::Relaxed);
            });
            let _ = tx.send((r.is_err(), n.load(Ordering::Relaxed)));
        });
        assert_eq!(rx.recv_timeout(Duration::from_secs(60)), Ok((true, 2)));
    }

    #[test]
    fn a_crew_of_one_is_the_caller() {
        let mut crew = Crew::new(1).expect("threads");
        let here = std::thread::current().id();
        crew.run(&|k| {
            assert_eq!(k, 0);
            assert_eq!(std::thread::current().id(), here);
        });
    }
}
