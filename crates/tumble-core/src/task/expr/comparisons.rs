//! Prune clauses that are comparisons of variables with constants joined by `and` and `or`
//! (`joint.y < 0.2`, `foot.y > 0 and foot.vx < -0.1`, `torso_geom.contact or head_geom.contact`),
//! checked at every step without the interpreter.
//!
//! Most tasks' clauses have this shape. [`Comparisons`] holds a whole set of them as one
//! disjunction of conjunctions (each clause put in that form: an `or` of `and`s, distributed
//! where an `and` holds an `or`, as long as the form stays small) and tells whether any clause
//! holds in one loop over flat (variable, test, constant) terms: no stack, no dispatch on
//! instructions, no jumps to patch. A term gives what the interpreter's instruction gives for
//! it, bit for bit (the same comparison of the same two doubles; a boolean variable's
//! truthiness), and `and` and `or` of pure tests do not depend on the order they are taken in,
//! so the answer is the interpreter's (`proptests.rs` checks it on random clause sets, NaN
//! included).

use super::check::TNode;
use super::eval::BinOp;

/// What a term asks of its variable.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Test {
    Lt(f64),
    Le(f64),
    Gt(f64),
    Ge(f64),
    Eq(f64),
    Ne(f64),
    /// a boolean variable: non-zero and not NaN
    Truthy,
}

impl Test {
    #[inline(always)]
    fn holds(self, v: f64) -> bool {
        match self {
            Test::Lt(c) => v < c,
            Test::Le(c) => v <= c,
            Test::Gt(c) => v > c,
            Test::Ge(c) => v >= c,
            Test::Eq(c) => v == c,
            Test::Ne(c) => v != c,
            Test::Truthy => v != 0.0 && !v.is_nan(),
        }
    }

    /// `var op c`, or `c op var` turned around (`c < v` is `v > c`, NaN included).
    fn of(op: BinOp, c: f64, var_first: bool) -> Option<Test> {
        Some(match (op, var_first) {
            (BinOp::Lt, true) | (BinOp::Gt, false) => Test::Lt(c),
            (BinOp::Le, true) | (BinOp::Ge, false) => Test::Le(c),
            (BinOp::Gt, true) | (BinOp::Lt, false) => Test::Gt(c),
            (BinOp::Ge, true) | (BinOp::Le, false) => Test::Ge(c),
            (BinOp::Eq, _) => Test::Eq(c),
            (BinOp::Ne, _) => Test::Ne(c),
            _ => return None,
        })
    }
}

/// The most terms the disjunctive form of a clause set may have; a set that needs more (an
/// `and` of long `or`s multiplies out) stays with the interpreter.
const MAX_TERMS: usize = 64;

/// A set of clauses as groups of terms: the set holds when every term of some group holds.
#[derive(Clone, Debug)]
pub(crate) struct Comparisons {
    /// group after group; `last` marks each group's last term
    terms: Box<[Term]>,
}

#[derive(Clone, Copy, Debug)]
struct Term {
    var: u32,
    test: Test,
    last: bool,
}

/// One conjunction: its terms.
type Group = Vec<(u32, Test)>;

/// The disjunctive form of `n` (its groups), or None when `n` is not made of comparisons of a
/// variable with a constant, boolean variables, `and` and `or`, or its form grows too large.
fn groups(n: &TNode) -> Option<Vec<Group>> {
    Some(match n {
        TNode::BoolVar(i) => vec![vec![(*i, Test::Truthy)]],
        TNode::Bin(op, a, b) => match (&**a, &**b) {
            (TNode::Var(i), TNode::Num(c)) => vec![vec![(*i, Test::of(*op, *c, true)?)]],
            (TNode::Num(c), TNode::Var(i)) => vec![vec![(*i, Test::of(*op, *c, false)?)]],
            _ => return None,
        },
        TNode::Or(a, b) => {
            let mut g = groups(a)?;
            g.extend(groups(b)?);
            g
        }
        TNode::And(a, b) => {
            let (ga, gb) = (groups(a)?, groups(b)?);
            if ga.len() * gb.len() > MAX_TERMS {
                return None;
            }
            let mut out = Vec::with_capacity(ga.len() * gb.len());
            for x in &ga {
                for y in &gb {
                    out.push(x.iter().chain(y).copied().collect());
                }
            }
            out
        }
        _ => return None,
    })
}

impl Comparisons {
    /// The clause set `trees` (each a boolean tree) as comparisons, when every clause has that
    /// shape; None when any does not, or when there are none.
    pub(crate) fn of(trees: &[&TNode]) -> Option<Comparisons> {
        let mut all: Vec<Group> = Vec::new();
        for t in trees {
            all.extend(groups(t)?);
        }
        let size: usize = all.iter().map(Vec::len).sum();
        if all.is_empty() || size > MAX_TERMS {
            return None;
        }
        let mut terms = Vec::with_capacity(size);
        for g in all {
            let n = g.len();
            terms.extend(g.into_iter().enumerate().map(|(k, (var, test))| Term { var, test, last: k + 1 == n }));
        }
        Some(Comparisons { terms: terms.into_boxed_slice() })
    }

    /// Whether any clause holds, with `vars[i]` the value of variable i (NaN beyond the end,
    /// as the interpreter reads it).
    // not inlined: the check it replaces (the evaluator's) stays as small as it was for the
    // clause sets that do not take this path
    #[inline(never)]
    pub(crate) fn any(&self, vars: &[f64]) -> bool {
        let mut holds = true;
        for t in self.terms.iter() {
            holds = holds && t.test.holds(vars.get(t.var as usize).copied().unwrap_or(f64::NAN));
            if t.last {
                if holds {
                    return true;
                }
                holds = true;
            }
        }
        false
    }

    /// Whether some clause is a conjunction of several terms (else each is one comparison).
    pub(crate) fn joins_terms(&self) -> bool {
        self.terms.iter().any(|t| !t.last)
    }

    /// The number of groups (conjunctions) and of terms.
    #[cfg(test)]
    pub(crate) fn shape(&self) -> (usize, usize) {
        (self.terms.iter().filter(|t| t.last).count(), self.terms.len())
    }
}
