//! Pratt parser: tokens to an [`Ast`] with spans.
//!
//! Binding powers, low to high (`l` = left, `r` = right; `r == l` is right-associative):
//!
//! | operator               | l  | r  |                          |
//! |------------------------|----|----|--------------------------|
//! | `or` `\|\|`            | 2  | 3  | left                     |
//! | `and` `&&`             | 4  | 5  | left                     |
//! | `not` `!` (prefix)     |    | 6  |                          |
//! | `< <= > >= == !=`      | 8  | 9  | non-associative          |
//! | `+ -`                  | 10 | 11 | left                     |
//! | `* /`                  | 12 | 13 | left                     |
//! | unary `-` `+` (prefix) |    | 14 |                          |
//! | `^`                    | 16 | 16 | right; its right operand may start with a unary sign |

use std::fmt;

use super::lexer::{describe, lex, Tok, Token};
use super::{line_col, ExprError, Span, MAX_DEPTH};

/// A parsed expression. `span` covers the whole node, including enclosing parentheses.
#[derive(Clone, Debug, PartialEq)]
pub struct Ast {
    pub kind: AstKind,
    pub span: Span,
    /// Nesting depth of operations below and including this node (leaves are 1).
    pub(crate) depth: usize,
}

#[derive(Clone, Debug, PartialEq)]
pub enum AstKind {
    Num(f64),
    Name(String),
    Unary(UnaryOp, Box<Ast>),
    Binary(BinaryOp, Box<Ast>, Box<Ast>),
    Call {
        name: String,
        name_span: Span,
        args: Vec<Ast>,
    },
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum UnaryOp {
    Neg,
    Plus,
    Not,
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum BinaryOp {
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

impl BinaryOp {
    pub fn symbol(self) -> &'static str {
        use BinaryOp::*;
        match self {
            Add => "+",
            Sub => "-",
            Mul => "*",
            Div => "/",
            Pow => "^",
            Lt => "<",
            Le => "<=",
            Gt => ">",
            Ge => ">=",
            Eq => "==",
            Ne => "!=",
            And => "and",
            Or => "or",
        }
    }

    pub fn is_comparison(self) -> bool {
        use BinaryOp::*;
        matches!(self, Lt | Le | Gt | Ge | Eq | Ne)
    }
}

impl UnaryOp {
    pub fn symbol(self) -> &'static str {
        match self {
            UnaryOp::Neg => "-",
            UnaryOp::Plus => "+",
            UnaryOp::Not => "not",
        }
    }
}

const NOT_BP: u8 = 6;
/// Limit on the parser's recursion (parentheses and operands). Generous enough that the fully
/// parenthesised Display of any tree within `MAX_DEPTH` re-parses.
const MAX_NESTING: usize = 2 * MAX_DEPTH + 8;
const UNARY_BP: u8 = 14;

/// (operator, left binding power, right binding power) of an infix token.
fn infix(tok: Tok) -> Option<(BinaryOp, u8, u8)> {
    use BinaryOp::*;
    Some(match tok {
        Tok::Or => (Or, 2, 3),
        Tok::And => (And, 4, 5),
        Tok::Lt => (Lt, 8, 9),
        Tok::Le => (Le, 8, 9),
        Tok::Gt => (Gt, 8, 9),
        Tok::Ge => (Ge, 8, 9),
        Tok::EqEq => (Eq, 8, 9),
        Tok::Ne => (Ne, 8, 9),
        Tok::Plus => (Add, 10, 11),
        Tok::Minus => (Sub, 10, 11),
        Tok::Star => (Mul, 12, 13),
        Tok::Slash => (Div, 12, 13),
        Tok::Caret => (Pow, 16, 16),
        _ => return None,
    })
}

/// Parses an expression source into an [`Ast`] (syntax only: names and types are checked by the
/// [`Compiler`](super::Compiler)).
pub fn parse(src: &str) -> Result<Ast, ExprError> {
    let toks = lex(src)?;
    let mut p = Parser {
        src,
        toks,
        pos: 0,
        nesting: 0,
    };
    if p.peek().tok == Tok::Eof {
        return Err(ExprError::at(src, src.len(), "empty expression"));
    }
    let ast = p.expr(0).map_err(|e| *e)?;
    let t = p.peek();
    match t.tok {
        Tok::Eof => Ok(*ast),
        Tok::RParen => Err(*p.error_at(t.span.start, "unmatched ')'".to_string())),
        _ => Err(*p.error_at(
            t.span.start,
            format!(
                "expected an operator or the end of the expression, found {}",
                p.describe(&t)
            ),
        )),
    }
}

/// Results inside the parser are boxed both ways to keep the recursive frames small.
type PResult = Result<Box<Ast>, Box<ExprError>>;

struct Parser<'a> {
    src: &'a str,
    toks: Vec<Token>,
    pos: usize,
    nesting: usize,
}

impl Parser<'_> {
    fn peek(&self) -> Token {
        self.toks[self.pos.min(self.toks.len() - 1)]
    }

    fn bump(&mut self) -> Token {
        let t = self.peek();
        if t.tok != Tok::Eof {
            self.pos += 1;
        }
        t
    }

    fn describe(&self, t: &Token) -> String {
        describe(self.src, t)
    }

    fn error_at(&self, offset: usize, message: String) -> Box<ExprError> {
        Box::new(ExprError::at(self.src, offset, message))
    }

    /// "column 3" if `offset` is on the same line as `here`, else "line 1, column 3".
    fn place(&self, offset: usize, here: usize) -> String {
        let (l, c) = line_col(self.src, offset);
        let (hl, _) = line_col(self.src, here);
        if l == hl {
            format!("column {c}")
        } else {
            format!("line {l}, column {c}")
        }
    }

    // The recursive functions below keep their frames small (errors are built in separate
    // `#[cold]` functions) so that deep nesting stays far from any thread's stack limit, even
    // in debug builds.

    fn node(&self, kind: AstKind, span: Span, depth: usize) -> PResult {
        if depth > MAX_DEPTH {
            return Err(self.too_deep(span.start));
        }
        Ok(Box::new(Ast { kind, span, depth }))
    }

    #[cold]
    #[inline(never)]
    fn too_deep(&self, offset: usize) -> Box<ExprError> {
        self.error_at(
            offset,
            format!("expression is too deeply nested (more than {MAX_DEPTH} levels)"),
        )
    }

    fn expr(&mut self, min_bp: u8) -> PResult {
        self.nesting += 1;
        if self.nesting > MAX_NESTING {
            return Err(self.too_deep(self.peek().span.start));
        }
        let mut lhs = self.prefix()?;
        // Whether `lhs` is a comparison built by this loop (not parenthesised).
        let mut lhs_is_comparison = false;
        while let Some((op, lbp, rbp)) = infix(self.peek().tok) {
            if lbp < min_bp {
                break;
            }
            if op.is_comparison() && lhs_is_comparison {
                return Err(self.chained(op));
            }
            self.bump();
            let rhs = self.expr(rbp)?;
            lhs = self.binary(op, lhs, rhs)?;
            lhs_is_comparison = op.is_comparison();
        }
        self.nesting -= 1;
        Ok(lhs)
    }

    fn binary(&self, op: BinaryOp, lhs: Box<Ast>, rhs: Box<Ast>) -> PResult {
        let span = lhs.span.to(rhs.span);
        let depth = 1 + lhs.depth.max(rhs.depth);
        self.node(AstKind::Binary(op, lhs, rhs), span, depth)
    }

    #[cold]
    #[inline(never)]
    fn chained(&self, op: BinaryOp) -> Box<ExprError> {
        self.error_at(
            self.peek().span.start,
            format!(
                "comparisons cannot be chained: '{}' follows another comparison \
                 (write 'a < b and b < c', or add parentheses)",
                op.symbol()
            ),
        )
    }

    fn prefix(&mut self) -> PResult {
        let t = self.bump();
        match t.tok {
            Tok::Num(v) => self.node(AstKind::Num(v), t.span, 1),
            Tok::Ident if self.peek().tok == Tok::LParen => self.call(t),
            Tok::Ident => {
                let name = self.src[t.span.start..t.span.end].to_string();
                self.node(AstKind::Name(name), t.span, 1)
            }
            Tok::LParen => self.paren(t),
            Tok::Minus => self.unary(t, UnaryOp::Neg, UNARY_BP),
            Tok::Plus => self.unary(t, UnaryOp::Plus, UNARY_BP),
            Tok::Not => self.unary(t, UnaryOp::Not, NOT_BP),
            _ => Err(self.operand_expected(t)),
        }
    }

    fn unary(&mut self, t: Token, op: UnaryOp, bp: u8) -> PResult {
        let operand = self.expr(bp)?;
        let span = t.span.to(operand.span);
        let depth = 1 + operand.depth;
        self.node(AstKind::Unary(op, operand), span, depth)
    }

    /// `( expr )`; `open` has been consumed. The span grows to cover the parentheses.
    fn paren(&mut self, open: Token) -> PResult {
        let mut inner = self.expr(0)?;
        let close = self.peek();
        if close.tok != Tok::RParen {
            return Err(self.unclosed(open, close));
        }
        self.bump();
        inner.span = open.span.to(close.span);
        Ok(inner)
    }

    #[cold]
    #[inline(never)]
    fn unclosed(&self, open: Token, found: Token) -> Box<ExprError> {
        self.error_at(
            found.span.start,
            format!(
                "expected ')' to close '(' at {}, found {}",
                self.place(open.span.start, found.span.start),
                self.describe(&found)
            ),
        )
    }

    /// `t` (already consumed) cannot start an operand.
    #[cold]
    #[inline(never)]
    fn operand_expected(&self, t: Token) -> Box<ExprError> {
        let index = if t.tok == Tok::Eof {
            self.pos
        } else {
            self.pos - 1
        };
        let prev = index.checked_sub(1).map(|i| self.toks[i]);
        let what = match prev {
            Some(p) if p.tok == Tok::LParen && t.tok == Tok::RParen => {
                "expected an expression inside '()'".to_string()
            }
            Some(p) => format!(
                "expected a number, a name or '(' after {}",
                self.describe(&p)
            ),
            None => "expected a number, a name or '('".to_string(),
        };
        self.error_at(t.span.start, format!("{what}, found {}", self.describe(&t)))
    }

    /// `name ( [expr {, expr}] )`; the name token has been consumed, `(` is next.
    fn call(&mut self, name_tok: Token) -> PResult {
        let open = self.bump();
        let mut args = Vec::new();
        let close = if self.peek().tok == Tok::RParen {
            self.bump()
        } else {
            loop {
                args.push(*self.expr(0)?);
                let t = self.bump();
                match t.tok {
                    Tok::Comma => {}
                    Tok::RParen => break t,
                    _ => return Err(self.bad_call(name_tok, open, t)),
                }
            }
        };
        let name = self.src[name_tok.span.start..name_tok.span.end].to_string();
        let depth = 1 + args.iter().map(|a| a.depth).max().unwrap_or(0);
        let span = name_tok.span.to(close.span);
        self.node(
            AstKind::Call {
                name,
                name_span: name_tok.span,
                args,
            },
            span,
            depth,
        )
    }

    #[cold]
    #[inline(never)]
    fn bad_call(&self, name: Token, open: Token, found: Token) -> Box<ExprError> {
        self.error_at(
            found.span.start,
            format!(
                "expected ',' or ')' in the call to '{}' opened at {}, found {}",
                &self.src[name.span.start..name.span.end],
                self.place(open.span.start, found.span.start),
                self.describe(&found)
            ),
        )
    }
}

/// Fully parenthesised, so that printing and re-parsing gives the same tree:
/// `-x^2 + 1` prints as `((-(x ^ 2.0)) + 1.0)`.
impl fmt::Display for Ast {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match &self.kind {
            AstKind::Num(v) => write_number(f, *v),
            AstKind::Name(n) => f.write_str(n),
            AstKind::Unary(UnaryOp::Not, a) => write!(f, "(not {a})"),
            AstKind::Unary(op, a) => write!(f, "({}{a})", op.symbol()),
            AstKind::Binary(op, a, b) => write!(f, "({a} {} {b})", op.symbol()),
            AstKind::Call { name, args, .. } => {
                write!(f, "{name}(")?;
                for (i, a) in args.iter().enumerate() {
                    if i > 0 {
                        f.write_str(", ")?;
                    }
                    write!(f, "{a}")?;
                }
                f.write_str(")")
            }
        }
    }
}

/// A literal that the lexer reads back as the same `f64` (shortest round-trip form).
fn write_number(f: &mut fmt::Formatter<'_>, v: f64) -> fmt::Result {
    if v.is_nan() {
        f.write_str("(0.0 / 0.0)")
    } else if v.is_infinite() {
        f.write_str(if v > 0.0 {
            "(1.0 / 0.0)"
        } else {
            "(-(1.0 / 0.0))"
        })
    } else if v.is_sign_negative() {
        write!(f, "(-{:?})", -v)
    } else {
        write!(f, "{v:?}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parses and prints fully parenthesised.
    fn p(src: &str) -> String {
        parse(src)
            .unwrap_or_else(|e| panic!("{src}: {e}"))
            .to_string()
    }

    fn err(src: &str) -> ExprError {
        parse(src).unwrap_err()
    }

    #[test]
    fn arithmetic_precedence_and_associativity() {
        assert_eq!(p("a + b * c"), "(a + (b * c))");
        assert_eq!(p("a * b + c"), "((a * b) + c)");
        assert_eq!(p("a - b - c"), "((a - b) - c)");
        assert_eq!(p("a / b / c"), "((a / b) / c)");
        assert_eq!(p("a - b + c"), "((a - b) + c)");
        assert_eq!(p("a / b * c"), "((a / b) * c)");
        assert_eq!(p("a * b ^ c"), "(a * (b ^ c))");
        assert_eq!(p("a ^ b * c"), "((a ^ b) * c)");
        assert_eq!(p("2^3^2"), "(2.0 ^ (3.0 ^ 2.0))");
        assert_eq!(p("(2^3)^2"), "((2.0 ^ 3.0) ^ 2.0)");
    }

    #[test]
    fn unary_signs() {
        assert_eq!(p("-x^2"), "(-(x ^ 2.0))");
        assert_eq!(p("(-x)^2"), "((-x) ^ 2.0)");
        assert_eq!(p("2^-x"), "(2.0 ^ (-x))");
        assert_eq!(p("2^-x^2"), "(2.0 ^ (-(x ^ 2.0)))");
        assert_eq!(p("2^-x*3"), "((2.0 ^ (-x)) * 3.0)");
        assert_eq!(p("-a * b"), "((-a) * b)");
        assert_eq!(p("a * -b"), "(a * (-b))");
        assert_eq!(p("a - -b"), "(a - (-b))");
        assert_eq!(p("--x"), "(-(-x))");
        assert_eq!(p("+x - +y"), "((+x) - (+y))");
        assert_eq!(p("-L - 10"), "((-L) - 10.0)");
    }

    #[test]
    fn logic_precedence() {
        assert_eq!(p("a or b and c"), "(a or (b and c))");
        assert_eq!(p("a and b or c"), "((a and b) or c)");
        assert_eq!(p("a and b and c"), "((a and b) and c)");
        assert_eq!(p("a or b or c"), "((a or b) or c)");
        assert_eq!(p("not a and b"), "((not a) and b)");
        assert_eq!(p("not a or b"), "((not a) or b)");
        assert_eq!(p("a and not b"), "(a and (not b))");
        assert_eq!(p("not a < b"), "(not (a < b))");
        assert_eq!(p("not not a"), "(not (not a))");
        assert_eq!(p("!a && b || c"), "(((not a) and b) or c)");
        assert_eq!(p("a < b and c > d"), "((a < b) and (c > d))");
        assert_eq!(p("a + 1 < b * 2"), "((a + 1.0) < (b * 2.0))");
        assert_eq!(p("a == b"), "(a == b)");
        assert_eq!(p("-a < -b"), "((-a) < (-b))");
        assert_eq!(
            p("foot.y < 0 and head.y < 0"),
            "((foot.y < 0.0) and (head.y < 0.0))"
        );
        assert_eq!(
            p("(foot.y > 0.5) and (L > 0.0)"),
            "((foot.y > 0.5) and (L > 0.0))"
        );
    }

    #[test]
    fn comparisons_are_not_associative() {
        for (src, col) in [
            ("a < b < c", 7),
            ("a == b != c", 8),
            ("a<b<=c", 4),
            ("not a < b > c", 11),
        ] {
            let e = err(src);
            assert_eq!(e.col, col, "{src}");
            assert!(
                e.message.starts_with("comparisons cannot be chained"),
                "{src}: {}",
                e.message
            );
        }
        assert_eq!(
            err("a < b < c").message,
            "comparisons cannot be chained: '<' follows another comparison \
             (write 'a < b and b < c', or add parentheses)"
        );
        // With parentheses it parses (and is then a type error for the checker).
        assert_eq!(p("(a < b) < c"), "((a < b) < c)");
        assert_eq!(p("a < (b < c)"), "(a < (b < c))");
    }

    #[test]
    fn calls() {
        assert_eq!(p("min(a, b, c)"), "min(a, b, c)");
        assert_eq!(p("f()"), "f()");
        assert_eq!(p("atan2(y, x) + 1"), "(atan2(y, x) + 1.0)");
        assert_eq!(p("if(a < b, -1, 2^x)"), "if((a < b), (-1.0), (2.0 ^ x))");
        assert_eq!(p("-abs(x)^2"), "(-(abs(x) ^ 2.0))");
    }

    #[test]
    fn spans() {
        let a = parse(" (x + 1) * y").unwrap();
        assert_eq!(a.span, Span::new(1, 12));
        let AstKind::Binary(_, l, r) = &a.kind else {
            panic!()
        };
        assert_eq!(l.span, Span::new(1, 8));
        assert_eq!(r.span, Span::new(11, 12));
        let a = parse("abs( x )").unwrap();
        let AstKind::Call { name_span, .. } = &a.kind else {
            panic!()
        };
        assert_eq!((*name_span, a.span), (Span::new(0, 3), Span::new(0, 8)));
    }

    #[test]
    fn syntax_errors_with_positions() {
        let e = err("");
        assert_eq!(
            (e.offset, e.line, e.col, e.message.as_str()),
            (0, 1, 1, "empty expression")
        );
        assert_eq!(err("  \n ").message, "empty expression");
        let e = err("1 +");
        assert_eq!((e.offset, e.col), (3, 4));
        assert_eq!(
            e.message,
            "expected a number, a name or '(' after '+', found end of expression"
        );
        let e = err("* 2");
        assert_eq!(
            (e.col, e.message.as_str()),
            (1, "expected a number, a name or '(', found '*'")
        );
        let e = err("((x + 1)");
        assert_eq!((e.offset, e.col), (8, 9));
        assert_eq!(
            e.message,
            "expected ')' to close '(' at column 1, found end of expression"
        );
        let e = err("2 * (x + 1");
        assert_eq!(
            e.message,
            "expected ')' to close '(' at column 5, found end of expression"
        );
        let e = err("(x\n + 1 y");
        assert_eq!((e.line, e.col), (2, 6));
        assert_eq!(
            e.message,
            "expected ')' to close '(' at line 1, column 1, found name 'y'"
        );
        let e = err("x + 1)");
        assert_eq!((e.col, e.message.as_str()), (6, "unmatched ')'"));
        let e = err("x y");
        assert_eq!(e.col, 3);
        assert_eq!(
            e.message,
            "expected an operator or the end of the expression, found name 'y'"
        );
        let e = err("min(a b)");
        assert_eq!(e.col, 7);
        assert_eq!(
            e.message,
            "expected ',' or ')' in the call to 'min' opened at column 4, found name 'b'"
        );
        let e = err("min(a,)");
        assert_eq!(e.col, 7);
        assert_eq!(
            e.message,
            "expected a number, a name or '(' after ',', found ')'"
        );
        let e = err("()");
        assert_eq!(
            (e.col, e.message.as_str()),
            (2, "expected an expression inside '()', found ')'")
        );
        let e = err("a <");
        assert_eq!(
            e.message,
            "expected a number, a name or '(' after '<', found end of expression"
        );
        let e = err("not");
        assert_eq!(
            e.message,
            "expected a number, a name or '(' after 'not', found end of expression"
        );
    }

    #[test]
    fn multi_line_columns_count_from_line_start() {
        let src = "foot.y < 0\n  and\n    head.y < ";
        let e = err(src);
        assert_eq!((e.line, e.col, e.offset), (3, 14, src.len()));
        let e = err("x +\n\t$");
        assert_eq!((e.line, e.col), (2, 2));
        let e = err("x +\r\n  )");
        assert_eq!((e.line, e.col), (2, 3));
    }

    #[test]
    fn nesting_limit() {
        let n = MAX_NESTING + 1;
        let deep = format!("{}x{}", "(".repeat(n), ")".repeat(n));
        assert!(err(&deep).message.contains("too deeply nested"));
        let ok = format!(
            "{}x{}",
            "(".repeat(MAX_NESTING - 1),
            ")".repeat(MAX_NESTING - 1)
        );
        assert_eq!(p(&ok), "x");
        let long_sum = vec!["x"; MAX_DEPTH + 5].join(" + ");
        assert!(err(&long_sum).message.contains("too deeply nested"));
        let negs = format!("{}x", "-".repeat(MAX_DEPTH + 5));
        assert!(err(&negs).message.contains("too deeply nested"));
    }

    #[test]
    fn display_reparses_to_same_tree() {
        for src in [
            "-L - 10 * abs(cm_offset) + depth / 10",
            "not a < b or c and -x^-y^2 >= 1e-3",
            "if(a, min(1, 2, 3), clamp(x, .5, 2.5E+2))",
            "5e-324 + 1e300 * 0.1",
        ] {
            let once = p(src);
            assert_eq!(p(&once), once, "{src}");
        }
    }
}
