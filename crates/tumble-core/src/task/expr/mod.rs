//! The task expression language (lexer, parser, checker, evaluator).
//!
//! Score and prune expressions in task files are strings such as
//! `"-L - 10 * abs(cm_offset) + depth / 10"` or `"foot.y < 0 and head.y < 0"`. They are parsed and
//! type-checked once by a [`Compiler`] into an [`Expr`], a flat bytecode program that evaluates
//! without allocating and without recursion. A task file is data: nothing here can run code.
//!
//! The language is described in `docs/expressions.md`. In short:
//!
//! - numbers (`1`, `1.5`, `.5`, `1e-3`), the constants `pi`, `true`, `false`;
//! - variables: dotted names (`foot.x`, `com.vx`, `L`) declared by the caller in a [`Schema`];
//! - `+ - * / ^`, comparisons `< <= > >= == !=` (not chainable), `and or not` (`&& || !`);
//! - functions `abs min max sqrt sin cos tan atan2 exp log sign floor clamp if`;
//! - two types, number and boolean, checked before anything runs;
//! - `let` definitions, each using only variables and earlier lets.
//!
//! ```
//! use tumble_core::task::expr::{Compiler, Schema, Ty};
//! let mut schema = Schema::new();
//! let foot_y = schema.add("foot.y", Ty::Num);
//! let l = schema.add("L", Ty::Num);
//! let mut c = Compiler::new(&schema);
//! c.define_let("up", "foot.y > 0.5").unwrap();
//! let prune = c.compile("up and L > 0", Ty::Bool).unwrap();
//! let mut vars = vec![0.0; schema.len()];
//! vars[foot_y.0] = 1.0;
//! vars[l.0] = 2.0;
//! assert!(prune.eval_bool(&vars));
//! assert_eq!(prune.used_vars(), &[foot_y, l]);
//! ```

mod check;
mod comparisons;
mod eval;
mod lexer;
mod parser;

#[cfg(test)]
mod proptests;
#[cfg(test)]
mod tests;

use std::collections::HashMap;
use std::fmt;

pub(crate) use comparisons::Comparisons;
pub use parser::{parse, Ast, AstKind, BinaryOp, UnaryOp};

/// The functions of the language, in the order the documentation lists them.
pub const FUNCTIONS: &[&str] = &[
    "abs", "min", "max", "sqrt", "sin", "cos", "tan", "atan2", "exp", "log", "sign", "floor",
    "clamp", "if",
];

/// Built-in constant names: `pi` (a number), `true` and `false` (booleans).
pub const CONSTANTS: &[&str] = &["pi", "true", "false"];

/// Words with a meaning of their own: they cannot name a variable or a let.
pub const KEYWORDS: &[&str] = &["and", "or", "not"];

/// Deepest nesting of operations accepted (after expanding lets). Deeper expressions are refused
/// at compile time so that nothing downstream can overflow a stack.
pub const MAX_DEPTH: usize = 256;

/// Largest number of operations accepted in one expression after expanding lets.
pub const MAX_SIZE: usize = 10_000;

/// The type of an expression or a variable.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Ty {
    /// A floating-point number (`f64`).
    Num,
    /// A boolean; stored as `0.0` / `1.0` in a value slice.
    Bool,
}

impl Ty {
    /// "a number" / "a boolean", for messages.
    pub fn article_name(self) -> &'static str {
        match self {
            Ty::Num => "a number",
            Ty::Bool => "a boolean",
        }
    }
}

impl fmt::Display for Ty {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Ty::Num => "number",
            Ty::Bool => "boolean",
        })
    }
}

/// A variable: an index into the value slice the caller passes to [`Expr::eval_num`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct VarId(pub usize);

/// A byte range `start..end` in an expression's source.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Span {
    pub start: usize,
    pub end: usize,
}

impl Span {
    pub(crate) fn new(start: usize, end: usize) -> Span {
        Span { start, end }
    }
    pub(crate) fn to(self, other: Span) -> Span {
        Span::new(self.start, other.end)
    }
}

/// An error in an expression: where (byte offset, 1-based line and column, counted in characters
/// from the start of the line, within the expression's own source) and what was expected.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("line {line}, column {col}: {message}")]
pub struct ExprError {
    pub offset: usize,
    pub line: u32,
    pub col: u32,
    pub message: String,
}

impl ExprError {
    /// An error at byte `offset` of `src` (clamped to the source and to a character boundary).
    pub fn at(src: &str, offset: usize, message: impl Into<String>) -> ExprError {
        let mut offset = offset.min(src.len());
        while !src.is_char_boundary(offset) {
            offset -= 1;
        }
        let (line, col) = line_col(src, offset);
        ExprError {
            offset,
            line,
            col,
            message: message.into(),
        }
    }

    /// The offending line of `src` with a caret under the error, then the message:
    ///
    /// ```text
    /// foot.y < 0 and hed.y < 0
    ///                ^ unknown name 'hed.y' (did you mean 'head.y'?)
    /// ```
    pub fn snippet(&self, src: &str) -> String {
        let offset = self.offset.min(src.len());
        let start = src[..offset].rfind('\n').map_or(0, |i| i + 1);
        let end = src[offset..].find('\n').map_or(src.len(), |i| offset + i);
        let line = src[start..end].trim_end_matches('\r');
        let pad: String = src[start..offset]
            .chars()
            .map(|c| if c == '\t' { '\t' } else { ' ' })
            .collect();
        format!("{line}\n{pad}^ {}", self.message)
    }
}

/// 1-based line and column (in characters) of byte `offset` in `src`.
pub(crate) fn line_col(src: &str, offset: usize) -> (u32, u32) {
    let before = &src[..offset];
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let col = before[line_start..].chars().count() + 1;
    (line as u32, col as u32)
}

/// The variable could not be added to a [`Schema`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("cannot use '{name}' as a variable name: {reason}")]
pub struct SchemaError {
    pub name: String,
    pub reason: String,
}

/// The variables an expression may use, with their types. Built by the task layer (point names,
/// joint names, `L`, `depth`, `t` ...); this module hard-codes none of them.
#[derive(Clone, Debug, Default)]
pub struct Schema {
    vars: Vec<(String, Ty)>,
    index: HashMap<String, VarId>,
}

impl Schema {
    pub fn new() -> Schema {
        Schema::default()
    }

    /// Adds a variable and returns its index in the value slice (indices are given in order,
    /// from 0).
    ///
    /// # Panics
    /// If the name is not a valid identifier, is reserved, or is already present; use
    /// [`Schema::try_add`] for names that come from user data.
    pub fn add(&mut self, name: &str, ty: Ty) -> VarId {
        match self.try_add(name, ty) {
            Ok(id) => id,
            Err(e) => panic!("{e}"),
        }
    }

    /// Adds a variable, or says why the name cannot be one: it must be a dotted identifier
    /// (`[A-Za-z_][A-Za-z0-9_]*` segments joined by `.`), not a keyword, constant or function
    /// name, and not already present.
    pub fn try_add(&mut self, name: &str, ty: Ty) -> Result<VarId, SchemaError> {
        let err = |reason: String| SchemaError {
            name: name.to_string(),
            reason,
        };
        if let Some(reason) = check::name_problem(name) {
            return Err(err(reason));
        }
        if self.index.contains_key(name) {
            return Err(err("it is already defined".to_string()));
        }
        if self.vars.len() >= u32::MAX as usize {
            return Err(err("too many variables".to_string()));
        }
        let id = VarId(self.vars.len());
        self.vars.push((name.to_string(), ty));
        self.index.insert(name.to_string(), id);
        Ok(id)
    }

    /// The index and type of a variable.
    pub fn lookup(&self, name: &str) -> Option<(VarId, Ty)> {
        self.index.get(name).map(|&id| (id, self.vars[id.0].1))
    }

    /// The name of a variable.
    pub fn name(&self, id: VarId) -> Option<&str> {
        self.vars.get(id.0).map(|(n, _)| n.as_str())
    }

    /// The type of a variable.
    pub fn ty(&self, id: VarId) -> Option<Ty> {
        self.vars.get(id.0).map(|&(_, t)| t)
    }

    /// Number of variables (the length of the value slice).
    pub fn len(&self) -> usize {
        self.vars.len()
    }

    pub fn is_empty(&self) -> bool {
        self.vars.is_empty()
    }

    /// The variable names, in index order.
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.vars.iter().map(|(n, _)| n.as_str())
    }
}

/// A `let` definition that failed, from [`Compiler::define_lets`].
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
#[error("let '{name}': {error}")]
pub struct LetError {
    /// Position of the failing definition in the list given.
    pub index: usize,
    pub name: String,
    #[source]
    pub error: ExprError,
}

/// Compiles expression sources against a [`Schema`] (copied in) and a list of `let` definitions.
#[derive(Clone, Debug)]
pub struct Compiler {
    schema: Schema,
    lets: Vec<check::LetDef>,
    let_index: HashMap<String, usize>,
}

impl Compiler {
    pub fn new(schema: &Schema) -> Compiler {
        Compiler {
            schema: schema.clone(),
            lets: Vec::new(),
            let_index: HashMap::new(),
        }
    }

    pub fn schema(&self) -> &Schema {
        &self.schema
    }

    /// Defines `name` as the expression `src`, which may use the schema's variables and the lets
    /// defined before it. Its type (number or boolean) is inferred. The name must be a valid
    /// identifier and must not be a variable, function, constant, keyword or earlier let; for
    /// errors about the name itself the position is offset 0 (line 1, column 1).
    pub fn define_let(&mut self, name: &str, src: &str) -> Result<(), ExprError> {
        self.define_let_with_later(name, src, &[])
    }

    /// Defines an ordered list of lets. Knowing every name up front, it reports a let that uses a
    /// later one by name. On error nothing from this call stays defined.
    pub fn define_lets<'a, I>(&mut self, lets: I) -> Result<(), LetError>
    where
        I: IntoIterator<Item = (&'a str, &'a str)>,
    {
        let lets: Vec<(&str, &str)> = lets.into_iter().collect();
        let names: Vec<&str> = lets.iter().map(|&(n, _)| n).collect();
        let before = self.lets.len();
        for (index, &(name, src)) in lets.iter().enumerate() {
            if let Err(error) = self.define_let_with_later(name, src, &names[index + 1..]) {
                for def in self.lets.drain(before..) {
                    self.let_index.remove(&def.name);
                }
                return Err(LetError {
                    index,
                    name: name.to_string(),
                    error,
                });
            }
        }
        Ok(())
    }

    fn define_let_with_later(
        &mut self,
        name: &str,
        src: &str,
        later: &[&str],
    ) -> Result<(), ExprError> {
        if let Some(reason) = check::name_problem(name) {
            return Err(ExprError::at(
                src,
                0,
                format!("cannot use '{name}' as a let name: {reason}"),
            ));
        }
        if self.schema.lookup(name).is_some() {
            return Err(ExprError::at(
                src,
                0,
                format!("let '{name}' would shadow the variable '{name}'; choose another name"),
            ));
        }
        if self.let_index.contains_key(name) {
            return Err(ExprError::at(
                src,
                0,
                format!("let '{name}' is already defined"),
            ));
        }
        let ast = parse(src)?;
        let env = self.env(Some(name), later);
        let (node, ty) = check::check_root(&env, src, &ast, None)?;
        let def = check::LetDef::new(name.to_string(), node, ty);
        self.let_index.insert(name.to_string(), self.lets.len());
        self.lets.push(def);
        Ok(())
    }

    pub(crate) fn env<'a>(
        &'a self,
        defining: Option<&'a str>,
        later: &'a [&'a str],
    ) -> check::Env<'a> {
        check::Env {
            schema: &self.schema,
            lets: &self.lets,
            let_index: &self.let_index,
            defining,
            later,
        }
    }

    /// Compiles `src`, which must have type `expected` (numbers for scores, booleans for prune
    /// clauses).
    pub fn compile(&self, src: &str, expected: Ty) -> Result<Expr, ExprError> {
        self.compile_inner(src, Some(expected))
    }

    /// Compiles `src` with whatever type it has (see [`Expr::ty`]).
    pub fn compile_any(&self, src: &str) -> Result<Expr, ExprError> {
        self.compile_inner(src, None)
    }

    fn compile_inner(&self, src: &str, expected: Option<Ty>) -> Result<Expr, ExprError> {
        let ast = parse(src)?;
        let env = self.env(None, &[]);
        let (node, ty) = check::check_root(&env, src, &ast, expected)?;
        let used: Vec<VarId> = check::used_vars(&node).into_iter().map(VarId).collect();
        let program =
            eval::Program::generate(&node).map_err(|m| ExprError::at(src, ast.span.start, m))?;
        Ok(Expr {
            program,
            used: used.into_boxed_slice(),
            ty,
            source: src.into(),
            canonical: ast.to_string().into(),
        })
    }

    /// The type of a let, if defined.
    pub fn let_ty(&self, name: &str) -> Option<Ty> {
        self.let_index.get(name).map(|&i| self.lets[i].ty)
    }

    /// The let names, in definition order.
    pub fn let_names(&self) -> impl Iterator<Item = &str> {
        self.lets.iter().map(|d| d.name.as_str())
    }

    /// Every name an expression may use: the schema's variables, then the lets, then the
    /// constants (`pi`, `true`, `false`). Functions are in [`FUNCTIONS`].
    pub fn names(&self) -> impl Iterator<Item = &str> {
        self.schema
            .names()
            .chain(self.let_names())
            .chain(CONSTANTS.iter().copied())
    }
}

/// A compiled expression: cheap to clone, shareable across threads, evaluated without allocation.
#[derive(Clone, Debug)]
pub struct Expr {
    program: eval::Program,
    used: Box<[VarId]>,
    ty: Ty,
    source: Box<str>,
    canonical: Box<str>,
}

impl Expr {
    /// Evaluates with `vars[i]` the value of the variable `VarId(i)` (booleans as 0.0 / 1.0; a
    /// boolean variable is true when its value is non-zero and not NaN). A boolean expression
    /// gives 0.0 or 1.0. A variable beyond the end of `vars` reads as NaN. Never panics.
    #[inline]
    pub fn eval_num(&self, vars: &[f64]) -> f64 {
        self.program.run(vars)
    }

    /// Evaluates a boolean expression (`and` / `or` short-circuit). On a number expression, the
    /// result is `value != 0.0`.
    #[inline]
    pub fn eval_bool(&self, vars: &[f64]) -> bool {
        self.program.run(vars) != 0.0
    }

    /// A boolean expression that holds when any of `exprs` holds (`eval_bool`), evaluated in one
    /// pass that stops at the first that holds (`e1 or e2 or ...`): for checking many prune
    /// clauses at every step when they rarely hold. `None` for no expressions.
    pub fn any(exprs: &[&Expr]) -> Option<Expr> {
        let programs: Vec<&eval::Program> = exprs.iter().map(|e| &e.program).collect();
        let program = eval::Program::any(&programs)?;
        let mut used: Vec<VarId> = exprs.iter().flat_map(|e| e.used.iter().copied()).collect();
        used.sort_unstable_by_key(|v| v.0);
        used.dedup();
        let join = |f: &dyn Fn(&Expr) -> &str| {
            exprs
                .iter()
                .map(|e| format!("({})", f(e)))
                .collect::<Vec<_>>()
                .join(" or ")
        };
        Some(Expr {
            program,
            used: used.into_boxed_slice(),
            ty: Ty::Bool,
            source: join(&|e| &e.source).into(),
            canonical: join(&|e| &e.canonical).into(),
        })
    }

    /// `exprs` as flat comparisons ([`Comparisons`]), when each is comparisons of variables with
    /// constants (and boolean variables) joined by `and` and `or`: the same answer as `any`'s
    /// without the interpreter. None otherwise.
    pub(crate) fn comparisons(exprs: &[&Expr]) -> Option<Comparisons> {
        Comparisons::of(&exprs.iter().map(|e| e.program.tree()).collect::<Vec<_>>())
    }

    /// The variables the program may read: sorted, without duplicates, lets expanded, and
    /// nothing that constant folding removed. The caller needs to compute only these.
    pub fn used_vars(&self) -> &[VarId] {
        &self.used
    }

    pub fn ty(&self) -> Ty {
        self.ty
    }

    /// The source text the expression was compiled from.
    pub fn source(&self) -> &str {
        &self.source
    }

    /// The value, if the expression folded to a constant (e.g. `"2 * pi"` or `"1 > 2"`).
    pub fn constant(&self) -> Option<f64> {
        self.program.constant()
    }

    /// Number of bytecode instructions (after folding and fusing), for benchmarks and docs.
    pub fn code_len(&self) -> usize {
        self.program.len()
    }

    /// How many repeated subexpressions (expanded lets, mostly) a run computes once and reads
    /// back.
    pub fn repeats_kept(&self) -> usize {
        self.program.memo_slots()
    }

    #[cfg(test)]
    pub(crate) fn program(&self) -> &eval::Program {
        &self.program
    }
}

/// Several expressions evaluated together, each into its own output, in one pass that computes
/// a subexpression they share once (a task's feedback terms, which read the same lets at every
/// step). Each output is what its expression's [`Expr::eval_num`] gives, to the bit.
#[derive(Clone, Debug)]
pub struct ExprSet {
    outputs: eval::Outputs,
}

impl ExprSet {
    pub fn new(exprs: &[&Expr]) -> ExprSet {
        let programs: Vec<&eval::Program> = exprs.iter().map(|e| &e.program).collect();
        ExprSet { outputs: eval::Outputs::of(&programs) }
    }

    /// How many values [`ExprSet::eval`] writes.
    pub fn len(&self) -> usize {
        self.outputs.len()
    }

    pub fn is_empty(&self) -> bool {
        self.outputs.len() == 0
    }

    /// `out[k]` the k-th expression's value at `vars`. Panics when `out` is shorter than
    /// [`ExprSet::len`].
    #[inline]
    pub fn eval(&self, vars: &[f64], out: &mut [f64]) {
        self.outputs.run(vars, out)
    }
}

/// The fully parenthesised form of the source (lets by name), which re-parses to the same
/// meaning: `-x^2 < 1` prints as `((-(x ^ 2)) < 1.0)`.
impl fmt::Display for Expr {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(&self.canonical)
    }
}
