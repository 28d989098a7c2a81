//! Property tests: random well-typed expressions printed two ways (fully parenthesised, and with
//! only the parentheses the precedence rules need) must parse to the same tree and evaluate
//! bit-for-bit like a plain recursive reference evaluator; arbitrary input never panics.

use proptest::prelude::*;
use proptest::sample::select;

use super::*;

/// Schema of the generated expressions: four numbers then two booleans.
const NUM_VARS: &[&str] = &["x", "y", "z", "a.vx"];
const BOOL_VARS: &[&str] = &["p", "q"];

fn schema() -> Schema {
    let mut s = Schema::new();
    for n in NUM_VARS {
        s.add(n, Ty::Num);
    }
    for n in BOOL_VARS {
        s.add(n, Ty::Bool);
    }
    s
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Add,
    Sub,
    Mul,
    Div,
    Pow,
    Lt,
    Le,
    Gt,
    Ge,
    Eq,
    Ne,
    And,
    Or,
}

impl Op {
    fn symbol(self) -> &'static str {
        match self {
            Op::Add => "+",
            Op::Sub => "-",
            Op::Mul => "*",
            Op::Div => "/",
            Op::Pow => "^",
            Op::Lt => "<",
            Op::Le => "<=",
            Op::Gt => ">",
            Op::Ge => ">=",
            Op::Eq => "==",
            Op::Ne => "!=",
            Op::And => "and",
            Op::Or => "or",
        }
    }

    /// Precedence level, low to high, as documented in docs/expressions.md.
    fn prec(self) -> u8 {
        match self {
            Op::Or => 1,
            Op::And => 2,
            Op::Lt | Op::Le | Op::Gt | Op::Ge | Op::Eq | Op::Ne => 4,
            Op::Add | Op::Sub => 5,
            Op::Mul | Op::Div => 6,
            Op::Pow => 8,
        }
    }
}

/// A generated expression (well-typed by construction).
#[derive(Clone, Debug)]
enum R {
    Num(f64),
    Pi,
    True,
    False,
    Var(usize),
    BoolVar(usize),
    Neg(Box<R>),
    Plus(Box<R>),
    Not(Box<R>),
    Bin(Op, Box<R>, Box<R>),
    Call(&'static str, Vec<R>),
}

const NOT_PREC: u8 = 3;
const UNARY_PREC: u8 = 7;
const ATOM_PREC: u8 = 9;

impl R {
    fn prec(&self) -> u8 {
        match self {
            R::Not(_) => NOT_PREC,
            R::Neg(_) | R::Plus(_) => UNARY_PREC,
            R::Bin(op, _, _) => op.prec(),
            _ => ATOM_PREC,
        }
    }

    fn atom(&self) -> Option<String> {
        Some(match self {
            R::Num(v) => format!("{v:?}"),
            R::Pi => "pi".into(),
            R::True => "true".into(),
            R::False => "false".into(),
            R::Var(i) => NUM_VARS[*i].into(),
            R::BoolVar(i) => BOOL_VARS[*i].into(),
            _ => return None,
        })
    }

    /// Fully parenthesised, in the same form as `Ast`'s Display.
    fn full(&self) -> String {
        if let Some(a) = self.atom() {
            return a;
        }
        match self {
            R::Neg(a) => format!("(-{})", a.full()),
            R::Plus(a) => format!("(+{})", a.full()),
            R::Not(a) => format!("(not {})", a.full()),
            R::Bin(op, a, b) => format!("({} {} {})", a.full(), op.symbol(), b.full()),
            R::Call(f, args) => {
                format!(
                    "{f}({})",
                    args.iter().map(R::full).collect::<Vec<_>>().join(", ")
                )
            }
            _ => unreachable!(),
        }
    }

    /// With only the parentheses precedence requires; `alt` picks the `&& || !` spellings.
    fn minimal(&self, alt: bool) -> String {
        if let Some(a) = self.atom() {
            return a;
        }
        let wrap = |r: &R, min: u8| {
            let s = r.minimal(alt);
            if r.prec() < min {
                format!("({s})")
            } else {
                s
            }
        };
        match self {
            R::Neg(a) => format!("-{}", wrap(a, UNARY_PREC)),
            R::Plus(a) => format!("+{}", wrap(a, UNARY_PREC)),
            R::Not(a) if alt => format!("!{}", wrap(a, NOT_PREC)),
            R::Not(a) => format!("not {}", wrap(a, NOT_PREC)),
            R::Bin(op, a, b) => {
                let p = op.prec();
                let (lmin, rmin) = match op {
                    // Right-associative; the right operand may be a unary minus.
                    Op::Pow => (p + 1, UNARY_PREC),
                    // Non-associative.
                    Op::Lt | Op::Le | Op::Gt | Op::Ge | Op::Eq | Op::Ne => (p + 1, p + 1),
                    _ => (p, p + 1),
                };
                let sym = match op {
                    Op::And if alt => "&&",
                    Op::Or if alt => "||",
                    _ => op.symbol(),
                };
                format!("{} {sym} {}", wrap(a, lmin), wrap(b, rmin))
            }
            R::Call(f, args) => {
                format!(
                    "{f}({})",
                    args.iter()
                        .map(|a| a.minimal(alt))
                        .collect::<Vec<_>>()
                        .join(",")
                )
            }
            _ => unreachable!(),
        }
    }

    fn collect_vars(&self, out: &mut Vec<usize>) {
        match self {
            R::Var(i) => out.push(*i),
            R::BoolVar(i) => out.push(NUM_VARS.len() + i),
            R::Neg(a) | R::Plus(a) | R::Not(a) => a.collect_vars(out),
            R::Bin(_, a, b) => {
                a.collect_vars(out);
                b.collect_vars(out);
            }
            R::Call(_, args) => args.iter().for_each(|a| a.collect_vars(out)),
            _ => {}
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum V {
    N(f64),
    B(bool),
}

impl V {
    fn n(self) -> f64 {
        match self {
            V::N(x) => x,
            V::B(_) => panic!("ill-typed: boolean where a number is needed"),
        }
    }
    fn b(self) -> bool {
        match self {
            V::B(x) => x,
            V::N(_) => panic!("ill-typed: number where a boolean is needed"),
        }
    }
}

/// The reference semantics, written out independently of the compiler.
fn reference(r: &R, nums: &[f64], bools: &[bool]) -> V {
    let ev = |r: &R| reference(r, nums, bools);
    match r {
        R::Num(v) => V::N(*v),
        R::Pi => V::N(std::f64::consts::PI),
        R::True => V::B(true),
        R::False => V::B(false),
        R::Var(i) => V::N(nums[*i]),
        R::BoolVar(i) => V::B(bools[*i]),
        R::Neg(a) => V::N(-ev(a).n()),
        R::Plus(a) => V::N(ev(a).n()),
        R::Not(a) => V::B(!ev(a).b()),
        R::Bin(Op::And, a, b) => V::B(ev(a).b() && ev(b).b()),
        R::Bin(Op::Or, a, b) => V::B(ev(a).b() || ev(b).b()),
        R::Bin(op, a, b) => match (ev(a), ev(b)) {
            (V::B(x), V::B(y)) => match op {
                Op::Eq => V::B(x == y),
                Op::Ne => V::B(x != y),
                _ => panic!("ill-typed"),
            },
            (V::N(x), V::N(y)) => match op {
                Op::Add => V::N(x + y),
                Op::Sub => V::N(x - y),
                Op::Mul => V::N(x * y),
                Op::Div => V::N(x / y),
                // Documented: an exponent of exactly 2 squares.
                Op::Pow => V::N(if y == 2.0 { x * x } else { libm::pow(x, y) }),
                Op::Lt => V::B(x < y),
                Op::Le => V::B(x <= y),
                Op::Gt => V::B(x > y),
                Op::Ge => V::B(x >= y),
                Op::Eq => V::B(x == y),
                Op::Ne => V::B(x != y),
                Op::And | Op::Or => unreachable!(),
            },
            _ => panic!("ill-typed"),
        },
        R::Call(f, args) => {
            let a: Vec<V> = args.iter().map(ev).collect();
            let x = || a[0].n();
            V::N(match *f {
                "abs" => x().abs(),
                "sqrt" => x().sqrt(),
                "sin" => libm::sin(x()),
                "cos" => libm::cos(x()),
                "tan" => libm::tan(x()),
                "exp" => libm::exp(x()),
                "log" => libm::log(x()),
                "floor" => x().floor(),
                "sign" => {
                    let v = x();
                    if v > 0.0 {
                        1.0
                    } else if v < 0.0 {
                        -1.0
                    } else {
                        v
                    }
                }
                "atan2" => libm::atan2(x(), a[1].n()),
                "min" => a[1..].iter().fold(x(), |m, v| m.min(v.n())),
                "max" => a[1..].iter().fold(x(), |m, v| m.max(v.n())),
                "clamp" => {
                    let (v, lo, hi) = (x(), a[1].n(), a[2].n());
                    if v < lo {
                        lo
                    } else if v > hi {
                        hi
                    } else {
                        v
                    }
                }
                "if" => return if a[0].b() { a[1] } else { a[2] },
                other => panic!("no function {other}"),
            })
        }
    }
}

fn literal() -> impl Strategy<Value = f64> {
    prop_oneof![
        select(vec![
            0.0, 0.5, 1.0, 2.0, 3.0, 10.0, 1e-3, 250.0, 0.1, 1e300, 5e-324
        ]),
        0.0..100.0f64,
    ]
}

fn num_leaf() -> BoxedStrategy<R> {
    prop_oneof![
        3 => literal().prop_map(R::Num),
        1 => Just(R::Pi),
        4 => (0..NUM_VARS.len()).prop_map(R::Var),
    ]
    .boxed()
}

fn bool_leaf() -> BoxedStrategy<R> {
    prop_oneof![
        1 => Just(R::True),
        1 => Just(R::False),
        3 => (0..BOOL_VARS.len()).prop_map(R::BoolVar),
    ]
    .boxed()
}

/// (number, boolean) expression strategies of nesting up to `depth`.
fn exprs(depth: usize) -> (BoxedStrategy<R>, BoxedStrategy<R>) {
    let (mut n, mut b) = (num_leaf(), bool_leaf());
    for _ in 0..depth {
        let (n0, b0) = (n.clone(), b.clone());
        let bx = Box::new;
        let num = prop_oneof![
            3 => n0.clone(),
            6 => (select(vec![Op::Add, Op::Sub, Op::Mul, Op::Div, Op::Pow]), n0.clone(), n0.clone())
                .prop_map(move |(op, a, c)| R::Bin(op, bx(a), bx(c))),
            2 => n0.clone().prop_map(|a| R::Neg(Box::new(a))),
            1 => n0.clone().prop_map(|a| R::Plus(Box::new(a))),
            3 => (
                select(vec!["abs", "sqrt", "sin", "cos", "tan", "exp", "log", "sign", "floor"]),
                n0.clone()
            )
                .prop_map(|(f, a)| R::Call(f, vec![a])),
            1 => (n0.clone(), n0.clone()).prop_map(|(a, c)| R::Call("atan2", vec![a, c])),
            2 => (select(vec!["min", "max"]), prop::collection::vec(n0.clone(), 2..=4))
                .prop_map(|(f, args)| R::Call(f, args)),
            1 => (n0.clone(), n0.clone(), n0.clone()).prop_map(|(a, c, d)| R::Call("clamp", vec![a, c, d])),
            1 => (b0.clone(), n0.clone(), n0.clone()).prop_map(|(c, a, d)| R::Call("if", vec![c, a, d])),
        ];
        let boolean = prop_oneof![
            2 => b0.clone(),
            5 => (select(vec![Op::Lt, Op::Le, Op::Gt, Op::Ge, Op::Eq, Op::Ne]), n0.clone(), n0.clone())
                .prop_map(|(op, a, c)| R::Bin(op, Box::new(a), Box::new(c))),
            1 => (select(vec![Op::Eq, Op::Ne]), b0.clone(), b0.clone())
                .prop_map(|(op, a, c)| R::Bin(op, Box::new(a), Box::new(c))),
            4 => (select(vec![Op::And, Op::Or]), b0.clone(), b0.clone())
                .prop_map(|(op, a, c)| R::Bin(op, Box::new(a), Box::new(c))),
            2 => b0.clone().prop_map(|a| R::Not(Box::new(a))),
            1 => (b0.clone(), b0.clone(), b0).prop_map(|(c, a, d)| R::Call("if", vec![c, a, d])),
        ];
        n = num.boxed();
        b = boolean.boxed();
    }
    (n, b)
}

/// A prune clause's usual shape: comparisons of a variable with a literal (either way round)
/// and boolean variables, joined by `and` and `or` to nesting `depth`.
fn clause(depth: usize) -> BoxedStrategy<R> {
    let cmp = select(vec![Op::Lt, Op::Le, Op::Gt, Op::Ge, Op::Eq, Op::Ne]);
    let var = (0..NUM_VARS.len()).prop_map(R::Var);
    let lit = prop_oneof![literal().prop_map(R::Num), literal().prop_map(|c| R::Neg(Box::new(R::Num(c))))];
    let mut b = prop_oneof![
        3 => (cmp.clone(), var.clone(), lit.clone()).prop_map(|(op, v, c)| R::Bin(op, Box::new(v), Box::new(c))),
        1 => (cmp, lit, var).prop_map(|(op, c, v)| R::Bin(op, Box::new(c), Box::new(v))),
        1 => (0..BOOL_VARS.len()).prop_map(R::BoolVar),
    ]
    .boxed();
    for _ in 0..depth {
        let b0 = b.clone();
        b = prop_oneof![
            2 => b0.clone(),
            3 => (select(vec![Op::And, Op::Or]), b0.clone(), b0).prop_map(|(op, a, c)| R::Bin(op, Box::new(a), Box::new(c))),
        ]
        .boxed();
    }
    b
}

fn typed_expr() -> impl Strategy<Value = (R, Ty)> {
    let (n, b) = exprs(4);
    prop_oneof![n.prop_map(|r| (r, Ty::Num)), b.prop_map(|r| (r, Ty::Bool))]
}

fn num_value() -> impl Strategy<Value = f64> {
    prop_oneof![
        select(vec![
            0.0,
            -0.0,
            1.0,
            -1.0,
            0.5,
            2.0,
            -2.5,
            f64::NAN,
            f64::INFINITY,
            f64::NEG_INFINITY,
            1e-300,
            1e300
        ]),
        -100.0..100.0f64,
    ]
}

fn same(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

fn values(nums: &[f64], bools: &[bool]) -> Vec<f64> {
    nums.iter()
        .copied()
        .chain(bools.iter().map(|&b| if b { 1.0 } else { 0.0 }))
        .collect()
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(256))]

    #[test]
    fn printed_expressions_reparse_and_match_the_reference(
        (r, ty) in typed_expr(),
        nums in prop::collection::vec(num_value(), NUM_VARS.len()),
        bools in prop::collection::vec(any::<bool>(), BOOL_VARS.len()),
        alt in any::<bool>(),
    ) {
        let full = r.full();
        let minimal = r.minimal(alt);
        // Both spellings parse to the same tree, whose Display is the full form.
        let parsed_full = parse(&full).map_err(|e| TestCaseError::fail(format!("{full}: {e}")))?;
        prop_assert_eq!(parsed_full.to_string(), full.clone());
        let parsed_min = parse(&minimal).map_err(|e| TestCaseError::fail(format!("{minimal}: {e}")))?;
        prop_assert_eq!(parsed_min.to_string(), full.clone(), "minimal form: {}", minimal);

        let c = Compiler::new(&schema());
        let e = match c.compile(&minimal, ty) {
            Ok(e) => e,
            // The only refusal of a well-typed expression: clamp with constant bounds reversed.
            Err(err) => {
                prop_assert!(err.message.starts_with("'clamp': the lower bound"), "{}: {}", minimal, err);
                return Ok(());
            }
        };
        prop_assert_eq!(e.ty(), ty);
        let vars = values(&nums, &bools);
        let want = reference(&r, &nums, &bools);
        match want {
            V::N(w) => {
                let got = e.eval_num(&vars);
                prop_assert!(same(got, w), "{}: got {:?}, want {:?}", minimal, got, w);
            }
            V::B(w) => {
                prop_assert_eq!(e.eval_bool(&vars), w, "{}", minimal);
                prop_assert_eq!(e.eval_num(&vars), if w { 1.0 } else { 0.0 });
            }
        }
        // The full form compiles to the same program.
        let e_full = c.compile(&full, ty).unwrap();
        // (Compared through Debug so that NaN constants compare equal.)
        prop_assert_eq!(format!("{:?}", e_full.program().code()), format!("{:?}", e.program().code()));

        // used_vars: sorted, unique, only variables the expression names, and sufficient:
        // poisoning every other variable with NaN changes nothing.
        let used: Vec<usize> = e.used_vars().iter().map(|v| v.0).collect();
        let mut named = Vec::new();
        r.collect_vars(&mut named);
        prop_assert!(used.windows(2).all(|w| w[0] < w[1]));
        prop_assert!(used.iter().all(|u| named.contains(u)));
        let mut poisoned = vec![f64::NAN; vars.len()];
        for &u in &used {
            poisoned[u] = vars[u];
        }
        prop_assert!(same(e.eval_num(&poisoned), e.eval_num(&vars)), "{}", minimal);
    }

    #[test]
    fn the_same_expression_through_a_let(
        (r, ty) in typed_expr(),
        nums in prop::collection::vec(num_value(), NUM_VARS.len()),
        bools in prop::collection::vec(any::<bool>(), BOOL_VARS.len()),
    ) {
        let mut c = Compiler::new(&schema());
        if c.define_let("sub", &r.minimal(false)).is_err() {
            return Ok(());
        }
        let use_src = if ty == Ty::Num { "if(true, sub, 0)" } else { "sub and true" };
        let e = c.compile(use_src, ty).unwrap();
        let direct = Compiler::new(&schema()).compile(&r.full(), ty).unwrap();
        let vars = values(&nums, &bools);
        prop_assert!(same(e.eval_num(&vars), direct.eval_num(&vars)));
        prop_assert_eq!(e.used_vars(), direct.used_vars());
    }

    #[test]
    fn lets_read_many_times_agree_with_the_reference(
        r1 in exprs(3).0,
        r2 in exprs(3).0,
        r3 in exprs(3).1,
        nums in prop::collection::vec(num_value(), NUM_VARS.len()),
        bools in prop::collection::vec(any::<bool>(), BOOL_VARS.len()),
    ) {
        let mut c = Compiler::new(&schema());
        let lets = [("u", r1.minimal(false)), ("w", format!("({}) + u", r2.minimal(false))), ("k", r3.minimal(false))];
        for (name, src) in &lets {
            if c.define_let(name, src).is_err() {
                return Ok(());
            }
        }
        // every let read more than once, some only on one side of a branch or a short circuit
        let srcs = ["if((k and u > 0) or w < u, u * w, u - w) + u", "if(k, w, 0) - w * u", "u"];
        let es: Vec<Expr> = srcs.iter().map(|s| c.compile(s, Ty::Num).unwrap()).collect();
        let (u, k) = (reference(&r1, &nums, &bools).n(), reference(&r3, &nums, &bools).b());
        let w = reference(&r2, &nums, &bools).n() + u;
        let want = [(if (k && u > 0.0) || w < u { u * w } else { u - w }) + u, (if k { w } else { 0.0 }) - w * u, u];
        let vars = values(&nums, &bools);
        for ((e, src), want) in es.iter().zip(srcs).zip(want) {
            let got = e.eval_num(&vars);
            prop_assert!(same(got, want), "{} with {:?}: got {:?}, want {:?}", src, lets, got, want);
        }
        // and all three in one pass, to the bit
        let set = ExprSet::new(&es.iter().collect::<Vec<_>>());
        let mut out = [0.0; 3];
        set.eval(&vars, &mut out);
        for (got, want) in out.iter().zip(want) {
            prop_assert!(same(*got, want), "together, with {:?}: got {:?}, want {:?}", lets, got, want);
        }
    }

    #[test]
    fn flat_comparisons_agree_with_the_interpreter(
        rs in prop::collection::vec(clause(3), 1..5),
        nums in prop::collection::vec(num_value(), NUM_VARS.len() + BOOL_VARS.len()),
    ) {
        let c = Compiler::new(&schema());
        let es: Vec<Expr> = rs.iter().map(|r| c.compile(&r.minimal(false), Ty::Bool).unwrap()).collect();
        let refs: Vec<&Expr> = es.iter().collect();
        // a boolean variable read as any double: its truthiness, on both sides
        let vars = nums;
        let expected = es.iter().any(|e| e.eval_bool(&vars));
        match Expr::comparisons(&refs) {
            Some(flat) => prop_assert_eq!(flat.any(&vars), expected, "{:?}", es.iter().map(|e| e.source()).collect::<Vec<_>>()),
            // only a form too large to flatten (an `and` of long `or`s) stays with the interpreter
            None => prop_assert!(es.iter().map(|e| e.code_len()).sum::<usize>() > 16, "{:?}", es.iter().map(|e| e.source()).collect::<Vec<_>>()),
        }
        // variables missing from the end read as NaN on both sides
        let short = &vars[..2];
        if let Some(flat) = Expr::comparisons(&refs) {
            prop_assert_eq!(flat.any(short), es.iter().any(|e| e.eval_bool(short)));
        }
    }

    #[test]
    fn any_holds_when_one_of_its_expressions_holds(
        rs in prop::collection::vec(typed_expr(), 1..5),
        nums in prop::collection::vec(num_value(), NUM_VARS.len()),
        bools in prop::collection::vec(any::<bool>(), BOOL_VARS.len()),
    ) {
        let c = Compiler::new(&schema());
        let es: Vec<Expr> = rs.iter().filter_map(|(r, ty)| c.compile(&r.minimal(false), *ty).ok()).collect();
        let refs: Vec<&Expr> = es.iter().collect();
        let vars = values(&nums, &bools);
        match Expr::any(&refs) {
            None => prop_assert!(es.is_empty()),
            Some(any) => {
                prop_assert_eq!(any.eval_bool(&vars), es.iter().any(|e| e.eval_bool(&vars)), "{}", any.source());
                // where the expressions have the shape of flat comparisons, those agree too
                if let Some(flat) = Expr::comparisons(&refs) {
                    prop_assert_eq!(flat.any(&vars), any.eval_bool(&vars), "{}", any.source());
                }
                let mut used: Vec<usize> = es.iter().flat_map(|e| e.used_vars().iter().map(|v| v.0)).collect();
                used.sort_unstable();
                used.dedup();
                prop_assert_eq!(any.used_vars().iter().map(|v| v.0).collect::<Vec<_>>(), used);
                // its source compiles to a program that agrees
                let again = c.compile(&any.to_string(), Ty::Bool);
                if let Ok(again) = again {
                    prop_assert_eq!(again.eval_bool(&vars), any.eval_bool(&vars));
                }
            }
        }
    }

    #[test]
    fn arbitrary_strings_never_panic(src in any::<String>(), len in 0usize..8) {
        exercise(&src, len);
    }

    #[test]
    fn character_soup_never_panics(src in "[a-z0-9_.()+*/^<>=!&|, \n\t$é-]{0,40}", len in 0usize..8) {
        exercise(&src, len);
    }

    #[test]
    fn token_soup_never_panics(
        toks in prop::collection::vec(
            select(vec![
                "x", "y", "a.vx", "p", "q", "pi", "true", "1", ".5", "2e3", "(", ")", ",", "+",
                "-", "*", "/", "^", "<", "<=", "==", "!=", ">", "and", "or", "not", "!", "&&",
                "abs", "min", "max", "if", "clamp", "atan2", "sqrt", "foo", "\n",
            ]),
            0..30,
        ),
        sep in select(vec!["", " "]),
        len in 0usize..8,
    ) {
        exercise(&toks.join(sep), len);
    }
}

/// Compiles `src` every way and evaluates whatever compiles; errors must be well-formed.
fn exercise(src: &str, len: usize) {
    let check_err = |e: &ExprError| {
        assert!(
            e.offset <= src.len() && src.is_char_boundary(e.offset),
            "{src:?}: {e:?}"
        );
        assert_eq!((e.line, e.col), super::line_col(src, e.offset));
        assert!(!e.message.is_empty());
        let _ = e.snippet(src);
        let _ = e.to_string();
    };
    let c = Compiler::new(&schema());
    let vars = vec![0.5; len];
    for result in [
        c.compile(src, Ty::Num),
        c.compile(src, Ty::Bool),
        c.compile_any(src),
    ] {
        match result {
            Ok(e) => {
                let _ = e.eval_num(&vars);
                let _ = e.eval_bool(&vars);
                let again = c
                    .compile(&e.to_string(), e.ty())
                    .expect("Display re-parses");
                assert!(same(again.eval_num(&vars), e.eval_num(&vars)));
            }
            Err(e) => check_err(&e),
        }
    }
    let mut c2 = c.clone();
    match c2.define_let("k", src) {
        Ok(()) => {
            let _ = c2.compile_any("k");
        }
        Err(e) => check_err(&e),
    }
    let _ = parse(src).map(|a| a.to_string());
}
