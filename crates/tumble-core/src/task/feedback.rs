//! `[feedback]`: state feedback inside a stage. The paper's input is open loop for a whole
//! stage: servo targets held (or, with `[search] ramp`, ramped) while the stage runs. A task may
//! add to a joint's target, at every step, an expression of the state the step starts from:
//!
//! ```toml
//! [feedback]
//! ankle = "if(landed, 2 * (com.x - mid_foot) + 0.5 * com.vx, 0)"
//! ```
//!
//! the balance feedback of SIMBICON (Yin, Loken and van de Panne 2007: a target plus gains
//! times the centre of mass's offset and velocity), written in the task language. The search
//! still draws one input per stage; the feedback makes each input a small controller, so that
//! a stage can answer what happens inside it (a landing, a push) instead of only at its end.
//!
//! The moved target is clipped to the joint's input range (`[inputs]`), or to its limits when it
//! takes no input. An offset of exactly 0, or one that is not a finite number, leaves the
//! stage's target as it is, so a feedback gated off (`if(cond, ..., 0)`) changes nothing. The
//! states keep the stage's own targets as the targets in force: a ramping task's next stage
//! ramps from them, not from where the feedback moved them.
//!
//! On an imported MuJoCo model (natively: MuJoCo's own `rollout` takes a whole stage's controls
//! at once) the offset is in MuJoCo's angle, as the model's `[inputs]` are.

use super::expr::{Expr, ExprSet};
use super::vars::Needs;

/// One joint's feedback: its target moves by `scale` times `expr`, clipped to `[lo, hi]`.
#[derive(Debug, Clone)]
pub struct FeedbackTerm {
    /// the joint (an index into the figure's joints)
    pub joint: usize,
    pub expr: Expr,
    /// 1, or an imported MuJoCo joint's sign: the expression is in MuJoCo's angle, the target
    /// in the figure's coordinate (`qpos = qpos0 + sign (q - offset)`)
    pub scale: f64,
    pub lo: f64,
    pub hi: f64,
}

/// A task's `[feedback]`: the terms in file order and the variables they read.
#[derive(Debug, Clone)]
pub struct Feedback {
    pub terms: Vec<FeedbackTerm>,
    pub needs: Needs,
    /// the terms' expressions as one pass, which computes the lets they share once a step
    all: ExprSet,
}

impl Feedback {
    pub fn new(terms: Vec<FeedbackTerm>, needs: Needs) -> Feedback {
        let all = ExprSet::new(&terms.iter().map(|t| &t.expr).collect::<Vec<_>>());
        Feedback { terms, needs, all }
    }

    /// The targets to hold for one step: `nominal` (the stage's, one per joint) moved by each
    /// term's value at `vals` (the state's variables, filled for `needs`), into `out`.
    #[inline]
    pub fn apply(&self, nominal: &[f64], vals: &[f64], out: &mut Vec<f64>) {
        out.clear();
        out.extend_from_slice(nominal);
        // the terms' values go past the targets, then move them
        let n = nominal.len();
        out.resize(n + self.terms.len(), 0.0);
        let (targets, offsets) = out.split_at_mut(n);
        self.all.eval(vals, offsets);
        for (t, &d) in self.terms.iter().zip(offsets.iter()) {
            if d != 0.0 && d.is_finite() {
                targets[t.joint] = (nominal[t.joint] + t.scale * d).clamp(t.lo, t.hi);
            }
        }
        out.truncate(n);
    }
}
