//! Name resolution and type checking: [`Ast`] to a typed tree ([`TNode`]) with lets inlined and
//! constants folded.

use std::collections::HashMap;

use super::eval::{clamp, BinOp, UnOp};
use super::lexer::{is_ident_char, is_ident_start};
use super::parser::{Ast, AstKind, BinaryOp, UnaryOp};
use super::{ExprError, Schema, Ty, CONSTANTS, FUNCTIONS, KEYWORDS, MAX_DEPTH, MAX_SIZE};

/// A checked expression. Every node's type is known from its variant and children:
/// `Num`, `Var`, arithmetic `Un`/`Bin` are numbers; `Bool`, `BoolVar`, comparisons, `Not`, `And`,
/// `Or` are booleans; `If` has its branches' type.
#[derive(Clone, Debug, PartialEq)]
pub(crate) enum TNode {
    Num(f64),
    Bool(bool),
    /// A number variable.
    Var(u32),
    /// A boolean variable.
    BoolVar(u32),
    Un(UnOp, Box<TNode>),
    Bin(BinOp, Box<TNode>, Box<TNode>),
    Clamp(Box<TNode>, Box<TNode>, Box<TNode>),
    And(Box<TNode>, Box<TNode>),
    Or(Box<TNode>, Box<TNode>),
    If(Box<TNode>, Box<TNode>, Box<TNode>),
}

impl TNode {
    fn size(&self) -> usize {
        match self {
            TNode::Num(_) | TNode::Bool(_) | TNode::Var(_) | TNode::BoolVar(_) => 1,
            TNode::Un(_, a) => 1 + a.size(),
            TNode::Bin(_, a, b) | TNode::And(a, b) | TNode::Or(a, b) => 1 + a.size() + b.size(),
            TNode::Clamp(a, b, c) | TNode::If(a, b, c) => 1 + a.size() + b.size() + c.size(),
        }
    }

    fn depth(&self) -> usize {
        match self {
            TNode::Num(_) | TNode::Bool(_) | TNode::Var(_) | TNode::BoolVar(_) => 1,
            TNode::Un(_, a) => 1 + a.depth(),
            TNode::Bin(_, a, b) | TNode::And(a, b) | TNode::Or(a, b) => {
                1 + a.depth().max(b.depth())
            }
            TNode::Clamp(a, b, c) | TNode::If(a, b, c) => {
                1 + a.depth().max(b.depth()).max(c.depth())
            }
        }
    }
}

/// A defined let: its checked tree, ready to be inlined.
#[derive(Clone, Debug)]
pub(crate) struct LetDef {
    pub name: String,
    pub node: TNode,
    pub ty: Ty,
    size: usize,
    depth: usize,
}

impl LetDef {
    pub(crate) fn new(name: String, node: TNode, ty: Ty) -> LetDef {
        let (size, depth) = (node.size(), node.depth());
        LetDef {
            name,
            node,
            ty,
            size,
            depth,
        }
    }
}

/// What names mean while checking.
pub(crate) struct Env<'a> {
    pub schema: &'a Schema,
    pub lets: &'a [LetDef],
    pub let_index: &'a HashMap<String, usize>,
    /// The let being defined (it may not use itself).
    pub defining: Option<&'a str>,
    /// Lets declared after the one being defined (it may not use them).
    pub later: &'a [&'a str],
}

#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Arity {
    Exactly(usize),
    AtLeast(usize),
}

#[derive(Clone, Copy, Debug)]
enum Func {
    Un(UnOp),
    Bin(BinOp),
    /// min / max over two or more arguments.
    Fold(BinOp),
    Clamp,
    If,
}

struct FuncInfo {
    name: &'static str,
    signature: &'static str,
    arity: Arity,
    func: Func,
}

const fn f(name: &'static str, signature: &'static str, arity: Arity, func: Func) -> FuncInfo {
    FuncInfo {
        name,
        signature,
        arity,
        func,
    }
}

/// The function table, in the order of [`FUNCTIONS`].
const FUNCS: &[FuncInfo] = &[
    f("abs", "abs(x)", Arity::Exactly(1), Func::Un(UnOp::Abs)),
    f(
        "min",
        "min(a, b, ...)",
        Arity::AtLeast(2),
        Func::Fold(BinOp::Min),
    ),
    f(
        "max",
        "max(a, b, ...)",
        Arity::AtLeast(2),
        Func::Fold(BinOp::Max),
    ),
    f("sqrt", "sqrt(x)", Arity::Exactly(1), Func::Un(UnOp::Sqrt)),
    f("sin", "sin(x)", Arity::Exactly(1), Func::Un(UnOp::Sin)),
    f("cos", "cos(x)", Arity::Exactly(1), Func::Un(UnOp::Cos)),
    f("tan", "tan(x)", Arity::Exactly(1), Func::Un(UnOp::Tan)),
    f(
        "atan2",
        "atan2(y, x)",
        Arity::Exactly(2),
        Func::Bin(BinOp::Atan2),
    ),
    f("exp", "exp(x)", Arity::Exactly(1), Func::Un(UnOp::Exp)),
    f("log", "log(x)", Arity::Exactly(1), Func::Un(UnOp::Log)),
    f("sign", "sign(x)", Arity::Exactly(1), Func::Un(UnOp::Sign)),
    f(
        "floor",
        "floor(x)",
        Arity::Exactly(1),
        Func::Un(UnOp::Floor),
    ),
    f("clamp", "clamp(x, lo, hi)", Arity::Exactly(3), Func::Clamp),
    f("if", "if(condition, a, b)", Arity::Exactly(3), Func::If),
];

fn func(name: &str) -> Option<&'static FuncInfo> {
    FUNCS.iter().find(|f| f.name == name)
}

/// Why `name` cannot be a variable or let name, if it cannot.
pub(crate) fn name_problem(name: &str) -> Option<String> {
    let valid = !name.is_empty()
        && name.split('.').all(|seg| {
            let mut cs = seg.chars();
            cs.next().is_some_and(is_ident_start) && cs.all(is_ident_char)
        });
    if !valid {
        return Some(
            "a name is letters, digits and '_', not starting with a digit, in parts joined by '.' \
             (like 'foot.x')"
                .to_string(),
        );
    }
    if KEYWORDS.contains(&name) {
        return Some(format!("'{name}' is a keyword"));
    }
    if CONSTANTS.contains(&name) {
        return Some(format!("'{name}' is a built-in constant"));
    }
    if FUNCTIONS.contains(&name) {
        return Some(format!("'{name}' is a function"));
    }
    None
}

use crate::error::suggest;
#[cfg(test)]
use crate::error::edit_distance;

fn did_you_mean(s: Option<&str>) -> String {
    s.map(|s| format!(" (did you mean '{s}'?)"))
        .unwrap_or_default()
}

/// Checks a whole expression; with `expected`, its type must match.
pub(crate) fn check_root(
    env: &Env<'_>,
    src: &str,
    ast: &Ast,
    expected: Option<Ty>,
) -> Result<(TNode, Ty), ExprError> {
    let mut c = Checker { env, src, size: 0 };
    let (node, ty) = c.check(ast, 1).map_err(|e| *e)?;
    if let Some(want) = expected {
        if want != ty {
            return Err(*c.type_error(ast, want, ty, None));
        }
    }
    Ok((node, ty))
}

/// The variable indices a tree reads, sorted and deduplicated.
pub(crate) fn used_vars(node: &TNode) -> Vec<usize> {
    fn walk(n: &TNode, out: &mut Vec<usize>) {
        match n {
            TNode::Num(_) | TNode::Bool(_) => {}
            TNode::Var(i) | TNode::BoolVar(i) => out.push(*i as usize),
            TNode::Un(_, a) => walk(a, out),
            TNode::Bin(_, a, b) | TNode::And(a, b) | TNode::Or(a, b) => {
                walk(a, out);
                walk(b, out);
            }
            TNode::Clamp(a, b, c) | TNode::If(a, b, c) => {
                walk(a, out);
                walk(b, out);
                walk(c, out);
            }
        }
    }
    let mut out = Vec::new();
    walk(node, &mut out);
    out.sort_unstable();
    out.dedup();
    out
}

struct Checker<'a> {
    env: &'a Env<'a>,
    src: &'a str,
    /// Nodes built so far (lets counted at their full expanded size).
    size: usize,
}

/// Where an operand sits, for messages ("the right operand of '+'"). Formatted only on error.
#[derive(Clone, Copy)]
enum Ctx<'s> {
    Left(BinaryOp),
    Right(BinaryOp),
    Operand(UnaryOp),
    Arg(usize, &'s str),
    Condition,
}

impl std::fmt::Display for Ctx<'_> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            Ctx::Left(op) => write!(f, "the left operand of '{}'", op.symbol()),
            Ctx::Right(op) => write!(f, "the right operand of '{}'", op.symbol()),
            Ctx::Operand(UnaryOp::Not) => write!(f, "the operand of 'not'"),
            Ctx::Operand(op) => write!(f, "the operand of unary '{}'", op.symbol()),
            Ctx::Arg(i, name) => write!(f, "argument {} of '{name}'", i + 1),
            Ctx::Condition => write!(f, "the condition of 'if' (argument 1)"),
        }
    }
}

// The recursive functions (check, expect, unary, binary, call) keep small frames: messages are
// built in separate `#[cold]` functions.
impl Checker<'_> {
    fn error(&self, offset: usize, message: String) -> Box<ExprError> {
        Box::new(ExprError::at(self.src, offset, message))
    }

    /// A phrase for what an AST node is: "comparison", "variable 'x'", "'+' expression" ...
    fn describe(&self, ast: &Ast) -> String {
        match &ast.kind {
            AstKind::Num(_) => {
                let text = &self.src[ast.span.start..ast.span.end];
                format!(
                    "the number {}",
                    text.trim_matches(|c: char| c == '(' || c == ')' || c.is_whitespace())
                )
            }
            AstKind::Name(n) => {
                if self.env.let_index.contains_key(n) {
                    format!("let '{n}'")
                } else if CONSTANTS.contains(&n.as_str()) {
                    format!("constant '{n}'")
                } else {
                    format!("variable '{n}'")
                }
            }
            AstKind::Unary(UnaryOp::Not, _) => "'not' expression".to_string(),
            AstKind::Unary(op, _) => format!("'{}' expression", op.symbol()),
            AstKind::Binary(op, _, _) if op.is_comparison() => "comparison".to_string(),
            AstKind::Binary(op, _, _) => format!("'{}' expression", op.symbol()),
            AstKind::Call { name, .. } => format!("call to '{name}'"),
        }
    }

    #[cold]
    #[inline(never)]
    fn type_error(
        &self,
        ast: &Ast,
        want: Ty,
        found: Ty,
        context: Option<Ctx<'_>>,
    ) -> Box<ExprError> {
        let context = context.map(|c| format!(" for {c}")).unwrap_or_default();
        self.error(
            ast.span.start,
            format!(
                "expected {}{context}, found {} ({})",
                want.article_name(),
                found.article_name(),
                self.describe(ast)
            ),
        )
    }

    fn grow(&mut self, by: usize, ast: &Ast) -> Result<(), Box<ExprError>> {
        self.size += by;
        if self.size > MAX_SIZE {
            return Err(self.too_large(ast));
        }
        Ok(())
    }

    #[cold]
    #[inline(never)]
    fn too_large(&self, ast: &Ast) -> Box<ExprError> {
        self.error(
            ast.span.start,
            format!(
                "expression is too large (more than {MAX_SIZE} operations after expanding lets)"
            ),
        )
    }

    /// Checks `ast` and requires type `want`.
    fn expect(
        &mut self,
        ast: &Ast,
        depth: usize,
        want: Ty,
        ctx: Ctx<'_>,
    ) -> Result<TNode, Box<ExprError>> {
        let (node, ty) = self.check(ast, depth)?;
        if ty != want {
            return Err(self.type_error(ast, want, ty, Some(ctx)));
        }
        Ok(node)
    }

    /// `depth` is this node's distance from the root plus one.
    fn check(&mut self, ast: &Ast, depth: usize) -> Result<(TNode, Ty), Box<ExprError>> {
        self.grow(1, ast)?;
        match &ast.kind {
            AstKind::Num(v) => Ok((TNode::Num(*v), Ty::Num)),
            AstKind::Name(name) => self.name(ast, name, depth),
            AstKind::Unary(op, a) => self.unary(*op, a, depth + 1),
            AstKind::Binary(op, a, b) => self.binary(*op, a, b, depth + 1),
            AstKind::Call {
                name,
                name_span,
                args,
            } => self.call(ast, name, *name_span, args, depth + 1),
        }
    }

    fn unary(&mut self, op: UnaryOp, a: &Ast, d: usize) -> Result<(TNode, Ty), Box<ExprError>> {
        let ctx = Ctx::Operand(op);
        Ok(match op {
            UnaryOp::Neg => (un(UnOp::Neg, self.expect(a, d, Ty::Num, ctx)?), Ty::Num),
            UnaryOp::Plus => (self.expect(a, d, Ty::Num, ctx)?, Ty::Num),
            UnaryOp::Not => (not(self.expect(a, d, Ty::Bool, ctx)?), Ty::Bool),
        })
    }

    fn name(&mut self, ast: &Ast, name: &str, depth: usize) -> Result<(TNode, Ty), Box<ExprError>> {
        match name {
            "pi" => return Ok((TNode::Num(std::f64::consts::PI), Ty::Num)),
            "true" => return Ok((TNode::Bool(true), Ty::Bool)),
            "false" => return Ok((TNode::Bool(false), Ty::Bool)),
            _ => {}
        }
        if let Some((id, ty)) = self.env.schema.lookup(name) {
            let i = id.0 as u32;
            return Ok(match ty {
                Ty::Num => (TNode::Var(i), Ty::Num),
                Ty::Bool => (TNode::BoolVar(i), Ty::Bool),
            });
        }
        if let Some(&i) = self.env.let_index.get(name) {
            let def = &self.env.lets[i];
            if depth - 1 + def.depth > MAX_DEPTH {
                return Err(self.let_too_deep(ast, name));
            }
            self.grow(def.size - 1, ast)?;
            return Ok((def.node.clone(), def.ty));
        }
        Err(self.unknown_name(ast, name))
    }

    #[cold]
    #[inline(never)]
    fn let_too_deep(&self, ast: &Ast, name: &str) -> Box<ExprError> {
        self.error(
            ast.span.start,
            format!(
                "expression is too deeply nested after expanding let '{name}' \
                 (more than {MAX_DEPTH} levels)"
            ),
        )
    }

    #[cold]
    #[inline(never)]
    fn unknown_name(&self, ast: &Ast, name: &str) -> Box<ExprError> {
        let at = ast.span.start;
        if self.env.defining == Some(name) {
            return self.error(at, format!("let '{name}' cannot use itself"));
        }
        if self.env.later.contains(&name) {
            let this = self.env.defining.unwrap_or("this let");
            return self.error(
                at,
                format!(
                    "let '{this}' cannot use '{name}', which is defined after it \
                     (a let may use only the lets before it)"
                ),
            );
        }
        if let Some(f) = func(name) {
            return self.error(
                at,
                format!(
                    "'{name}' is a function; call it with arguments, like {}",
                    f.signature
                ),
            );
        }
        let known = self
            .env
            .schema
            .names()
            .chain(self.env.lets.iter().map(|d| d.name.as_str()))
            .chain(CONSTANTS.iter().copied());
        self.error(
            at,
            format!(
                "unknown name '{name}'{}",
                did_you_mean(suggest(name, known))
            ),
        )
    }

    fn binary(
        &mut self,
        op: BinaryOp,
        a: &Ast,
        b: &Ast,
        d: usize,
    ) -> Result<(TNode, Ty), Box<ExprError>> {
        match op {
            BinaryOp::And | BinaryOp::Or => self.logic(op, a, b, d),
            BinaryOp::Eq | BinaryOp::Ne => self.equality(op, a, b, d),
            _ => self.arithmetic(op, a, b, d),
        }
    }

    fn logic(
        &mut self,
        op: BinaryOp,
        a: &Ast,
        b: &Ast,
        d: usize,
    ) -> Result<(TNode, Ty), Box<ExprError>> {
        let x = self.expect(a, d, Ty::Bool, Ctx::Left(op))?;
        let y = self.expect(b, d, Ty::Bool, Ctx::Right(op))?;
        Ok((
            if op == BinaryOp::And {
                and(x, y)
            } else {
                or(x, y)
            },
            Ty::Bool,
        ))
    }

    fn equality(
        &mut self,
        op: BinaryOp,
        a: &Ast,
        b: &Ast,
        d: usize,
    ) -> Result<(TNode, Ty), Box<ExprError>> {
        let (x, tx) = self.check(a, d)?;
        let (y, ty) = self.check(b, d)?;
        if tx != ty {
            return Err(self.mismatched_equality(op, a, tx, b, ty));
        }
        let bop = if op == BinaryOp::Eq {
            BinOp::Eq
        } else {
            BinOp::Ne
        };
        Ok((bin(bop, x, y), Ty::Bool))
    }

    /// Arithmetic and ordering comparisons: two numbers.
    fn arithmetic(
        &mut self,
        op: BinaryOp,
        a: &Ast,
        b: &Ast,
        d: usize,
    ) -> Result<(TNode, Ty), Box<ExprError>> {
        let x = self.expect(a, d, Ty::Num, Ctx::Left(op))?;
        let y = self.expect(b, d, Ty::Num, Ctx::Right(op))?;
        let (bop, ty) = match op {
            BinaryOp::Add => (BinOp::Add, Ty::Num),
            BinaryOp::Sub => (BinOp::Sub, Ty::Num),
            BinaryOp::Mul => (BinOp::Mul, Ty::Num),
            BinaryOp::Div => (BinOp::Div, Ty::Num),
            BinaryOp::Pow => (BinOp::Pow, Ty::Num),
            BinaryOp::Lt => (BinOp::Lt, Ty::Bool),
            BinaryOp::Le => (BinOp::Le, Ty::Bool),
            BinaryOp::Gt => (BinOp::Gt, Ty::Bool),
            BinaryOp::Ge => (BinOp::Ge, Ty::Bool),
            BinaryOp::Eq | BinaryOp::Ne | BinaryOp::And | BinaryOp::Or => unreachable!(),
        };
        Ok((bin(bop, x, y), ty))
    }

    #[cold]
    #[inline(never)]
    fn mismatched_equality(
        &self,
        op: BinaryOp,
        a: &Ast,
        ta: Ty,
        b: &Ast,
        tb: Ty,
    ) -> Box<ExprError> {
        self.error(
            b.span.start,
            format!(
                "'{}' compares two numbers or two booleans, but the left operand is {} ({}) and \
                 the right operand is {} ({})",
                op.symbol(),
                ta.article_name(),
                self.describe(a),
                tb.article_name(),
                self.describe(b)
            ),
        )
    }

    fn call(
        &mut self,
        ast: &Ast,
        name: &str,
        name_span: super::Span,
        args: &[Ast],
        d: usize,
    ) -> Result<(TNode, Ty), Box<ExprError>> {
        let Some(info) = func(name) else {
            return Err(self.unknown_function(name_span, name));
        };
        let n = args.len();
        let arity_ok = match info.arity {
            Arity::Exactly(k) => n == k,
            Arity::AtLeast(k) => n >= k,
        };
        if !arity_ok {
            return Err(self.arity_error(name_span, info, n));
        }
        match info.func {
            Func::Un(op) => self.call_un(op, info.name, args, d),
            Func::Bin(op) => self.call_bin(op, info.name, args, d),
            Func::Fold(op) => self.call_fold(op, ast, name_span, info.name, args, d),
            Func::Clamp => self.call_clamp(args, d),
            Func::If => self.call_if(args, d),
        }
    }

    fn call_un(
        &mut self,
        op: UnOp,
        name: &str,
        args: &[Ast],
        d: usize,
    ) -> Result<(TNode, Ty), Box<ExprError>> {
        let x = self.expect(&args[0], d, Ty::Num, Ctx::Arg(0, name))?;
        Ok((un(op, x), Ty::Num))
    }

    fn call_bin(
        &mut self,
        op: BinOp,
        name: &str,
        args: &[Ast],
        d: usize,
    ) -> Result<(TNode, Ty), Box<ExprError>> {
        let x = self.expect(&args[0], d, Ty::Num, Ctx::Arg(0, name))?;
        let y = self.expect(&args[1], d, Ty::Num, Ctx::Arg(1, name))?;
        Ok((bin(op, x, y), Ty::Num))
    }

    /// min / max: `min(a, b, c) = min(min(a, b), c)`, so each argument nests once more.
    fn call_fold(
        &mut self,
        op: BinOp,
        ast: &Ast,
        at: super::Span,
        name: &str,
        args: &[Ast],
        d: usize,
    ) -> Result<(TNode, Ty), Box<ExprError>> {
        let n = args.len();
        if d + n > MAX_DEPTH {
            return Err(self.too_many_args(at, name));
        }
        let mut acc = self.expect(&args[0], d + n, Ty::Num, Ctx::Arg(0, name))?;
        for (i, a) in args.iter().enumerate().skip(1) {
            let y = self.expect(a, d + n, Ty::Num, Ctx::Arg(i, name))?;
            self.grow(1, ast)?;
            acc = bin(op, acc, y);
        }
        Ok((acc, Ty::Num))
    }

    fn call_clamp(&mut self, args: &[Ast], d: usize) -> Result<(TNode, Ty), Box<ExprError>> {
        let x = self.expect(&args[0], d, Ty::Num, Ctx::Arg(0, "clamp"))?;
        let lo = self.expect(&args[1], d, Ty::Num, Ctx::Arg(1, "clamp"))?;
        let hi = self.expect(&args[2], d, Ty::Num, Ctx::Arg(2, "clamp"))?;
        let node = match (x, lo, hi) {
            (_, TNode::Num(l), TNode::Num(h)) if l > h => {
                return Err(self.reversed_bounds(&args[1], l, h))
            }
            (TNode::Num(x), TNode::Num(l), TNode::Num(h)) => TNode::Num(clamp(x, l, h)),
            (x, l, h) => TNode::Clamp(Box::new(x), Box::new(l), Box::new(h)),
        };
        Ok((node, Ty::Num))
    }

    fn call_if(&mut self, args: &[Ast], d: usize) -> Result<(TNode, Ty), Box<ExprError>> {
        let c = self.expect(&args[0], d, Ty::Bool, Ctx::Condition)?;
        let (a, ta) = self.check(&args[1], d)?;
        let (b, tb) = self.check(&args[2], d)?;
        if ta != tb {
            return Err(self.mismatched_branches(&args[1], ta, &args[2], tb));
        }
        let node = match c {
            TNode::Bool(true) => a,
            TNode::Bool(false) => b,
            c => TNode::If(Box::new(c), Box::new(a), Box::new(b)),
        };
        Ok((node, ta))
    }

    #[cold]
    #[inline(never)]
    fn unknown_function(&self, at: super::Span, name: &str) -> Box<ExprError> {
        let is_value = CONSTANTS.contains(&name)
            || self.env.schema.lookup(name).is_some()
            || self.env.let_index.contains_key(name);
        let message = if is_value {
            format!("'{name}' is not a function")
        } else {
            format!(
                "unknown function '{name}'{}",
                did_you_mean(suggest(name, FUNCTIONS.iter().copied()))
            )
        };
        self.error(at.start, message)
    }

    #[cold]
    #[inline(never)]
    fn arity_error(&self, at: super::Span, info: &FuncInfo, found: usize) -> Box<ExprError> {
        let plural = |k: usize| if k == 1 { "argument" } else { "arguments" };
        let (name, sig) = (info.name, info.signature);
        let message = match info.arity {
            Arity::Exactly(k) => format!("'{name}' takes {k} {}, {sig}; found {found}", plural(k)),
            Arity::AtLeast(k) => {
                format!(
                    "'{name}' takes at least {k} {}, {sig}; found {found}",
                    plural(k)
                )
            }
        };
        self.error(at.start, message)
    }

    #[cold]
    #[inline(never)]
    fn too_many_args(&self, at: super::Span, name: &str) -> Box<ExprError> {
        self.error(
            at.start,
            format!("too many arguments to '{name}' (the nesting limit is {MAX_DEPTH})"),
        )
    }

    #[cold]
    #[inline(never)]
    fn reversed_bounds(&self, lo: &Ast, l: f64, h: f64) -> Box<ExprError> {
        self.error(
            lo.span.start,
            format!("'clamp': the lower bound {l} is greater than the upper bound {h}"),
        )
    }

    #[cold]
    #[inline(never)]
    fn mismatched_branches(&self, a: &Ast, ta: Ty, b: &Ast, tb: Ty) -> Box<ExprError> {
        self.error(
            b.span.start,
            format!(
                "the two branches of 'if' must have the same type, but the first is {} ({}) and \
                 the second is {} ({})",
                ta.article_name(),
                self.describe(a),
                tb.article_name(),
                self.describe(b)
            ),
        )
    }
}

// Builders that fold constants. Folding uses the same `apply` as evaluation, so it is exact.

fn un(op: UnOp, a: TNode) -> TNode {
    match a {
        TNode::Num(x) => TNode::Num(op.apply(x)),
        a => TNode::Un(op, Box::new(a)),
    }
}

fn not(a: TNode) -> TNode {
    match a {
        TNode::Bool(b) => TNode::Bool(!b),
        TNode::Un(UnOp::Not, inner) => *inner,
        a => TNode::Un(UnOp::Not, Box::new(a)),
    }
}

fn const_value(n: &TNode) -> Option<f64> {
    match n {
        TNode::Num(x) => Some(*x),
        TNode::Bool(b) => Some(if *b { 1.0 } else { 0.0 }),
        _ => None,
    }
}

fn bin(op: BinOp, a: TNode, b: TNode) -> TNode {
    if let (Some(x), Some(y)) = (const_value(&a), const_value(&b)) {
        let v = op.apply(x, y);
        return if op.is_comparison() {
            TNode::Bool(v != 0.0)
        } else {
            TNode::Num(v)
        };
    }
    if op == BinOp::Pow && matches!(b, TNode::Num(y) if y == 2.0) {
        return TNode::Un(UnOp::Square, Box::new(a));
    }
    TNode::Bin(op, Box::new(a), Box::new(b))
}

fn and(a: TNode, b: TNode) -> TNode {
    match (a, b) {
        (TNode::Bool(false), _) | (_, TNode::Bool(false)) => TNode::Bool(false),
        (TNode::Bool(true), x) | (x, TNode::Bool(true)) => x,
        (a, b) => TNode::And(Box::new(a), Box::new(b)),
    }
}

fn or(a: TNode, b: TNode) -> TNode {
    match (a, b) {
        (TNode::Bool(true), _) | (_, TNode::Bool(true)) => TNode::Bool(true),
        (TNode::Bool(false), x) | (x, TNode::Bool(false)) => x,
        (a, b) => TNode::Or(Box::new(a), Box::new(b)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn function_table_matches_public_list() {
        let names: Vec<&str> = FUNCS.iter().map(|f| f.name).collect();
        assert_eq!(names, FUNCTIONS);
    }

    #[test]
    fn edit_distances() {
        assert_eq!(edit_distance("fot.y", "foot.y"), 1);
        assert_eq!(edit_distance("depht", "depth"), 1);
        assert_eq!(edit_distance("abc", "abc"), 0);
        assert_eq!(edit_distance("", "abc"), 3);
        assert_eq!(edit_distance("kitten", "sitting"), 3);
    }

    #[test]
    fn suggestions() {
        let c = ["foot.y", "head.y", "L", "t", "depth", "com.x"];
        assert_eq!(suggest("fot.y", c.iter().copied()), Some("foot.y"));
        assert_eq!(suggest("hed.y", c.iter().copied()), Some("head.y"));
        assert_eq!(suggest("l", c.iter().copied()), Some("L"));
        assert_eq!(suggest("x", c.iter().copied()), None);
        assert_eq!(suggest("zzzzzz", c.iter().copied()), None);
        assert_eq!(suggest("Depth", c.iter().copied()), Some("depth"));
    }

    #[test]
    fn names() {
        assert_eq!(name_problem("foot.x"), None);
        assert_eq!(name_problem("_a.b2"), None);
        assert!(name_problem("").is_some());
        assert!(name_problem("2x").is_some());
        assert!(name_problem("a..b").is_some());
        assert!(name_problem("a.").is_some());
        assert!(name_problem("a b").is_some());
        assert!(name_problem("foot-left").is_some());
        assert_eq!(name_problem("and"), Some("'and' is a keyword".to_string()));
        assert_eq!(
            name_problem("pi"),
            Some("'pi' is a built-in constant".to_string())
        );
        assert_eq!(
            name_problem("sqrt"),
            Some("'sqrt' is a function".to_string())
        );
        assert_eq!(name_problem("foot.and"), None);
    }

    #[test]
    fn folding_builders() {
        let x = || TNode::Var(0);
        assert_eq!(
            bin(BinOp::Add, TNode::Num(1.0), TNode::Num(2.0)),
            TNode::Num(3.0)
        );
        assert_eq!(
            bin(BinOp::Lt, TNode::Num(1.0), TNode::Num(2.0)),
            TNode::Bool(true)
        );
        assert_eq!(
            bin(BinOp::Eq, TNode::Bool(true), TNode::Bool(false)),
            TNode::Bool(false)
        );
        assert_eq!(and(TNode::Bool(true), TNode::BoolVar(1)), TNode::BoolVar(1));
        assert_eq!(
            and(TNode::BoolVar(1), TNode::Bool(false)),
            TNode::Bool(false)
        );
        assert_eq!(or(TNode::Bool(false), TNode::BoolVar(1)), TNode::BoolVar(1));
        assert_eq!(or(TNode::BoolVar(1), TNode::Bool(true)), TNode::Bool(true));
        assert_eq!(not(not(TNode::BoolVar(1))), TNode::BoolVar(1));
        assert_eq!(un(UnOp::Neg, x()), TNode::Un(UnOp::Neg, Box::new(x())));
        assert_eq!(
            bin(BinOp::Pow, x(), TNode::Num(2.0)),
            TNode::Un(UnOp::Square, Box::new(x()))
        );
        assert_eq!(
            bin(BinOp::Pow, TNode::Num(-3.0), TNode::Num(2.0)),
            TNode::Num(9.0)
        );
        assert!(matches!(un(UnOp::Sqrt, TNode::Num(-1.0)), TNode::Num(v) if v.is_nan()));
    }
}
