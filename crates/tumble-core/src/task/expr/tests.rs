//! Behaviour of the whole pipeline: source -> Compiler -> Expr -> value.

use std::f64::consts::PI;

use super::eval::{Instr, Tracer};
use super::*;

/// Variables: numbers unless noted; `b` and `c` are booleans.
const VARS: &[(&str, Ty)] = &[
    ("foot.x", Ty::Num),
    ("foot.y", Ty::Num),
    ("foot.vx", Ty::Num),
    ("head.y", Ty::Num),
    ("com.x", Ty::Num),
    ("com.vx", Ty::Num),
    ("joint.y", Ty::Num),
    ("L", Ty::Num),
    ("depth", Ty::Num),
    ("t", Ty::Num),
    ("x", Ty::Num),
    ("y", Ty::Num),
    ("z", Ty::Num),
    ("b", Ty::Bool),
    ("c", Ty::Bool),
];

fn schema() -> Schema {
    let mut s = Schema::new();
    for (n, t) in VARS {
        s.add(n, *t);
    }
    s
}

fn compiler() -> Compiler {
    Compiler::new(&schema())
}

fn id(name: &str) -> VarId {
    schema().lookup(name).unwrap().0
}

/// A value slice: every variable 0 except those given.
fn vals(given: &[(&str, f64)]) -> Vec<f64> {
    let s = schema();
    let mut v = vec![0.0; s.len()];
    for (n, x) in given {
        v[s.lookup(n).unwrap_or_else(|| panic!("no {n}")).0 .0] = *x;
    }
    v
}

fn num_with(c: &Compiler, src: &str, given: &[(&str, f64)]) -> f64 {
    let e = c
        .compile(src, Ty::Num)
        .unwrap_or_else(|e| panic!("{src}: {e}"));
    e.eval_num(&vals(given))
}

fn num(src: &str, given: &[(&str, f64)]) -> f64 {
    num_with(&compiler(), src, given)
}

fn boolean_with(c: &Compiler, src: &str, given: &[(&str, f64)]) -> bool {
    let e = c
        .compile(src, Ty::Bool)
        .unwrap_or_else(|e| panic!("{src}: {e}"));
    e.eval_bool(&vals(given))
}

fn boolean(src: &str, given: &[(&str, f64)]) -> bool {
    boolean_with(&compiler(), src, given)
}

fn err(src: &str, ty: Ty) -> ExprError {
    match compiler().compile(src, ty) {
        Ok(e) => panic!("{src} compiled: {e}"),
        Err(e) => e,
    }
}

/// (line, column, message)
fn err_at(src: &str, ty: Ty) -> (u32, u32, String) {
    let e = err(src, ty);
    (e.line, e.col, e.message)
}

// ---------------------------------------------------------------------------------------------
// Precedence and associativity, observed through values.

#[test]
fn arithmetic_precedence() {
    assert_eq!(num("2 + 3 * 4", &[]), 14.0);
    assert_eq!(num("2 * 3 + 4", &[]), 10.0);
    assert_eq!(num("10 - 4 - 3", &[]), 3.0);
    assert_eq!(num("10 - 4 + 3", &[]), 9.0);
    assert_eq!(num("8 / 4 / 2", &[]), 1.0);
    assert_eq!(num("8 / 4 * 2", &[]), 4.0);
    assert_eq!(num("2 * 3 ^ 2", &[]), 18.0);
    assert_eq!(num("3 ^ 2 * 2", &[]), 18.0);
    assert_eq!(num("12 / 2 ^ 2", &[]), 3.0);
    // The same at run time (no folding) with variables.
    let v = [("x", 10.0), ("y", 4.0), ("z", 3.0)];
    assert_eq!(num("x - y - z", &v), 3.0);
    assert_eq!(num("x / y / z", &v), 10.0 / 4.0 / 3.0);
    assert_eq!(num("x - y * z", &v), -2.0);
    assert_eq!(num("z ^ z ^ y", &v), libm::pow(3.0, 81.0));
}

#[test]
fn power_is_right_associative_and_binds_tighter_than_unary_minus() {
    assert_eq!(num("2^3^2", &[]), 512.0);
    assert_eq!(num("(2^3)^2", &[]), 64.0);
    assert_eq!(num("-2^2", &[]), -4.0);
    assert_eq!(num("(-2)^2", &[]), 4.0);
    assert_eq!(num("-x^2", &[("x", 3.0)]), -9.0);
    assert_eq!(num("2^-1", &[]), 0.5);
    assert_eq!(num("2^-x", &[("x", 2.0)]), 0.25);
    assert_eq!(num("2^-1*4", &[]), 2.0);
    assert_eq!(num("-x * y", &[("x", 2.0), ("y", 3.0)]), -6.0);
    assert_eq!(num("1 - -1", &[]), 2.0);
    assert_eq!(num("--x", &[("x", 5.0)]), 5.0);
    assert_eq!(num("+x", &[("x", 5.0)]), 5.0);
    // An exponent of exactly 2 is a product (one fused instruction after the load).
    assert_eq!(num("x^2", &[("x", -3.0)]), 9.0);
    assert_eq!(num("x^y", &[("x", 0.1), ("y", 2.0)]), 0.1 * 0.1);
    assert_eq!(num("x^2", &[("x", -0.0)]).to_bits(), 0f64.to_bits());
    assert_eq!(compiler().compile("x^2", Ty::Num).unwrap().code_len(), 2);
}

#[test]
fn logic_precedence() {
    // and binds tighter than or: true or (false and false).
    assert!(boolean("true or false and false", &[]));
    assert!(boolean("false and true or true", &[]));
    // not binds tighter than and/or: (not true) or true.
    assert!(boolean("not true or true", &[]));
    assert!(!boolean("not true and true", &[]));
    // not binds looser than comparison: not (1 < 2).
    assert!(!boolean("not 1 < 2", &[]));
    assert!(boolean("not x > 0 and y > 0", &[("x", -1.0), ("y", 1.0)]));
    // Comparison looser than arithmetic.
    assert!(boolean("1 + 2 < 4", &[]));
    assert!(boolean("x * 2 >= y + 1", &[("x", 1.0), ("y", 1.0)]));
    assert!(boolean("-x < -y", &[("x", 2.0), ("y", 1.0)]));
    // Synonyms.
    assert!(boolean("!false && true || false", &[]));
    assert!(boolean("x != 1 || b", &[("x", 1.0), ("b", 1.0)]));
}

#[test]
fn comparisons() {
    let v = [("x", 1.0), ("y", 2.0)];
    for (src, want) in [
        ("x < y", true),
        ("x <= y", true),
        ("x > y", false),
        ("x >= y", false),
        ("x == y", false),
        ("x != y", true),
        ("x <= 1", true),
        ("x >= 1", true),
        ("x == 1", true),
        ("1 < x", false),
        ("2 <= y", true),
    ] {
        assert_eq!(boolean(src, &v), want, "{src}");
    }
    let (l, c, m) = err_at("x < y < 3", Ty::Bool);
    assert_eq!((l, c), (1, 7));
    assert!(m.starts_with("comparisons cannot be chained"), "{m}");
    // Booleans compare with == and !=.
    assert!(boolean("b == c", &[("b", 1.0), ("c", 1.0)]));
    assert!(boolean("b != c", &[("b", 1.0), ("c", 0.0)]));
    assert!(boolean("(x < y) == true", &v));
}

// ---------------------------------------------------------------------------------------------
// Functions.

#[test]
fn functions_exact_values() {
    let cases: &[(&str, f64)] = &[
        ("abs(-2.5)", 2.5),
        ("abs(3)", 3.0),
        ("min(3, 1)", 1.0),
        ("max(3, 1)", 3.0),
        ("min(3, 1, 2)", 1.0),
        ("max(3, 5, 2)", 5.0),
        ("min(4, 3, 2, 1, 5)", 1.0),
        ("sqrt(16)", 4.0),
        ("sqrt(2)", 2f64.sqrt()),
        ("sin(0)", 0.0),
        ("sin(pi / 2)", 1.0),
        ("cos(0)", 1.0),
        ("cos(pi)", -1.0),
        ("tan(0)", 0.0),
        ("tan(1)", libm::tan(1.0)),
        ("atan2(1, 1)", PI / 4.0),
        ("atan2(1, -1)", libm::atan2(1.0, -1.0)),
        ("atan2(-1, 0)", libm::atan2(-1.0, 0.0)),
        ("exp(0)", 1.0),
        // libm's exp(1) is one ulp above the double nearest e
        ("exp(1)", libm::exp(1.0)),
        ("exp(-1)", libm::exp(-1.0)),
        ("log(1)", 0.0),
        ("log(exp(2))", libm::log(libm::exp(2.0))),
        ("sign(-3)", -1.0),
        ("sign(0)", 0.0),
        ("sign(0.25)", 1.0),
        ("floor(2.7)", 2.0),
        ("floor(-1.5)", -2.0),
        ("clamp(5, 0, 1)", 1.0),
        ("clamp(-1, 0, 1)", 0.0),
        ("clamp(0.25, 0, 1)", 0.25),
        ("if(1 < 2, 10, 20)", 10.0),
        ("if(1 > 2, 10, 20)", 20.0),
        ("pi", PI),
    ];
    for &(src, want) in cases {
        // Folded at compile time ...
        let e = compiler().compile(src, Ty::Num).unwrap();
        assert_eq!(e.constant(), Some(e.eval_num(&[])), "{src} should fold");
        assert_eq!(e.eval_num(&[]), want, "{src}");
        // ... and computed at run time, with the literal arguments moved into variables.
        let (runtime, given) = with_vars(src);
        assert_eq!(num(&runtime, &given), want, "{runtime}");
    }
}

/// Replaces up to three numeric literals (not inside `pi`) by `x`, `y`, `z`.
fn with_vars(src: &str) -> (String, Vec<(&'static str, f64)>) {
    let names = ["x", "y", "z"];
    let toks = super::lexer::lex(src).unwrap();
    let mut out = String::new();
    let mut last = 0;
    let mut given = Vec::new();
    for t in toks {
        if let super::lexer::Tok::Num(v) = t.tok {
            if given.len() < 3 {
                out.push_str(&src[last..t.span.start]);
                out.push_str(names[given.len()]);
                given.push((names[given.len()], v));
                last = t.span.end;
            }
        }
    }
    out.push_str(&src[last..]);
    (out, given)
}

#[test]
fn functions_with_variables() {
    let v = [("x", -2.0), ("y", 3.0), ("z", 0.5)];
    assert_eq!(num("min(x, y, z)", &v), -2.0);
    assert_eq!(num("max(x, y, z)", &v), 3.0);
    assert_eq!(num("min(y, z, x)", &v), -2.0);
    assert_eq!(num("clamp(y, x, z)", &v), 0.5);
    assert_eq!(num("clamp(z, x, y)", &v), 0.5);
    assert_eq!(num("if(x > 0, y, z)", &v), 0.5);
    assert_eq!(num("if(x < 0, y, z)", &v), 3.0);
    assert!(boolean("if(b, x > 0, y > 0)", &[("b", 0.0), ("y", 1.0)]));
    assert!(!boolean("if(b, x > 0, y > 0)", &[("b", 1.0), ("y", 1.0)]));
    assert_eq!(num("atan2(y, x)", &v), libm::atan2(3.0, -2.0));
    assert_eq!(num("sqrt(abs(x)) * sign(x)", &v), -(2f64.sqrt()));
}

#[test]
fn nan_and_infinities_never_panic() {
    let nan = f64::NAN;
    assert!(num("sqrt(x)", &[("x", -1.0)]).is_nan());
    assert!(num("log(x)", &[("x", -1.0)]).is_nan());
    assert_eq!(num("log(x)", &[]), f64::NEG_INFINITY);
    assert_eq!(num("1 / x", &[]), f64::INFINITY);
    assert!(num("x / y", &[]).is_nan());
    // Comparisons with NaN are false, != is true.
    for src in ["x < 1", "x <= 1", "x > 1", "x >= 1", "x == x"] {
        assert!(!boolean(src, &[("x", nan)]), "{src}");
    }
    assert!(boolean("x != x", &[("x", nan)]));
    assert!(num("sign(x)", &[("x", nan)]).is_nan());
    assert!(num("clamp(x, 0, 1)", &[("x", nan)]).is_nan());
    // min/max ignore a NaN argument (IEEE minNum / maxNum, as f64::min / f64::max).
    assert_eq!(num("min(x, 1)", &[("x", nan)]), 1.0);
    assert_eq!(num("max(x, 1)", &[("x", nan)]), 1.0);
    // clamp with variable bounds the wrong way round does not panic.
    assert_eq!(
        num("clamp(z, x, y)", &[("x", 1.0), ("y", 0.0), ("z", 0.5)]),
        1.0
    );
    // A short value slice reads NaN; nothing panics.
    let e = compiler().compile("x + y * z", Ty::Num).unwrap();
    assert!(e.eval_num(&[]).is_nan());
    let e = compiler().compile("b or x > 0", Ty::Bool).unwrap();
    assert!(!e.eval_bool(&[]));
}

#[test]
fn arity_errors_name_the_function_and_count() {
    for (src, col, msg) in [
        ("abs()", 1, "'abs' takes 1 argument, abs(x); found 0"),
        (
            "1 + sqrt(1, 2)",
            5,
            "'sqrt' takes 1 argument, sqrt(x); found 2",
        ),
        (
            "atan2(1)",
            1,
            "'atan2' takes 2 arguments, atan2(y, x); found 1",
        ),
        (
            "min(1)",
            1,
            "'min' takes at least 2 arguments, min(a, b, ...); found 1",
        ),
        (
            "max()",
            1,
            "'max' takes at least 2 arguments, max(a, b, ...); found 0",
        ),
        (
            "clamp(1, 2)",
            1,
            "'clamp' takes 3 arguments, clamp(x, lo, hi); found 2",
        ),
        (
            "if(true, 1)",
            1,
            "'if' takes 3 arguments, if(condition, a, b); found 2",
        ),
        ("sin(1, 2, 3)", 1, "'sin' takes 1 argument, sin(x); found 3"),
    ] {
        assert_eq!(err_at(src, Ty::Num), (1, col, msg.to_string()), "{src}");
    }
    for f in ["cos", "tan", "exp", "log", "sign", "floor"] {
        let (_, _, m) = err_at(&format!("{f}(1, 2)"), Ty::Num);
        assert_eq!(m, format!("'{f}' takes 1 argument, {f}(x); found 2"));
    }
}

#[test]
fn clamp_with_constant_bounds_reversed_is_an_error() {
    assert_eq!(
        err_at("clamp(x, 2, 1)", Ty::Num),
        (
            1,
            10,
            "'clamp': the lower bound 2 is greater than the upper bound 1".to_string()
        )
    );
}

// ---------------------------------------------------------------------------------------------
// Types.

#[test]
fn type_errors() {
    let cases: &[(&str, Ty, u32, &str)] = &[
        ("x < y", Ty::Num, 1, "expected a number, found a boolean (comparison)"),
        ("foot.y", Ty::Bool, 1, "expected a boolean, found a number (variable 'foot.y')"),
        ("2 * x", Ty::Bool, 1, "expected a boolean, found a number ('*' expression)"),
        (
            "1 + (x < y)",
            Ty::Num,
            5,
            "expected a number for the right operand of '+', found a boolean (comparison)",
        ),
        (
            "(x > 1) * 2",
            Ty::Num,
            1,
            "expected a number for the left operand of '*', found a boolean (comparison)",
        ),
        ("not 3", Ty::Bool, 5, "expected a boolean for the operand of 'not', found a number (the number 3)"),
        (
            "-(x < y)",
            Ty::Num,
            2,
            "expected a number for the operand of unary '-', found a boolean (comparison)",
        ),
        ("+true", Ty::Num, 2, "expected a number for the operand of unary '+', found a boolean (constant 'true')"),
        ("b + 1", Ty::Num, 1, "expected a number for the left operand of '+', found a boolean (variable 'b')"),
        (
            "x and y > 0",
            Ty::Bool,
            1,
            "expected a boolean for the left operand of 'and', found a number (variable 'x')",
        ),
        (
            "b or 1",
            Ty::Bool,
            6,
            "expected a boolean for the right operand of 'or', found a number (the number 1)",
        ),
        (
            "sqrt(x < 1)",
            Ty::Num,
            6,
            "expected a number for argument 1 of 'sqrt', found a boolean (comparison)",
        ),
        (
            "min(1, 2, b)",
            Ty::Num,
            11,
            "expected a number for argument 3 of 'min', found a boolean (variable 'b')",
        ),
        (
            "if(x, 1, 2)",
            Ty::Num,
            4,
            "expected a boolean for the condition of 'if' (argument 1), found a number (variable 'x')",
        ),
        (
            "if(b, 1, x > 0)",
            Ty::Num,
            10,
            "the two branches of 'if' must have the same type, but the first is a number (the number 1) \
             and the second is a boolean (comparison)",
        ),
        (
            "x == (y < 1)",
            Ty::Bool,
            6,
            "'==' compares two numbers or two booleans, but the left operand is a number (variable 'x') \
             and the right operand is a boolean (comparison)",
        ),
        (
            "(x < 1) < 2",
            Ty::Bool,
            1,
            "expected a number for the left operand of '<', found a boolean (comparison)",
        ),
        ("if(b, 1, 2)", Ty::Bool, 1, "expected a boolean, found a number (call to 'if')"),
        ("not b", Ty::Num, 1, "expected a number, found a boolean ('not' expression)"),
        ("b and c", Ty::Num, 1, "expected a number, found a boolean ('and' expression)"),
    ];
    for &(src, ty, col, msg) in cases {
        assert_eq!(err_at(src, ty), (1, col, msg.to_string()), "{src}");
    }
}

#[test]
fn types_of_expressions() {
    let c = compiler();
    assert_eq!(c.compile_any("x + 1").unwrap().ty(), Ty::Num);
    assert_eq!(c.compile_any("x < 1").unwrap().ty(), Ty::Bool);
    assert_eq!(c.compile_any("b").unwrap().ty(), Ty::Bool);
    assert_eq!(c.compile_any("if(b, c, false)").unwrap().ty(), Ty::Bool);
    assert_eq!(c.compile("x", Ty::Num).unwrap().ty(), Ty::Num);
    // A boolean expression evaluated as a number gives 0 / 1.
    let e = c.compile("x < 1", Ty::Bool).unwrap();
    assert_eq!(e.eval_num(&vals(&[])), 1.0);
    assert_eq!(e.eval_num(&vals(&[("x", 2.0)])), 0.0);
}

// ---------------------------------------------------------------------------------------------
// Names.

#[test]
fn name_errors_with_suggestions() {
    let cases: &[(&str, u32, &str)] = &[
        (
            "fot.y < 0",
            1,
            "unknown name 'fot.y' (did you mean 'foot.y'?)",
        ),
        (
            "foot.y < 0 and hed.y < 0",
            16,
            "unknown name 'hed.y' (did you mean 'head.y'?)",
        ),
        ("-l", 2, "unknown name 'l' (did you mean 'L'?)"),
        (
            "dpeth > 3",
            1,
            "unknown name 'dpeth' (did you mean 'depth'?)",
        ),
        ("qqq > 1", 1, "unknown name 'qqq'"),
        ("e > 1", 1, "unknown name 'e'"),
        ("PI > 1", 1, "unknown name 'PI' (did you mean 'pi'?)"),
        (
            "sqr(x) > 1",
            1,
            "unknown function 'sqr' (did you mean 'sqrt'?)",
        ),
        ("foo(x) > 1", 1, "unknown function 'foo'"),
        ("x(1) > 1", 1, "'x' is not a function"),
        ("pi(1) > 1", 1, "'pi' is not a function"),
        (
            "abs + 1 > 1",
            1,
            "'abs' is a function; call it with arguments, like abs(x)",
        ),
    ];
    for &(src, col, msg) in cases {
        assert_eq!(err_at(src, Ty::Bool), (1, col, msg.to_string()), "{src}");
    }
}

#[test]
fn errors_in_multi_line_sources_count_columns_from_the_line_start() {
    let e = err("foot.y < 0\n  and hed.y < 0", Ty::Bool);
    assert_eq!((e.offset, e.line, e.col), (17, 2, 7));
    let e = err("x +\n\n   (y < 1)", Ty::Num);
    assert_eq!((e.offset, e.line, e.col), (8, 3, 4));
    assert_eq!(
        e.message,
        "expected a number for the right operand of '+', found a boolean (comparison)"
    );
    let e = err("min(x,\n    y,\n    $)", Ty::Num);
    assert_eq!(
        (e.line, e.col, e.message.as_str()),
        (3, 5, "unexpected character '$'")
    );
    let e = err("(x +\n y", Ty::Num);
    assert_eq!((e.line, e.col), (2, 3));
    assert_eq!(
        e.message,
        "expected ')' to close '(' at line 1, column 1, found end of expression"
    );
}

#[test]
fn error_display_and_snippet() {
    let src = "foot.y < 0 and hed.y < 0";
    let e = err(src, Ty::Bool);
    assert_eq!(
        e.to_string(),
        "line 1, column 16: unknown name 'hed.y' (did you mean 'head.y'?)"
    );
    assert_eq!(
        e.snippet(src),
        "foot.y < 0 and hed.y < 0\n               ^ unknown name 'hed.y' (did you mean 'head.y'?)"
    );
    let src = "x +\n\ty $";
    let e = err(src, Ty::Num);
    assert_eq!(e.snippet(src), "\ty $\n\t  ^ unexpected character '$'");
    let boxed: Box<dyn std::error::Error> = Box::new(e);
    assert!(boxed.to_string().starts_with("line 2, column 4:"));
}

// ---------------------------------------------------------------------------------------------
// Lets.

#[test]
fn lets_use_variables_and_earlier_lets() {
    let mut c = compiler();
    c.define_let("cm_offset", "com.x - foot.x").unwrap();
    c.define_let("twice", "2 * cm_offset").unwrap();
    c.define_let("up", "foot.y > 0.5").unwrap();
    c.define_let("up_and_moving", "up and abs(foot.vx) > twice")
        .unwrap();
    assert_eq!(c.let_ty("cm_offset"), Some(Ty::Num));
    assert_eq!(c.let_ty("up"), Some(Ty::Bool));
    assert_eq!(c.let_ty("nope"), None);
    assert_eq!(
        c.let_names().collect::<Vec<_>>(),
        ["cm_offset", "twice", "up", "up_and_moving"]
    );
    let v = [
        ("com.x", 1.5),
        ("foot.x", 1.0),
        ("foot.y", 1.0),
        ("foot.vx", -2.0),
    ];
    assert_eq!(num_with(&c, "twice + cm_offset", &v), 1.5);
    assert!(boolean_with(&c, "up_and_moving", &v));
    assert!(!boolean_with(
        &c,
        "up_and_moving",
        &[("foot.y", 1.0), ("foot.vx", 0.0)]
    ));
    assert!(!boolean_with(
        &c,
        "up_and_moving",
        &[("foot.y", 0.5), ("foot.vx", 1.0)]
    ));
    // Lets are expanded: used_vars lists the variables behind them.
    let e = c.compile("up_and_moving", Ty::Bool).unwrap();
    assert_eq!(
        e.used_vars(),
        [id("foot.x"), id("foot.y"), id("foot.vx"), id("com.x")]
    );
    // A let of the wrong type for the context is a type error naming the let.
    assert_eq!(
        c.compile("up + 1", Ty::Num).unwrap_err().message,
        "expected a number for the left operand of '+', found a boolean (let 'up')"
    );
    // The names list covers variables, lets and constants.
    let names: Vec<&str> = c.names().collect();
    assert!(names.contains(&"foot.x") && names.contains(&"up") && names.contains(&"pi"));
    assert_eq!(names.len(), VARS.len() + 4 + CONSTANTS.len());
}

#[test]
fn a_let_may_not_use_itself_or_a_later_let() {
    let mut c = compiler();
    let e = c.define_let("a", "1 + a").unwrap_err();
    assert_eq!(
        (e.col, e.message.as_str()),
        (5, "let 'a' cannot use itself")
    );
    // Defined one at a time, a later let is simply unknown ...
    let e = c.define_let("a", "2 * bb").unwrap_err();
    assert_eq!(e.message, "unknown name 'bb'");
    // ... given as a list, it is named as a later let.
    let err = c
        .define_lets([("a", "x + 1"), ("k2", "a + k3"), ("k3", "2")])
        .unwrap_err();
    assert_eq!((err.index, err.name.as_str()), (1, "k2"));
    assert_eq!((err.error.line, err.error.col), (1, 5));
    assert_eq!(
        err.error.message,
        "let 'k2' cannot use 'k3', which is defined after it (a let may use only the lets before it)"
    );
    assert_eq!(
        err.to_string(),
        "let 'k2': line 1, column 5: let 'k2' cannot use 'k3', which is defined after it \
         (a let may use only the lets before it)"
    );
    // Nothing from the failed list stays defined.
    assert_eq!(c.let_names().count(), 0);
    let err = c.define_lets([("a", "x"), ("k2", "k2 * 2")]).unwrap_err();
    assert_eq!(
        (err.index, err.error.message.as_str()),
        (1, "let 'k2' cannot use itself")
    );
    // In the right order it works.
    c.define_lets([("k3", "2"), ("a", "x + 1"), ("k2", "a + k3")])
        .unwrap();
    assert_eq!(num_with(&c, "k2", &[("x", 1.0)]), 4.0);
}

#[test]
fn let_names_may_not_shadow() {
    let mut c = compiler();
    c.define_let("k", "1").unwrap();
    for (name, msg) in [
        ("foot.x", "let 'foot.x' would shadow the variable 'foot.x'; choose another name"),
        ("L", "let 'L' would shadow the variable 'L'; choose another name"),
        ("abs", "cannot use 'abs' as a let name: 'abs' is a function"),
        ("if", "cannot use 'if' as a let name: 'if' is a function"),
        ("pi", "cannot use 'pi' as a let name: 'pi' is a built-in constant"),
        ("true", "cannot use 'true' as a let name: 'true' is a built-in constant"),
        ("and", "cannot use 'and' as a let name: 'and' is a keyword"),
        ("k", "let 'k' is already defined"),
        (
            "2fast",
            "cannot use '2fast' as a let name: a name is letters, digits and '_', not starting with \
             a digit, in parts joined by '.' (like 'foot.x')",
        ),
    ] {
        let e = c.define_let(name, "1 + 1").unwrap_err();
        assert_eq!((e.offset, e.line, e.col, e.message.as_str()), (0, 1, 1, msg), "{name}");
    }
    // Dotted let names are fine.
    c.define_let("my.offset", "com.x - 1").unwrap();
    assert_eq!(num_with(&c, "my.offset", &[("com.x", 3.0)]), 2.0);
}

#[test]
fn errors_inside_a_let_point_into_its_source() {
    let mut c = compiler();
    let e = c.define_let("a", "x +\n  fot.y").unwrap_err();
    assert_eq!((e.line, e.col), (2, 3));
    assert_eq!(e.message, "unknown name 'fot.y' (did you mean 'foot.y'?)");
    assert!(c.let_ty("a").is_none());
    let e = c.define_let("a", "").unwrap_err();
    assert_eq!(e.message, "empty expression");
}

#[test]
fn bool_lets() {
    let mut c = compiler();
    c.define_lets([
        ("foot_down", "foot.y < 0"),
        ("head_down", "head.y < 0"),
        ("both_down", "foot_down and head_down"),
        ("flag", "b"),
    ])
    .unwrap();
    assert!(boolean_with(
        &c,
        "both_down",
        &[("foot.y", -1.0), ("head.y", -1.0)]
    ));
    assert!(!boolean_with(
        &c,
        "both_down",
        &[("foot.y", -1.0), ("head.y", 1.0)]
    ));
    assert!(boolean_with(
        &c,
        "not both_down or flag",
        &[("b", 1.0), ("foot.y", -1.0), ("head.y", -1.0)]
    ));
    assert_eq!(
        num_with(&c, "if(foot_down, 1, 2)", &[("foot.y", -1.0)]),
        1.0
    );
}

#[test]
fn exponential_let_expansion_is_refused_not_exhausting_memory() {
    let mut c = compiler();
    c.define_let("a0", "x + y").unwrap();
    let mut failed = None;
    for i in 1..40 {
        let src = format!("a{} * a{}", i - 1, i - 1);
        if let Err(e) = c.define_let(&format!("a{i}"), &src) {
            failed = Some((i, e));
            break;
        }
    }
    let (i, e) = failed.expect("expansion should hit the size limit");
    assert!(i < 16, "{i}");
    assert!(
        e.message.starts_with("expression is too large"),
        "{}",
        e.message
    );
    // Deep chains of lets hit the depth limit.
    let mut c = compiler();
    c.define_let("d0", "x").unwrap();
    let mut failed = None;
    for i in 1..400 {
        if let Err(e) = c.define_let(&format!("d{i}"), &format!("-d{}", i - 1)) {
            failed = Some(e);
            break;
        }
    }
    assert!(failed
        .unwrap()
        .message
        .contains("too deeply nested after expanding let"));
}

// ---------------------------------------------------------------------------------------------
// The paper's expressions.

#[test]
fn cartwheel_score() {
    let mut c = compiler();
    c.define_let("cm_offset", "com.x - foot.x").unwrap();
    let score = c
        .compile("-L - 10 * abs(cm_offset) + depth / 10", Ty::Num)
        .unwrap();
    let v = vals(&[("L", 2.5), ("com.x", 0.3), ("foot.x", 0.5), ("depth", 7.0)]);
    // -2.5 - 10 * |0.3 - 0.5| + 7 / 10
    let want = -2.5 - 10.0 * (0.3f64 - 0.5).abs() + 7.0 / 10.0;
    assert_eq!(score.eval_num(&v), want);
    assert!((want - (-3.8)).abs() < 1e-12);
    let v = vals(&[("L", -1.0), ("com.x", 1.0), ("foot.x", 1.0), ("depth", 0.0)]);
    assert_eq!(score.eval_num(&v), 1.0);
    assert_eq!(
        score.used_vars(),
        [id("foot.x"), id("com.x"), id("L"), id("depth")]
    );
    assert_eq!(score.source(), "-L - 10 * abs(cm_offset) + depth / 10");
    assert_eq!(
        score.to_string(),
        "(((-L) - (10.0 * abs(cm_offset))) + (depth / 10.0))"
    );
}

#[test]
fn prune_clauses() {
    let joint_low = compiler().compile("joint.y < 0.2", Ty::Bool).unwrap();
    assert!(joint_low.eval_bool(&vals(&[("joint.y", 0.1)])));
    assert!(!joint_low.eval_bool(&vals(&[("joint.y", 0.2)])));
    assert!(!joint_low.eval_bool(&vals(&[("joint.y", 0.5)])));
    assert_eq!(joint_low.used_vars(), [id("joint.y")]);
    // One fused instruction.
    assert_eq!(joint_low.code_len(), 1);

    let two_down = compiler()
        .compile("foot.y < 0 and head.y < 0", Ty::Bool)
        .unwrap();
    for (f, h, want) in [
        (-0.1, -0.1, true),
        (-0.1, 0.1, false),
        (0.1, -0.1, false),
        (0.0, -1.0, false),
    ] {
        assert_eq!(
            two_down.eval_bool(&vals(&[("foot.y", f), ("head.y", h)])),
            want,
            "{f} {h}"
        );
    }

    let hop = compiler()
        .compile("(foot.y > 0.0) and (foot.vx < -0.1)", Ty::Bool)
        .unwrap();
    for (y, vx, want) in [
        (0.1, -0.2, true),
        (0.1, -0.1, false),
        (0.0, -0.2, false),
        (0.1, 0.3, false),
    ] {
        assert_eq!(
            hop.eval_bool(&vals(&[("foot.y", y), ("foot.vx", vx)])),
            want,
            "{y} {vx}"
        );
    }
    assert_eq!(hop.used_vars(), [id("foot.y"), id("foot.vx")]);

    let both = compiler()
        .compile("(foot.y > 0.5) and (L > 0.0)", Ty::Bool)
        .unwrap();
    assert!(both.eval_bool(&vals(&[("foot.y", 0.6), ("L", 0.1)])));
    assert!(!both.eval_bool(&vals(&[("foot.y", 0.6), ("L", 0.0)])));
}

// ---------------------------------------------------------------------------------------------
// Short-circuit evaluation.

/// Records which variables were read.
#[derive(Default)]
struct Reads(Vec<u32>, usize);

impl Tracer for Reads {
    fn step(&mut self, _pc: usize) {
        self.1 += 1;
    }
    fn read(&mut self, var: u32) {
        self.0.push(var);
    }
}

fn reads(e: &Expr, given: &[(&str, f64)]) -> (f64, Vec<VarId>, usize) {
    let mut t = Reads::default();
    let v = e.program().run_traced(&vals(given), &mut t);
    let mut r: Vec<VarId> = t.0.into_iter().map(|i| VarId(i as usize)).collect();
    r.sort();
    r.dedup();
    (v, r, t.1)
}

#[test]
fn and_or_short_circuit() {
    let c = compiler();
    let e = c.compile("x > 0 and sqrt(y) > 1", Ty::Bool).unwrap();
    assert!(!e.eval_bool(&vals(&[("x", -1.0), ("y", -1.0)])));
    let (v, r, _) = reads(&e, &[("x", -1.0), ("y", -1.0)]);
    assert_eq!(
        (v, r),
        (0.0, vec![id("x")]),
        "y must not be read when x <= 0"
    );
    let (v, r, _) = reads(&e, &[("x", 1.0), ("y", 4.0)]);
    assert_eq!((v, r), (1.0, vec![id("x"), id("y")]));

    let e = c.compile("x > 0 or 1 / y > 0", Ty::Bool).unwrap();
    let (v, r, _) = reads(&e, &[("x", 1.0)]);
    assert_eq!(
        (v, r),
        (1.0, vec![id("x")]),
        "y must not be read when x > 0"
    );
    let (v, r, _) = reads(&e, &[("x", -1.0), ("y", 0.0)]);
    assert_eq!((v, r), (1.0, vec![id("x"), id("y")]), "1/0 = inf > 0");

    // Chains stop at the first deciding clause.
    let e = c.compile("x > 0 and y > 0 and z > 0", Ty::Bool).unwrap();
    let (_, r, steps_short) = reads(&e, &[("x", 1.0), ("y", -1.0)]);
    assert_eq!(r, vec![id("x"), id("y")]);
    let (_, _, steps_full) = reads(&e, &[("x", 1.0), ("y", 1.0), ("z", 1.0)]);
    assert!(steps_short < steps_full);
    let e = c.compile("x > 0 or y > 0 or z > 0", Ty::Bool).unwrap();
    let (v, r, _) = reads(&e, &[("x", -1.0), ("y", 1.0)]);
    assert_eq!((v, r), (1.0, vec![id("x"), id("y")]));

    // if evaluates one branch only.
    let e = c.compile("if(b, x, y + z)", Ty::Num).unwrap();
    let (v, r, _) = reads(&e, &[("b", 1.0), ("x", 7.0)]);
    assert_eq!((v, r), (7.0, vec![id("x"), id("b")]));
    let (v, r, _) = reads(&e, &[("y", 2.0), ("z", 3.0)]);
    assert_eq!((v, r), (5.0, vec![id("y"), id("z"), id("b")]));
}

// ---------------------------------------------------------------------------------------------
// used_vars, folding, the compiled form.

#[test]
fn used_vars_is_exact() {
    let c = compiler();
    let used = |src: &str| c.compile_any(src).unwrap().used_vars().to_vec();
    assert_eq!(used("1 + 2"), []);
    assert_eq!(used("z + x + z * x"), [id("x"), id("z")]);
    assert_eq!(used("t"), [id("t")]);
    assert_eq!(used("b and c"), [id("b"), id("c")]);
    // Folding removes what cannot be read ...
    assert_eq!(used("if(false, x, y)"), [id("y")]);
    assert_eq!(used("if(1 < 2, x, y)"), [id("x")]);
    assert_eq!(used("false and x > 0"), []);
    assert_eq!(used("x > 0 or true"), []);
    assert_eq!(used("true and x > 0"), [id("x")]);
    // ... but not arithmetic that NaN or infinity could change.
    assert_eq!(used("0 * x"), [id("x")]);
    assert_eq!(used("x - x"), [id("x")]);
}

#[test]
fn constant_folding() {
    let c = compiler();
    let e = c.compile("2 * pi", Ty::Num).unwrap();
    assert_eq!(e.constant(), Some(2.0 * PI));
    assert_eq!(
        c.compile("1 > 2 or not false", Ty::Bool)
            .unwrap()
            .constant(),
        Some(1.0)
    );
    assert_eq!(
        c.compile("min(1, 2) + max(3, 4) * 2^2", Ty::Num)
            .unwrap()
            .constant(),
        Some(17.0)
    );
    assert_eq!(c.compile("x + 1", Ty::Num).unwrap().constant(), None);
    // Constant subexpressions fold inside larger ones: (2 * 3) + x is two instructions.
    let e = c.compile("2 * 3 + x", Ty::Num).unwrap();
    assert_eq!(e.code_len(), 2);
    assert_eq!(e.eval_num(&vals(&[("x", 1.0)])), 7.0);
    // Folded lets.
    let mut c = compiler();
    c.define_let("k", "10 * 2").unwrap();
    assert_eq!(c.compile("k / 4", Ty::Num).unwrap().constant(), Some(5.0));
}

#[test]
fn fused_instructions() {
    let c = compiler();
    let code = |src: &str| c.compile_any(src).unwrap().program().code().to_vec();
    let (fx, cx) = (id("foot.x").0 as u32, id("com.x").0 as u32);
    use super::eval::BinOp as B;
    assert_eq!(code("com.x - foot.x"), [Instr::VarVar(B::Sub, cx, fx)]);
    assert_eq!(code("com.x < 0.5"), [Instr::VarConst(B::Lt, cx, 0.5)]);
    assert_eq!(
        code("2 * com.x * foot.x"),
        [
            Instr::Const(2.0),
            Instr::BinVar(B::Mul, cx),
            Instr::BinVar(B::Mul, fx)
        ]
    );
    assert_eq!(
        code("2 * abs(com.x)"),
        [
            Instr::Var(cx),
            Instr::Un(super::eval::UnOp::Abs),
            Instr::ConstBin(B::Mul, 2.0)
        ]
    );
    assert_eq!(
        code("foot.x - abs(com.x)"),
        [
            Instr::Var(cx),
            Instr::Un(super::eval::UnOp::Abs),
            Instr::VarBin(B::Sub, fx)
        ]
    );
    let p = c
        .compile("(foot.x > 0.5) and (com.x > 0)", Ty::Bool)
        .unwrap();
    assert_eq!(
        p.program().code(),
        [Instr::AndIf(B::Gt, fx, 0.5, 2), Instr::VarConst(B::Gt, cx, 0.0)]
    );
    // a chain, however nested, jumps to its one end; an operand that is not a comparison of a
    // variable with a constant keeps its own jump
    let p = c
        .compile("foot.x < 0 or (com.x < 0 or foot.x > com.x) or com.x > 1", Ty::Bool)
        .unwrap();
    assert_eq!(
        p.program().code(),
        [
            Instr::OrIf(B::Lt, fx, 0.0, 5),
            Instr::OrIf(B::Lt, cx, 0.0, 5),
            Instr::VarVar(B::Gt, fx, cx),
            Instr::OrJump(5),
            Instr::VarConst(B::Gt, cx, 1.0),
        ]
    );
    for (f, x, want) in [(-1.0, 2.0, 1.0), (0.5, -1.0, 1.0), (0.5, 0.2, 1.0), (0.5, 2.0, 1.0), (0.5, 0.7, 0.0)] {
        assert_eq!(p.eval_num(&vals(&[("foot.x", f), ("com.x", x)])), want, "foot.x {f}, com.x {x}");
    }
}

#[test]
fn repeated_subexpressions_are_computed_once_where_they_are_first_needed() {
    let mut c = compiler();
    c.define_let("d", "com.x - 2 * foot.x").unwrap();
    c.define_let("far", "abs(d) > 1").unwrap();
    // `d` three times, `far` twice: both are kept and read back
    let e = c.compile("if(far, d * d, d) + if(far, 1, 0)", Ty::Num).unwrap();
    assert_eq!(e.repeats_kept(), 2, "{:?}", e.program().code());
    // each place a repeat occurs computes it only if no earlier place did (the code is lazy)
    let mut slots: Vec<u32> = e.program().code().iter().filter_map(|i| match i {
        Instr::Store(k) => Some(*k),
        _ => None,
    }).collect();
    slots.sort_unstable();
    slots.dedup();
    assert_eq!(slots, [0, 1], "{:?}", e.program().code());
    for (x, f) in [(3.0, 0.5), (0.5, 0.5), (-4.0, 1.0), (f64::NAN, 0.0)] {
        let d: f64 = x - 2.0 * f;
        let far = d.abs() > 1.0;
        let want = if far { d * d } else { d } + if far { 1.0 } else { 0.0 };
        let got = e.eval_num(&vals(&[("com.x", x), ("foot.x", f)]));
        assert!(same_value(got, want), "com.x {x}, foot.x {f}: {got} vs {want}");
    }
    // a repeat first met in a branch not taken, or after a short circuit, is computed where it
    // is next needed
    let e = c.compile("(b and d > 0) or if(c, 0, d) < 0 or d > 5", Ty::Bool).unwrap();
    assert!(e.repeats_kept() >= 1, "{:?}", e.program().code());
    for b in [0.0, 1.0] {
        for cc in [0.0, 1.0] {
            for x in [-3.0, 0.5, 9.0] {
                let d: f64 = x - 2.0 * 0.25;
                let want = (b != 0.0 && d > 0.0) || (if cc != 0.0 { 0.0 } else { d }) < 0.0 || d > 5.0;
                let v = vals(&[("b", b), ("c", cc), ("com.x", x), ("foot.x", 0.25)]);
                assert_eq!(e.eval_bool(&v), want, "b {b}, c {cc}, com.x {x}");
            }
        }
    }
    // a variable, or a one-instruction subexpression, is as quick to compute again
    assert_eq!(c.compile("com.x * com.x + (foot.x - com.x) * (foot.x - com.x)", Ty::Num).unwrap().repeats_kept(), 0);
    // several expressions as one: each output is its own program's value, and what they share
    // is kept across them
    let srcs = ["d * 2", "if(far, d, 0)", "d + com.x", "foot.x"];
    let es: Vec<Expr> = srcs.iter().map(|s| c.compile(s, Ty::Num).unwrap()).collect();
    let set = ExprSet::new(&es.iter().collect::<Vec<_>>());
    assert_eq!(set.len(), 4);
    for (x, f) in [(3.0, 0.5), (0.5, 0.5), (-4.0, 1.0)] {
        let v = vals(&[("com.x", x), ("foot.x", f)]);
        let mut out = [f64::NAN; 5];
        set.eval(&v, &mut out);
        for (k, e) in es.iter().enumerate() {
            assert!(same_value(out[k], e.eval_num(&v)), "{}: {} vs {}", srcs[k], out[k], e.eval_num(&v));
        }
        assert!(out[4].is_nan(), "nothing past the outputs is written");
    }
    assert!(ExprSet::new(&[]).is_empty());
}

#[test]
fn deep_expressions_use_a_larger_stack() {
    // x + (x + (x + ... )) keeps one value per level on the stack.
    let n = 120;
    let src = format!("{}x{}", "(x * x + ".repeat(n), ")".repeat(n));
    let e = compiler().compile(&src, Ty::Num).unwrap();
    assert!(e.program().stack() > 64);
    assert_eq!(e.eval_num(&vals(&[("x", 0.5)])), 0.25 * n as f64 + 0.5);
    let src = format!("{}x{}", "(1 + ".repeat(n), ")".repeat(n));
    assert_eq!(
        compiler()
            .compile(&src, Ty::Num)
            .unwrap()
            .eval_num(&vals(&[("x", 1.0)])),
        (n + 1) as f64
    );
    // Nested clamps need two extra slots per level.
    let src = format!("{}x{}", "clamp(x, y, ".repeat(100), ")".repeat(100));
    let e = compiler().compile(&src, Ty::Num).unwrap();
    assert!(e.program().stack() > 200);
    assert_eq!(e.eval_num(&vals(&[("x", 0.5), ("y", 0.0)])), 0.5);
    let src = format!("{}x{}", "clamp(x, y, ".repeat(200), ")".repeat(200));
    let e = compiler().compile(&src, Ty::Num).unwrap_err();
    assert!(
        e.message.starts_with("expression is too complex"),
        "{}",
        e.message
    );
    // Too deep for the parser: an error, not a stack overflow.
    let src = format!("{}x{}", "(".repeat(100_000), ")".repeat(100_000));
    assert!(compiler()
        .compile(&src, Ty::Num)
        .unwrap_err()
        .message
        .contains("too deeply nested"));
    let src = format!("min({})", vec!["x"; 300].join(", "));
    assert!(compiler()
        .compile(&src, Ty::Num)
        .unwrap_err()
        .message
        .starts_with("too many arguments to 'min'"));
}

#[test]
fn bool_variables() {
    let c = compiler();
    assert!(boolean("b", &[("b", 1.0)]));
    assert!(!boolean("b", &[("b", 0.0)]));
    assert!(boolean("not b", &[("b", 0.0)]));
    assert!(boolean("b and x > 0", &[("b", 1.0), ("x", 1.0)]));
    // Non-zero is true, NaN is false.
    let e = c.compile("b == c", Ty::Bool).unwrap();
    assert!(e.eval_bool(&vals(&[("b", 2.0), ("c", 1.0)])));
    assert!(!e.eval_bool(&vals(&[("b", f64::NAN), ("c", 1.0)])));
    assert_eq!(
        c.compile("if(b, 1, 0)", Ty::Num)
            .unwrap()
            .eval_num(&vals(&[("b", -3.0)])),
        1.0
    );
}

#[test]
fn display_round_trips() {
    let c = compiler();
    for src in [
        "-L - 10 * abs(foot.x - com.x) + depth / 10",
        "not x < y or b and -x^-y^2 >= 1e-3",
        "if(b, min(1, 2, x), clamp(x, .5, 2.5E+2))",
        "x ^ y ^ z - -x",
        "b == (x != y)",
    ] {
        let e = c.compile_any(src).unwrap();
        let again = c.compile_any(&e.to_string()).unwrap();
        assert_eq!(again.to_string(), e.to_string(), "{src}");
        assert_eq!(again.program().code(), e.program().code(), "{src}");
    }
}

#[test]
fn schema_api() {
    let mut s = Schema::new();
    assert!(s.is_empty());
    let a = s.add("a.x", Ty::Num);
    let b = s.try_add("flag", Ty::Bool).unwrap();
    assert_eq!((a, b), (VarId(0), VarId(1)));
    assert_eq!(s.lookup("flag"), Some((VarId(1), Ty::Bool)));
    assert_eq!(s.lookup("nope"), None);
    assert_eq!(
        (s.name(a), s.ty(b), s.len()),
        (Some("a.x"), Some(Ty::Bool), 2)
    );
    assert_eq!(s.names().collect::<Vec<_>>(), ["a.x", "flag"]);
    let e = s.try_add("a.x", Ty::Num).unwrap_err();
    assert_eq!(
        e.to_string(),
        "cannot use 'a.x' as a variable name: it is already defined"
    );
    assert_eq!(
        s.try_add("sin", Ty::Num).unwrap_err().reason,
        "'sin' is a function"
    );
    assert_eq!(
        s.try_add("or", Ty::Num).unwrap_err().reason,
        "'or' is a keyword"
    );
    assert_eq!(
        s.try_add("false", Ty::Bool).unwrap_err().reason,
        "'false' is a built-in constant"
    );
    assert!(s.try_add("left-foot", Ty::Num).is_err());
    assert!(s.try_add("", Ty::Num).is_err());
    assert_eq!(s.len(), 2);
    // The compiler keeps its own copy.
    let c = Compiler::new(&s);
    s.add("later", Ty::Num);
    assert!(c.compile("later", Ty::Num).is_err());
    assert_eq!(c.schema().len(), 2);
}

#[test]
#[should_panic(expected = "already defined")]
fn schema_add_panics_on_duplicates() {
    let mut s = Schema::new();
    s.add("x", Ty::Num);
    s.add("x", Ty::Num);
}

#[test]
fn expr_is_clone_send_sync_debug() {
    fn assert_traits<T: Clone + Send + Sync + std::fmt::Debug + 'static>() {}
    assert_traits::<Expr>();
    assert_traits::<Compiler>();
    assert_traits::<ExprError>();
    let e = compiler().compile("x + 1", Ty::Num).unwrap();
    let e2 = e.clone();
    let h = std::thread::spawn(move || e2.eval_num(&vals(&[("x", 1.0)])));
    assert_eq!(h.join().unwrap(), 2.0);
    assert!(format!("{e:?}").contains("Expr"));
}

/// The largest expressions the limits allow compile, print and evaluate on a 1 MiB stack even in
/// a debug build (test threads have 2 MiB): the recursion depth is bounded everywhere.
#[test]
fn limits_fit_comfortably_on_a_small_stack() {
    let n = MAX_DEPTH - 2;
    let cases = [
        format!(
            "{}x{}",
            "(".repeat(2 * MAX_DEPTH + 7),
            ")".repeat(2 * MAX_DEPTH + 7)
        ),
        format!("{}x", "-".repeat(n)),
        format!("{}b", "not ".repeat(n)),
        format!("{}x{}", "clamp(x, y, ".repeat(n / 2), ")".repeat(n / 2)),
        format!("{}x{}", "if(b, x, ".repeat(n), ")".repeat(n)),
        format!("{}x{}", "(x * x + ".repeat(n - 1), ")".repeat(n - 1)),
        vec!["x * y"; n - 1].join(" + "),
        vec!["x"; n].join(" ^ "),
        vec!["(x < y or b)"; n - 3].join(" and "),
    ];
    for src in cases {
        std::thread::Builder::new()
            .stack_size(1 << 20)
            .spawn(move || {
                let e = compiler()
                    .compile_any(&src)
                    .unwrap_or_else(|e| panic!("{e}"));
                let again = compiler().compile_any(&e.to_string()).unwrap();
                assert!(same_value(
                    again.eval_num(&vals(&[])),
                    e.eval_num(&vals(&[]))
                ));
                drop(e.clone());
            })
            .unwrap()
            .join()
            .unwrap();
    }
}

fn same_value(a: f64, b: f64) -> bool {
    a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
}

/// The transcendental functions are libm's (the pure-Rust crate), not the platform's: the same
/// bits everywhere, whether folded at compile time or evaluated with variables. Pinned to the
/// bit patterns libm 0.2 gives, so a change of library shows here. (0.7 ^ 1.3 is one where
/// glibc's pow, correctly rounded, gives the next double up: 0x3FE4207E29C0D5E5.)
#[test]
fn transcendental_functions_are_libms_bit_for_bit_folded_or_not() {
    let cases: &[(&str, f64, u64)] = &[
        ("sin(@)", libm::sin(0.7), 0x3FE49D6E694619B8),
        ("cos(@)", libm::cos(0.7), 0x3FE87996529F9D93),
        ("tan(@)", libm::tan(0.7), 0x3FEAF406C2FC78AE),
        ("exp(@)", libm::exp(0.7), 0x40001C2A61268987),
        ("log(@)", libm::log(0.7), 0xBFD6D3C324E13F50),
        ("@ ^ 1.3", libm::pow(0.7, 1.3), 0x3FE4207E29C0D5E4),
        ("atan2(@, -3)", libm::atan2(0.7, -3.0), 0x40074C83C6FF3011),
        ("sin(@ * 1e6)", libm::sin(0.7e6), 0x3FCFB44BC68252A3),
    ];
    for &(src, want, bits) in cases {
        let got = num(&src.replace('@', "x"), &[("x", 0.7)]);
        assert_eq!(got.to_bits(), want.to_bits(), "{src}");
        assert_eq!(got.to_bits(), bits, "{src}: {:#018X}", got.to_bits());
        // folded: the literal in place of x
        let folded = compiler().compile(&src.replace('@', "0.7"), Ty::Num).unwrap();
        assert_eq!(folded.constant().map(f64::to_bits), Some(want.to_bits()), "{src} folded");
    }
}
