//! The compiled form: a flat postfix bytecode for a stack machine whose top of stack lives in a
//! register. Operands that are variables or constants are fused into the instruction that uses
//! them (`foot.y < 0.2` is one instruction). Evaluation allocates nothing: the value stack is a
//! fixed-size array on the native stack, sized from the depth computed at compile time.
//!
//! A subexpression that occurs more than once in a program (a task's lets are expanded where
//! they are used: `landed` in five clauses, `turn` inside it and beside it) is computed once per
//! run, when it is first reached, and read back after that: lazily, so that a short-circuit that
//! skips it still skips it, and with the same instructions on the same values, so the result is
//! the same to the bit. Several programs can be generated as one with one output each
//! ([`Outputs`]: a task's feedback terms), sharing those values.

use super::check::TNode;

/// A one-argument operation. `Not` works on 0.0 / 1.0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum UnOp {
    Neg,
    Abs,
    Sqrt,
    Sin,
    Cos,
    Tan,
    Exp,
    Log,
    Sign,
    Floor,
    /// `x ^ 2`
    Square,
    Not,
}

/// A two-argument operation. Comparisons give 0.0 / 1.0.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(crate) enum BinOp {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Min,
    Max,
    Atan2,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
}

#[inline(always)]
fn b2f(b: bool) -> f64 {
    if b {
        1.0
    } else {
        0.0
    }
}

/// `sign(x)`: -1, 0 or 1; `sign(-0) = -0`, `sign(NaN) = NaN`.
#[inline]
pub(crate) fn sign(x: f64) -> f64 {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else {
        x
    }
}

/// `a ^ b`: `a * a` when `b` is exactly 2 (fast and correctly rounded; it agrees with `pow` on
/// every special value), else libm's `pow`.
#[inline]
pub(crate) fn pow(a: f64, b: f64) -> f64 {
    if b == 2.0 {
        a * a
    } else {
        libm::pow(a, b)
    }
}

/// `clamp(x, lo, hi)`: `lo` if `x < lo`, else `hi` if `x > hi`, else `x` (so NaN stays NaN; never
/// panics, unlike `f64::clamp`).
#[inline]
pub(crate) fn clamp(x: f64, lo: f64, hi: f64) -> f64 {
    if x < lo {
        lo
    } else if x > hi {
        hi
    } else {
        x
    }
}

// The transcendental functions come from the `libm` crate (pure Rust, the same bits on every
// platform), never the platform's libm through std; sqrt, abs, floor, min and max are exact in
// IEEE arithmetic. Constant folding calls these same `apply`s, so folded and evaluated agree.
impl UnOp {
    #[inline(always)]
    pub(crate) fn apply(self, a: f64) -> f64 {
        match self {
            UnOp::Neg => -a,
            UnOp::Abs => a.abs(),
            UnOp::Sqrt => a.sqrt(),
            UnOp::Sin => libm::sin(a),
            UnOp::Cos => libm::cos(a),
            UnOp::Tan => libm::tan(a),
            UnOp::Exp => libm::exp(a),
            UnOp::Log => libm::log(a),
            UnOp::Sign => sign(a),
            UnOp::Floor => a.floor(),
            UnOp::Square => a * a,
            UnOp::Not => b2f(a == 0.0),
        }
    }
}

impl BinOp {
    #[inline(always)]
    pub(crate) fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            BinOp::Add => a + b,
            BinOp::Sub => a - b,
            BinOp::Mul => a * b,
            BinOp::Div => a / b,
            BinOp::Pow => pow(a, b),
            BinOp::Min => a.min(b),
            BinOp::Max => a.max(b),
            BinOp::Atan2 => libm::atan2(a, b),
            BinOp::Lt => b2f(a < b),
            BinOp::Le => b2f(a <= b),
            BinOp::Gt => b2f(a > b),
            BinOp::Ge => b2f(a >= b),
            BinOp::Eq => b2f(a == b),
            BinOp::Ne => b2f(a != b),
        }
    }

    pub(crate) fn is_comparison(self) -> bool {
        matches!(
            self,
            BinOp::Lt | BinOp::Le | BinOp::Gt | BinOp::Ge | BinOp::Eq | BinOp::Ne
        )
    }
}

/// One instruction. `acc` is the top of the stack; "push v" stores `acc` in the array and sets
/// `acc = v`; "pop" moves the array's last value back into `acc`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Instr {
    /// push c
    Const(f64),
    /// push vars[i]
    Var(u32),
    /// push truthiness of vars[i] as 0.0 / 1.0
    BoolVar(u32),
    /// push vars[i] op c
    VarConst(BinOp, u32, f64),
    /// push vars[i] op vars[j]
    VarVar(BinOp, u32, u32),
    /// acc = op(acc)
    Un(UnOp),
    /// b = acc; pop; acc = acc op b
    Bin(BinOp),
    /// acc = acc op c
    BinConst(BinOp, f64),
    /// acc = c op acc
    ConstBin(BinOp, f64),
    /// acc = acc op vars[i]
    BinVar(BinOp, u32),
    /// acc = vars[i] op acc
    VarBin(BinOp, u32),
    /// hi = acc, lo, x below it: acc = clamp(x, lo, hi), two pops
    Clamp,
    /// if acc is false jump (keeping it) else pop
    AndJump(u32),
    /// if acc is true jump (keeping it) else pop
    OrJump(u32),
    /// v = vars[i] op c; if v is true, push v and jump, else go on (a whole `x < c or ...`
    /// operand and its jump in one instruction)
    OrIf(BinOp, u32, f64, u32),
    /// v = vars[i] op c; if v is false, push v and jump, else go on
    AndIf(BinOp, u32, f64, u32),
    /// c = acc; pop; if c is false jump
    JumpIfFalse(u32),
    Jump(u32),
    /// if the repeated subexpression `slot` was computed in this run, push its value and jump
    /// past its code (to its `Store`'s successor); else go on into its code
    Memo(u32, u32),
    /// the subexpression `slot` is `acc`: keep it for the rest of the run
    Store(u32),
    /// out[k] = acc; pop (the end of one output of an [`Outputs`])
    Emit(u32),
}

/// Most repeated subexpressions one program keeps (a bit each in a `u64`); further ones are
/// computed where they occur.
pub(crate) const MAX_MEMO: usize = 64;

/// A repeated subexpression is kept only when its code is at least this long: a shorter one is
/// as quick to compute again as to read back.
const MEMO_MIN_LEN: usize = 3;

/// Deepest value stack a program may need; deeper programs are refused at compile time.
pub(crate) const MAX_STACK: usize = 256;

/// Generated code and what running it needs.
#[derive(Clone, Debug)]
struct Code {
    code: Box<[Instr]>,
    /// Largest number of values live at once (the array size needed).
    stack: usize,
    /// Repeated subexpressions kept (memo slots).
    memo: usize,
}

impl Code {
    fn generate(roots: &[&TNode], emit: bool) -> Result<Code, String> {
        let mut g = Gen {
            code: Vec::new(),
            depth: 0,
            max: 0,
            memo: Memo::of(roots),
        };
        for (k, root) in roots.iter().enumerate() {
            g.gen(root);
            if emit {
                g.emit(Instr::Emit(k as u32));
                g.depth -= 1;
            }
        }
        debug_assert_eq!(g.depth, usize::from(!emit));
        if g.max > MAX_STACK {
            return Err(format!(
                "expression is too complex (it needs {} stack slots, the limit is {MAX_STACK})",
                g.max
            ));
        }
        Ok(Code {
            code: g.code.into_boxed_slice(),
            stack: g.max,
            memo: g.memo.slots,
        })
    }

    #[inline]
    fn run<T: Tracer>(&self, vars: &[f64], out: &mut [f64], t: &mut T) -> f64 {
        match (self.stack, self.memo) {
            (0..=4, 0) => exec::<4, 0, T>(&self.code, vars, out, t),
            (5..=8, 0) => exec::<8, 0, T>(&self.code, vars, out, t),
            (9..=16, 0) => exec::<16, 0, T>(&self.code, vars, out, t),
            (17..=64, 0) => exec::<64, 0, T>(&self.code, vars, out, t),
            (_, 0) => exec::<MAX_STACK, 0, T>(&self.code, vars, out, t),
            (0..=8, 1..=8) => exec::<8, 8, T>(&self.code, vars, out, t),
            (9..=16, 1..=8) => exec::<16, 8, T>(&self.code, vars, out, t),
            (0..=16, _) => exec::<16, MAX_MEMO, T>(&self.code, vars, out, t),
            (17..=64, _) => exec::<64, MAX_MEMO, T>(&self.code, vars, out, t),
            _ => exec::<MAX_STACK, MAX_MEMO, T>(&self.code, vars, out, t),
        }
    }
}

#[derive(Clone, Debug)]
pub(crate) struct Program {
    code: Code,
    /// the checked tree it was generated from (for `any`)
    tree: std::sync::Arc<TNode>,
}

/// Several programs generated as one: each leaves its value in its own output, and a
/// subexpression they share is computed once a run.
#[derive(Clone, Debug)]
pub(crate) struct Outputs {
    code: Code,
    n: usize,
}

impl Outputs {
    pub(crate) fn of(programs: &[&Program]) -> Outputs {
        let roots: Vec<&TNode> = programs.iter().map(|p| &*p.tree).collect();
        Outputs {
            // each output starts at depth 0, as in its own program: the deepest's stack is enough
            code: Code::generate(&roots, true).expect("programs that fit the stack fit it together"),
            n: programs.len(),
        }
    }

    /// How many values a run writes.
    pub(crate) fn len(&self) -> usize {
        self.n
    }

    /// Runs every program, `out[k]` the k-th's value (`out` at least [`Outputs::len`] long).
    #[inline]
    pub(crate) fn run(&self, vars: &[f64], out: &mut [f64]) {
        assert!(out.len() >= self.n, "{} outputs into {}", self.n, out.len());
        self.code.run(vars, out, &mut NoTrace);
    }
}

/// Observes evaluation (for tests); the no-op implementation compiles away.
pub(crate) trait Tracer {
    #[inline(always)]
    fn step(&mut self, _pc: usize) {}
    #[inline(always)]
    fn read(&mut self, _var: u32) {}
}

pub(crate) struct NoTrace;
impl Tracer for NoTrace {}

#[inline(always)]
fn load<T: Tracer>(vars: &[f64], i: u32, t: &mut T) -> f64 {
    t.read(i);
    match vars.get(i as usize) {
        Some(&v) => v,
        None => f64::NAN,
    }
}

#[inline(always)]
fn truthy(v: f64) -> f64 {
    b2f(v != 0.0 && !v.is_nan())
}

impl Program {
    /// Generates code for a checked, folded tree.
    pub(crate) fn generate(node: &TNode) -> Result<Program, String> {
        Ok(Program {
            code: Code::generate(&[node], false)?,
            tree: std::sync::Arc::new(node.clone()),
        })
    }

    /// One program that is true when any of `programs` is (each read as `value != 0.0`):
    /// `p1 or p2 or ...` generated as one `or` chain from their trees, so that the chains
    /// inside them join it (`a < 0 or b < 0` in one clause and `c < 0` in another are three
    /// fused comparisons). It runs one interpreter loop where the programs run one each, and
    /// stops at the first operand that holds. `None` for no programs.
    pub(crate) fn any(programs: &[&Program]) -> Option<Program> {
        let (first, rest) = programs.split_first()?;
        let tree = rest.iter().fold(TNode::clone(&first.tree), |acc, p| TNode::Or(Box::new(acc), Box::new(TNode::clone(&p.tree))));
        // every operand of the joined chain starts at depth 0, as in its own program, so the
        // deepest program's stack is enough and the only refusal cannot happen
        Some(Program::generate(&tree).expect("programs that fit the stack fit it joined"))
    }

    pub(crate) fn len(&self) -> usize {
        self.code.code.len()
    }

    /// Repeated subexpressions the program computes once a run.
    pub(crate) fn memo_slots(&self) -> usize {
        self.code.memo
    }

    /// The typed tree the program was generated from.
    pub(crate) fn tree(&self) -> &TNode {
        &self.tree
    }

    pub(crate) fn constant(&self) -> Option<f64> {
        match *self.code.code {
            [Instr::Const(c)] => Some(c),
            _ => None,
        }
    }

    #[cfg(test)]
    pub(crate) fn code(&self) -> &[Instr] {
        &self.code.code
    }

    #[cfg(test)]
    pub(crate) fn stack(&self) -> usize {
        self.code.stack
    }

    #[inline]
    pub(crate) fn run(&self, vars: &[f64]) -> f64 {
        // the commonest clause, `p.y < 0.2`, without the interpreter's set-up (the same
        // arithmetic as its VarConst instruction)
        if let [Instr::VarConst(op, i, c)] = *self.code.code {
            return op.apply(load(vars, i, &mut NoTrace), c);
        }
        self.run_traced(vars, &mut NoTrace)
    }

    #[inline]
    pub(crate) fn run_traced<T: Tracer>(&self, vars: &[f64], t: &mut T) -> f64 {
        self.code.run(vars, &mut [], t)
    }
}

/// The interpreter. `N >= stack` and `M >= memo` are guaranteed by `Code::generate`; jumps only
/// go forward to instruction boundaries, so the loop ends.
fn exec<const N: usize, const M: usize, T: Tracer>(code: &[Instr], vars: &[f64], out: &mut [f64], t: &mut T) -> f64 {
    let mut st = [0.0f64; N];
    let mut sp = 0usize;
    let mut acc = 0.0f64;
    let mut pc = 0usize;
    let mut memo = [0.0f64; M];
    // bit k: memo[k] holds subexpression k's value for this run
    let mut known = 0u64;
    while let Some(&ins) = code.get(pc) {
        t.step(pc);
        pc += 1;
        match ins {
            Instr::Const(c) => {
                st[sp] = acc;
                sp += 1;
                acc = c;
            }
            Instr::Var(i) => {
                st[sp] = acc;
                sp += 1;
                acc = load(vars, i, t);
            }
            Instr::BoolVar(i) => {
                st[sp] = acc;
                sp += 1;
                acc = truthy(load(vars, i, t));
            }
            Instr::VarConst(op, i, c) => {
                st[sp] = acc;
                sp += 1;
                acc = op.apply(load(vars, i, t), c);
            }
            Instr::VarVar(op, i, j) => {
                st[sp] = acc;
                sp += 1;
                let a = load(vars, i, t);
                acc = op.apply(a, load(vars, j, t));
            }
            Instr::Un(op) => acc = op.apply(acc),
            Instr::Bin(op) => {
                sp -= 1;
                acc = op.apply(st[sp], acc);
            }
            Instr::BinConst(op, c) => acc = op.apply(acc, c),
            Instr::ConstBin(op, c) => acc = op.apply(c, acc),
            Instr::BinVar(op, i) => acc = op.apply(acc, load(vars, i, t)),
            Instr::VarBin(op, i) => acc = op.apply(load(vars, i, t), acc),
            Instr::Clamp => {
                sp -= 2;
                acc = clamp(st[sp], st[sp + 1], acc);
            }
            Instr::AndJump(to) => {
                if acc == 0.0 {
                    pc = to as usize;
                } else {
                    sp -= 1;
                    acc = st[sp];
                }
            }
            Instr::OrJump(to) => {
                if acc != 0.0 {
                    pc = to as usize;
                } else {
                    sp -= 1;
                    acc = st[sp];
                }
            }
            Instr::OrIf(op, i, c, to) => {
                let v = op.apply(load(vars, i, t), c);
                if v != 0.0 {
                    st[sp] = acc;
                    sp += 1;
                    acc = v;
                    pc = to as usize;
                }
            }
            Instr::AndIf(op, i, c, to) => {
                let v = op.apply(load(vars, i, t), c);
                if v == 0.0 {
                    st[sp] = acc;
                    sp += 1;
                    acc = v;
                    pc = to as usize;
                }
            }
            Instr::JumpIfFalse(to) => {
                let c = acc;
                sp -= 1;
                acc = st[sp];
                if c == 0.0 {
                    pc = to as usize;
                }
            }
            Instr::Jump(to) => pc = to as usize,
            Instr::Memo(k, to) => {
                if known & (1u64 << k) != 0 {
                    st[sp] = acc;
                    sp += 1;
                    acc = memo[k as usize];
                    pc = to as usize;
                }
            }
            Instr::Store(k) => {
                memo[k as usize] = acc;
                known |= 1u64 << k;
            }
            Instr::Emit(k) => {
                out[k as usize] = acc;
                sp -= 1;
                acc = st[sp];
            }
        }
    }
    acc
}

/// The operands of a chain of `and` (or of `or`), left to right, through any nesting of the
/// same operation but a kept subexpression's (an operand of its own, computed once).
fn chain<'n>(n: &'n TNode, is_and: bool, memo: &Memo, out: &mut Vec<&'n TNode>) {
    match n {
        TNode::And(a, b) if is_and => {
            operand(a, is_and, memo, out);
            operand(b, is_and, memo, out);
        }
        TNode::Or(a, b) if !is_and => {
            operand(a, is_and, memo, out);
            operand(b, is_and, memo, out);
        }
        _ => out.push(n),
    }
}

fn operand<'n>(n: &'n TNode, is_and: bool, memo: &Memo, out: &mut Vec<&'n TNode>) {
    match memo.slot(n) {
        Some(_) => out.push(n),
        None => chain(n, is_and, memo, out),
    }
}

/// Which subtrees of a program are kept once computed: those whose shape (operations, variables
/// and constants to the bit) occurs more than once, not counting inside a repeat of a larger
/// one, and whose code is [`MEMO_MIN_LEN`] instructions or more. Nodes are known by their
/// address: the trees are borrowed for the whole generation.
#[derive(Default)]
struct Memo {
    /// node address -> slot
    at: std::collections::HashMap<usize, u32>,
    slots: usize,
}

impl Memo {
    fn of(roots: &[&TNode]) -> Memo {
        use std::collections::HashMap;
        // every node's shape as a number: equal numbers, equal subtrees
        let mut shapes: HashMap<(u8, u64, u32, u32, u32), u32> = HashMap::new();
        let mut id_of: HashMap<usize, u32> = HashMap::new();
        fn intern(n: &TNode, shapes: &mut HashMap<(u8, u64, u32, u32, u32), u32>, id_of: &mut HashMap<usize, u32>) -> u32 {
            let mut kid = |c: &TNode| intern(c, shapes, id_of);
            let key = match n {
                TNode::Num(c) => (0, c.to_bits(), 0, 0, 0),
                TNode::Bool(b) => (1, *b as u64, 0, 0, 0),
                TNode::Var(i) => (2, *i as u64, 0, 0, 0),
                TNode::BoolVar(i) => (3, *i as u64, 0, 0, 0),
                TNode::Un(op, a) => (4, *op as u64, kid(a), 0, 0),
                TNode::Bin(op, a, b) => {
                    let (a, b) = (kid(a), kid(b));
                    (5, *op as u64, a, b, 0)
                }
                TNode::Clamp(a, b, c) => {
                    let (a, b, c) = (kid(a), kid(b), kid(c));
                    (6, 0, a, b, c)
                }
                TNode::And(a, b) => {
                    let (a, b) = (kid(a), kid(b));
                    (7, 0, a, b, 0)
                }
                TNode::Or(a, b) => {
                    let (a, b) = (kid(a), kid(b));
                    (8, 0, a, b, 0)
                }
                TNode::If(a, b, c) => {
                    let (a, b, c) = (kid(a), kid(b), kid(c));
                    (9, 0, a, b, c)
                }
            };
            let next = shapes.len() as u32;
            let id = *shapes.entry(key).or_insert(next);
            id_of.insert(n as *const TNode as usize, id);
            id
        }
        for r in roots {
            intern(r, &mut shapes, &mut id_of);
        }
        // occurrences, in the order code is generated; a repeat's inside is not walked again
        let mut count: HashMap<u32, (usize, &TNode)> = HashMap::new();
        let mut order: Vec<u32> = Vec::new();
        fn walk<'n>(n: &'n TNode, id_of: &HashMap<usize, u32>, count: &mut HashMap<u32, (usize, &'n TNode)>, order: &mut Vec<u32>) {
            let id = id_of[&(n as *const TNode as usize)];
            let e = count.entry(id).or_insert_with(|| {
                order.push(id);
                (0, n)
            });
            e.0 += 1;
            if e.0 > 1 {
                return;
            }
            match n {
                TNode::Num(_) | TNode::Bool(_) | TNode::Var(_) | TNode::BoolVar(_) => {}
                TNode::Un(_, a) => walk(a, id_of, count, order),
                TNode::Bin(_, a, b) | TNode::And(a, b) | TNode::Or(a, b) => {
                    walk(a, id_of, count, order);
                    walk(b, id_of, count, order);
                }
                TNode::Clamp(a, b, c) | TNode::If(a, b, c) => {
                    walk(a, id_of, count, order);
                    walk(b, id_of, count, order);
                    walk(c, id_of, count, order);
                }
            }
        }
        for r in roots {
            walk(r, &id_of, &mut count, &mut order);
        }
        let mut slot_of: HashMap<u32, u32> = HashMap::new();
        for id in order {
            let (n, node) = count[&id];
            if n < 2 || slot_of.len() >= MAX_MEMO {
                continue;
            }
            let mut g = Gen { code: Vec::new(), depth: 0, max: 0, memo: Memo::default() };
            g.gen(node);
            if g.code.len() >= MEMO_MIN_LEN {
                slot_of.insert(id, slot_of.len() as u32);
            }
        }
        let at = id_of.into_iter().filter_map(|(addr, id)| slot_of.get(&id).map(|&k| (addr, k))).collect();
        Memo { at, slots: slot_of.len() }
    }

    fn slot(&self, n: &TNode) -> Option<u32> {
        if self.slots == 0 {
            return None;
        }
        self.at.get(&(n as *const TNode as usize)).copied()
    }
}

struct Gen {
    code: Vec<Instr>,
    /// Values live now / at most.
    depth: usize,
    max: usize,
    memo: Memo,
}

impl Gen {
    fn push(&mut self, ins: Instr) {
        self.code.push(ins);
        self.depth += 1;
        self.max = self.max.max(self.depth);
    }

    fn emit(&mut self, ins: Instr) {
        self.code.push(ins);
    }

    fn here(&self) -> u32 {
        self.code.len() as u32
    }

    fn patch(&mut self, at: usize) {
        let to = self.here();
        match &mut self.code[at] {
            Instr::AndJump(t)
            | Instr::OrJump(t)
            | Instr::OrIf(_, _, _, t)
            | Instr::AndIf(_, _, _, t)
            | Instr::JumpIfFalse(t)
            | Instr::Jump(t)
            | Instr::Memo(_, t) => *t = to,
            other => unreachable!("patching {other:?}"),
        }
    }

    fn gen(&mut self, n: &TNode) {
        match self.memo.slot(n) {
            Some(k) => {
                // computed at most once a run: on a repeat the value is pushed and its code
                // skipped (one value more, as its code would leave)
                let at = self.code.len();
                self.emit(Instr::Memo(k, 0));
                self.max = self.max.max(self.depth + 1);
                self.gen_node(n);
                self.emit(Instr::Store(k));
                self.patch(at);
            }
            None => self.gen_node(n),
        }
    }

    fn gen_node(&mut self, n: &TNode) {
        match n {
            TNode::Num(c) => self.push(Instr::Const(*c)),
            TNode::Bool(b) => self.push(Instr::Const(b2f(*b))),
            TNode::Var(i) => self.push(Instr::Var(*i)),
            TNode::BoolVar(i) => self.push(Instr::BoolVar(*i)),
            TNode::Un(op, a) => {
                self.gen(a);
                self.emit(Instr::Un(*op));
            }
            TNode::Bin(op, a, b) => match (&**a, &**b) {
                (TNode::Var(i), TNode::Num(c)) => self.push(Instr::VarConst(*op, *i, *c)),
                (TNode::Var(i), TNode::Var(j)) => self.push(Instr::VarVar(*op, *i, *j)),
                (_, TNode::Num(c)) => {
                    self.gen(a);
                    self.emit(Instr::BinConst(*op, *c));
                }
                (_, TNode::Var(j)) => {
                    self.gen(a);
                    self.emit(Instr::BinVar(*op, *j));
                }
                (TNode::Num(c), _) => {
                    self.gen(b);
                    self.emit(Instr::ConstBin(*op, *c));
                }
                (TNode::Var(i), _) => {
                    self.gen(b);
                    self.emit(Instr::VarBin(*op, *i));
                }
                _ => {
                    self.gen(a);
                    self.gen(b);
                    self.emit(Instr::Bin(*op));
                    self.depth -= 1;
                }
            },
            TNode::Clamp(x, lo, hi) => {
                self.gen(x);
                self.gen(lo);
                self.gen(hi);
                self.emit(Instr::Clamp);
                self.depth -= 2;
            }
            TNode::And(..) | TNode::Or(..) => {
                // `a or b or c`, however nested, as one chain: every operand but the last
                // followed by a jump to the chain's end, which keeps the first true (`or`) or
                // false (`and`) value; a comparison of a variable with a constant and its jump
                // are one instruction. (The same value as nesting: the first operand that
                // decides, else the last.)
                let is_and = matches!(n, TNode::And(..));
                let mut operands = Vec::new();
                chain(n, is_and, &self.memo, &mut operands);
                let (last, rest) = operands.split_last().expect("a chain has two operands");
                let mut jumps = Vec::with_capacity(rest.len());
                for &op in rest {
                    match *op {
                        TNode::Bin(bop, ref x, ref c) if matches!((&**x, &**c), (TNode::Var(_), TNode::Num(_))) => {
                            let (&TNode::Var(i), &TNode::Num(c)) = (&**x, &**c) else { unreachable!() };
                            jumps.push(self.code.len());
                            self.emit(if is_and { Instr::AndIf(bop, i, c, 0) } else { Instr::OrIf(bop, i, c, 0) });
                            // it pushes one value only when it jumps
                            self.max = self.max.max(self.depth + 1);
                        }
                        _ => {
                            self.gen(op);
                            jumps.push(self.code.len());
                            self.emit(if is_and { Instr::AndJump(0) } else { Instr::OrJump(0) });
                            self.depth -= 1;
                        }
                    }
                }
                self.gen(last);
                for j in jumps {
                    self.patch(j);
                }
            }
            TNode::If(c, a, b) => {
                self.gen(c);
                let j_else = self.code.len();
                self.emit(Instr::JumpIfFalse(0));
                self.depth -= 1;
                self.gen(a);
                let j_end = self.code.len();
                self.emit(Instr::Jump(0));
                self.depth -= 1;
                self.patch(j_else);
                self.gen(b);
                self.patch(j_end);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn pow_of_two_is_a_square() {
        for x in [
            3.0,
            -3.0,
            0.1,
            1e200,
            -0.0,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ] {
            assert_eq!(pow(x, 2.0).to_bits(), libm::pow(x, 2.0).to_bits(), "{x}");
            assert_eq!(UnOp::Square.apply(x).to_bits(), pow(x, 2.0).to_bits());
        }
        assert!(pow(f64::NAN, 2.0).is_nan());
        assert_eq!(pow(2.0, 0.5), 2f64.sqrt());
        assert!(pow(-8.0, 1.0 / 3.0).is_nan());
    }

    #[test]
    fn sign_and_clamp() {
        assert_eq!(sign(3.0), 1.0);
        assert_eq!(sign(-0.1), -1.0);
        assert_eq!(sign(0.0).to_bits(), 0.0f64.to_bits());
        assert_eq!(sign(-0.0).to_bits(), (-0.0f64).to_bits());
        assert!(sign(f64::NAN).is_nan());
        assert_eq!(sign(f64::NEG_INFINITY), -1.0);
        assert_eq!(clamp(5.0, 0.0, 1.0), 1.0);
        assert_eq!(clamp(-5.0, 0.0, 1.0), 0.0);
        assert_eq!(clamp(0.25, 0.0, 1.0), 0.25);
        assert!(clamp(f64::NAN, 0.0, 1.0).is_nan());
        // Reversed bounds do not panic.
        assert_eq!(clamp(0.5, 1.0, 0.0), 1.0);
    }

    #[test]
    fn hand_written_program() {
        // (x + 1) * y with x = vars[0], y = vars[1]
        let p = Program {
            code: Code {
                code: vec![
                    Instr::VarConst(BinOp::Add, 0, 1.0),
                    Instr::BinVar(BinOp::Mul, 1),
                ]
                .into(),
                stack: 1,
                memo: 0,
            },
            tree: std::sync::Arc::new(TNode::Num(0.0)),
        };
        assert_eq!(p.run(&[2.0, 3.0]), 9.0);
        // Missing variables read as NaN rather than panicking.
        assert!(p.run(&[]).is_nan());
    }

    #[test]
    fn truthiness_of_bool_vars() {
        assert_eq!(truthy(1.0), 1.0);
        assert_eq!(truthy(0.0), 0.0);
        assert_eq!(truthy(-0.0), 0.0);
        assert_eq!(truthy(2.0), 1.0);
        assert_eq!(truthy(f64::NAN), 0.0);
    }
}
