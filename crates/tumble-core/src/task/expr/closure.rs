//! The fast form of a compiled expression: the checked, folded tree as nested closures, each
//! operation chosen when the expression is compiled (`p.y < 0.2` is one closure that loads
//! `vars[i]` and compares it with 0.2), so that evaluating it dispatches once per node where the
//! bytecode interpreter dispatches on the instruction and again on its operation. Prune clauses
//! are evaluated at every simulated step, so this is most of their cost.
//!
//! Every closure computes exactly what the bytecode computes (the same `apply` functions and the
//! same short-circuits, down to which operand's value `and` and `or` return), so the two forms
//! agree bit for bit; the bytecode stays for tracing and for the tests that read code.

use std::fmt;
use std::sync::Arc;

use super::check::TNode;
use super::eval::{clamp, pow, sign, BinOp, UnOp};

type Fun = dyn Fn(&[f64]) -> f64 + Send + Sync;

/// A compiled expression as closures; cheap to clone.
#[derive(Clone)]
pub(crate) struct Closure(Arc<Fun>);

impl fmt::Debug for Closure {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str("Closure")
    }
}

impl Closure {
    #[inline]
    pub(crate) fn run(&self, vars: &[f64]) -> f64 {
        (self.0)(vars)
    }

    /// `e1 or e2 or ...` of already built closures: the first value that is not 0.0 (NaN
    /// included), else the last value, as the joined bytecode of `Program::any` gives.
    pub(crate) fn any(parts: Vec<Closure>) -> Closure {
        match parts.len() {
            1 => parts.into_iter().next().expect("one part"),
            _ => Closure(Arc::new(move |v| {
                let mut x = 0.0;
                for p in &parts {
                    x = p.run(v);
                    if x != 0.0 {
                        return x;
                    }
                }
                x
            })),
        }
    }

    pub(crate) fn build(n: &TNode) -> Closure {
        Closure(build(n))
    }
}

#[inline(always)]
fn ld(vars: &[f64], i: u32) -> f64 {
    match vars.get(i as usize) {
        Some(&v) => v,
        None => f64::NAN,
    }
}

#[inline(always)]
fn b2f(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

fn arc<F: Fn(&[f64]) -> f64 + Send + Sync + 'static>(f: F) -> Arc<Fun> {
    Arc::new(f)
}

fn build(n: &TNode) -> Arc<Fun> {
    match n {
        &TNode::Num(c) => arc(move |_| c),
        &TNode::Bool(b) => {
            let c = b2f(b);
            arc(move |_| c)
        }
        &TNode::Var(i) => arc(move |v| ld(v, i)),
        &TNode::BoolVar(i) => arc(move |v| {
            let x = ld(v, i);
            b2f(x != 0.0 && !x.is_nan())
        }),
        TNode::Un(op, a) => un(*op, a),
        TNode::Bin(op, a, b) => bin(*op, a, b),
        TNode::Clamp(x, lo, hi) => {
            let (x, lo, hi) = (build(x), build(lo), build(hi));
            arc(move |v| clamp(x(v), lo(v), hi(v)))
        }
        TNode::And(a, b) => {
            let (a, b) = (build(a), build(b));
            arc(move |v| {
                let x = a(v);
                if x == 0.0 {
                    x
                } else {
                    b(v)
                }
            })
        }
        TNode::Or(a, b) => {
            let (a, b) = (build(a), build(b));
            arc(move |v| {
                let x = a(v);
                if x != 0.0 {
                    x
                } else {
                    b(v)
                }
            })
        }
        TNode::If(c, a, b) => {
            let (c, a, b) = (build(c), build(a), build(b));
            arc(move |v| if c(v) == 0.0 { b(v) } else { a(v) })
        }
    }
}

fn un_with<F: Fn(f64) -> f64 + Send + Sync + Copy + 'static>(f: F, a: &TNode) -> Arc<Fun> {
    match *a {
        TNode::Var(i) => arc(move |v| f(ld(v, i))),
        _ => {
            let a = build(a);
            arc(move |v| f(a(v)))
        }
    }
}

fn un(op: UnOp, a: &TNode) -> Arc<Fun> {
    match op {
        UnOp::Neg => un_with(|x| -x, a),
        UnOp::Abs => un_with(f64::abs, a),
        UnOp::Sqrt => un_with(f64::sqrt, a),
        UnOp::Sign => un_with(sign, a),
        UnOp::Floor => un_with(f64::floor, a),
        UnOp::Square => un_with(|x| x * x, a),
        UnOp::Not => un_with(|x| b2f(x == 0.0), a),
        // the transcendental ones cost far more than a dispatch
        _ => un_with(move |x| op.apply(x), a),
    }
}

fn bin_with<F: Fn(f64, f64) -> f64 + Send + Sync + Copy + 'static>(f: F, a: &TNode, b: &TNode) -> Arc<Fun> {
    match (a, b) {
        (&TNode::Var(i), &TNode::Num(c)) => arc(move |v| f(ld(v, i), c)),
        (&TNode::Var(i), &TNode::Var(j)) => arc(move |v| f(ld(v, i), ld(v, j))),
        (_, &TNode::Num(c)) => {
            let a = build(a);
            arc(move |v| f(a(v), c))
        }
        (_, &TNode::Var(j)) => {
            let a = build(a);
            arc(move |v| f(a(v), ld(v, j)))
        }
        (&TNode::Num(c), _) => {
            let b = build(b);
            arc(move |v| f(c, b(v)))
        }
        (&TNode::Var(i), _) => {
            let b = build(b);
            arc(move |v| f(ld(v, i), b(v)))
        }
        _ => {
            let (a, b) = (build(a), build(b));
            arc(move |v| f(a(v), b(v)))
        }
    }
}

fn bin(op: BinOp, a: &TNode, b: &TNode) -> Arc<Fun> {
    match op {
        BinOp::Add => bin_with(|x, y| x + y, a, b),
        BinOp::Sub => bin_with(|x, y| x - y, a, b),
        BinOp::Mul => bin_with(|x, y| x * y, a, b),
        BinOp::Div => bin_with(|x, y| x / y, a, b),
        BinOp::Pow => bin_with(pow, a, b),
        BinOp::Min => bin_with(f64::min, a, b),
        BinOp::Max => bin_with(f64::max, a, b),
        BinOp::Atan2 => bin_with(libm::atan2, a, b),
        BinOp::Lt => bin_with(|x, y| b2f(x < y), a, b),
        BinOp::Le => bin_with(|x, y| b2f(x <= y), a, b),
        BinOp::Gt => bin_with(|x, y| b2f(x > y), a, b),
        BinOp::Ge => bin_with(|x, y| b2f(x >= y), a, b),
        BinOp::Eq => bin_with(|x, y| b2f(x == y), a, b),
        BinOp::Ne => bin_with(|x, y| b2f(x != y), a, b),
    }
}
