//! Lexer: expression source to tokens with byte spans.

use super::{ExprError, Span};

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Tok {
    Num(f64),
    /// A dotted identifier; its text is the token's span in the source.
    Ident,
    LParen,
    RParen,
    Comma,
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    Lt,
    Le,
    Gt,
    Ge,
    EqEq,
    Ne,
    And,
    Or,
    Not,
    Eof,
}

#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) struct Token {
    pub tok: Tok,
    pub span: Span,
}

pub(crate) fn is_ident_start(c: char) -> bool {
    c.is_ascii_alphabetic() || c == '_'
}

pub(crate) fn is_ident_char(c: char) -> bool {
    c.is_ascii_alphanumeric() || c == '_'
}

/// Splits `src` into tokens, ending with `Eof` (whose span is empty, at the end of the source).
pub(crate) fn lex(src: &str) -> Result<Vec<Token>, ExprError> {
    let bytes = src.as_bytes();
    let at = |i: usize| -> Option<char> { src[i..].chars().next() };
    let mut toks = Vec::new();
    let mut i = 0;
    while let Some(c) = at(i) {
        let start = i;
        let simple = |tok: Tok, len: usize| Token {
            tok,
            span: Span::new(start, start + len),
        };
        let next = at(i + c.len_utf8());
        let token = match c {
            ' ' | '\t' | '\n' | '\r' => {
                i += 1;
                continue;
            }
            '0'..='9' => lex_number(src, start)?,
            '.' if next.is_some_and(|n| n.is_ascii_digit()) => lex_number(src, start)?,
            c if is_ident_start(c) => lex_ident(src, start)?,
            '(' => simple(Tok::LParen, 1),
            ')' => simple(Tok::RParen, 1),
            ',' => simple(Tok::Comma, 1),
            '+' => simple(Tok::Plus, 1),
            '-' => simple(Tok::Minus, 1),
            '*' if next == Some('*') => {
                return Err(ExprError::at(
                    src,
                    start,
                    "'**' is not an operator: write powers with '^', e.g. 'x^2'",
                ))
            }
            '*' => simple(Tok::Star, 1),
            '/' => simple(Tok::Slash, 1),
            '^' => simple(Tok::Caret, 1),
            '<' if next == Some('=') => simple(Tok::Le, 2),
            '<' => simple(Tok::Lt, 1),
            '>' if next == Some('=') => simple(Tok::Ge, 2),
            '>' => simple(Tok::Gt, 1),
            '=' if next == Some('=') => simple(Tok::EqEq, 2),
            '=' => {
                return Err(ExprError::at(
                    src,
                    start,
                    "unexpected '=': to test equality write '=='",
                ))
            }
            '!' if next == Some('=') => simple(Tok::Ne, 2),
            '!' => simple(Tok::Not, 1),
            '&' if next == Some('&') => simple(Tok::And, 2),
            '&' => {
                return Err(ExprError::at(
                    src,
                    start,
                    "unexpected '&': write 'and' (or '&&')",
                ))
            }
            '|' if next == Some('|') => simple(Tok::Or, 2),
            '|' => {
                return Err(ExprError::at(
                    src,
                    start,
                    "unexpected '|': write 'or' (or '||')",
                ))
            }
            c => {
                return Err(ExprError::at(
                    src,
                    start,
                    format!("unexpected character '{}'", c.escape_debug()),
                ))
            }
        };
        i = token.span.end;
        toks.push(token);
    }
    debug_assert_eq!(i, bytes.len());
    toks.push(Token {
        tok: Tok::Eof,
        span: Span::new(src.len(), src.len()),
    });
    Ok(toks)
}

fn digits_end(bytes: &[u8], mut i: usize) -> usize {
    while i < bytes.len() && bytes[i].is_ascii_digit() {
        i += 1;
    }
    i
}

/// `digits [. digits*] [e [+-] digits]` or `. digits [e ...]`.
fn lex_number(src: &str, start: usize) -> Result<Token, ExprError> {
    let bytes = src.as_bytes();
    let mut i = digits_end(bytes, start);
    if i < bytes.len() && bytes[i] == b'.' {
        i = digits_end(bytes, i + 1);
    }
    if i < bytes.len() && (bytes[i] == b'e' || bytes[i] == b'E') {
        let mut j = i + 1;
        if j < bytes.len() && (bytes[j] == b'+' || bytes[j] == b'-') {
            j += 1;
        }
        let k = digits_end(bytes, j);
        if k == j {
            return Err(ExprError::at(
                src,
                start,
                format!(
                    "malformed number '{}': expected digits after the exponent",
                    &src[start..j]
                ),
            ));
        }
        i = k;
    }
    let text = &src[start..i];
    if let Some(c) = src[i..].chars().next().filter(|&c| is_ident_start(c)) {
        return Err(ExprError::at(
            src,
            i,
            format!(
                "expected an operator after the number '{text}', found '{c}' \
                 (write '{text} * x' for a product)"
            ),
        ));
    }
    let value: f64 = text
        .parse()
        .map_err(|_| ExprError::at(src, start, format!("malformed number '{text}'")))?;
    if !value.is_finite() {
        return Err(ExprError::at(
            src,
            start,
            format!("number '{text}' is too large"),
        ));
    }
    Ok(Token {
        tok: Tok::Num(value),
        span: Span::new(start, i),
    })
}

/// `[A-Za-z_][A-Za-z0-9_]*` segments joined by `.`; `and`, `or`, `not` are keywords.
fn lex_ident(src: &str, start: usize) -> Result<Token, ExprError> {
    let bytes = src.as_bytes();
    let segment_end = |mut i: usize| {
        while i < bytes.len() && is_ident_char(bytes[i] as char) {
            i += 1;
        }
        i
    };
    let mut i = segment_end(start);
    while i < bytes.len() && bytes[i] == b'.' {
        if i + 1 < bytes.len() && is_ident_start(bytes[i + 1] as char) {
            i = segment_end(i + 1);
        } else {
            return Err(ExprError::at(
                src,
                i + 1,
                format!("expected a name after '{}'", &src[start..i + 1]),
            ));
        }
    }
    let tok = match &src[start..i] {
        "and" => Tok::And,
        "or" => Tok::Or,
        "not" => Tok::Not,
        _ => Tok::Ident,
    };
    Ok(Token {
        tok,
        span: Span::new(start, i),
    })
}

/// A phrase naming a token for messages: `end of expression`, `name 'x'`, `number 2.5`, `'+'`.
pub(crate) fn describe(src: &str, t: &Token) -> String {
    let text = &src[t.span.start..t.span.end];
    match t.tok {
        Tok::Eof => "end of expression".to_string(),
        Tok::Ident => format!("name '{text}'"),
        Tok::Num(_) => format!("number {text}"),
        _ => format!("'{text}'"),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn kinds(src: &str) -> Vec<Tok> {
        lex(src).unwrap().into_iter().map(|t| t.tok).collect()
    }

    fn texts(src: &str) -> Vec<&str> {
        lex(src)
            .unwrap()
            .iter()
            .map(|t| &src[t.span.start..t.span.end])
            .collect()
    }

    fn err(src: &str) -> ExprError {
        lex(src).unwrap_err()
    }

    #[test]
    fn numbers() {
        for (s, v) in [
            ("1", 1.0),
            ("1.5", 1.5),
            (".5", 0.5),
            ("1e-3", 1e-3),
            ("2.5E+2", 250.0),
            ("1.", 1.0),
            ("1.e2", 100.0),
            ("0.001", 0.001),
            ("007", 7.0),
            ("1e21", 1e21),
            ("5e-324", 5e-324),
        ] {
            assert_eq!(kinds(s), vec![Tok::Num(v), Tok::Eof], "{s}");
        }
        assert_eq!(texts("1.5+.5"), vec!["1.5", "+", ".5", ""]);
    }

    #[test]
    fn identifiers_and_keywords() {
        assert_eq!(
            texts("foot.x com.vx L _a1.b_2"),
            vec!["foot.x", "com.vx", "L", "_a1.b_2", ""]
        );
        assert_eq!(
            kinds("a and b or not c"),
            vec![
                Tok::Ident,
                Tok::And,
                Tok::Ident,
                Tok::Or,
                Tok::Not,
                Tok::Ident,
                Tok::Eof
            ]
        );
        // Keywords only as whole names.
        assert_eq!(
            kinds("foot.and android"),
            vec![Tok::Ident, Tok::Ident, Tok::Eof]
        );
        assert_eq!(
            kinds("a && b || !c"),
            vec![
                Tok::Ident,
                Tok::And,
                Tok::Ident,
                Tok::Or,
                Tok::Not,
                Tok::Ident,
                Tok::Eof
            ]
        );
    }

    #[test]
    fn operators() {
        use Tok::*;
        assert_eq!(
            kinds("( ) , + - * / ^ < <= > >= == != !"),
            vec![
                LParen, RParen, Comma, Plus, Minus, Star, Slash, Caret, Lt, Le, Gt, Ge, EqEq, Ne,
                Not, Eof
            ]
        );
        assert_eq!(kinds("a<=-b"), vec![Ident, Le, Minus, Ident, Eof]);
        assert_eq!(kinds("--x"), vec![Minus, Minus, Ident, Eof]);
    }

    #[test]
    fn eof_span_is_at_end() {
        let t = lex("x + 1  ").unwrap();
        assert_eq!(t.last().unwrap().span, Span::new(7, 7));
    }

    #[test]
    fn errors() {
        let e = err("x $ y");
        assert_eq!((e.offset, e.line, e.col), (2, 1, 3));
        assert_eq!(e.message, "unexpected character '$'");
        assert_eq!(
            err("a = b").message,
            "unexpected '=': to test equality write '=='"
        );
        assert_eq!(
            err("a & b").message,
            "unexpected '&': write 'and' (or '&&')"
        );
        assert_eq!(err("a | b").message, "unexpected '|': write 'or' (or '||')");
        assert_eq!(
            err("x**2").message,
            "'**' is not an operator: write powers with '^', e.g. 'x^2'"
        );
        let e = err("1 + 2e");
        assert_eq!(
            e.message,
            "malformed number '2e': expected digits after the exponent"
        );
        assert_eq!(e.col, 5);
        assert_eq!(
            err("1e+").message,
            "malformed number '1e+': expected digits after the exponent"
        );
        let e = err("2x");
        assert_eq!(e.col, 2);
        assert_eq!(
            e.message,
            "expected an operator after the number '2', found 'x' (write '2 * x' for a product)"
        );
        assert_eq!(err("1e999").message, "number '1e999' is too large");
        let e = err("foot. + 1");
        assert_eq!(
            (e.col, e.message.as_str()),
            (6, "expected a name after 'foot.'")
        );
        assert_eq!(err("foot.1").message, "expected a name after 'foot.'");
        assert_eq!(err(". 5").message, "unexpected character '.'");
        // Non-ASCII: one character, columns count characters.
        let e = err("é + ü");
        assert_eq!(
            (e.offset, e.col, e.message.as_str()),
            (0, 1, "unexpected character 'é'")
        );
        let e = err("x\t\u{0}");
        assert_eq!(
            (e.col, e.message.as_str()),
            (3, "unexpected character '\\0'")
        );
    }

    #[test]
    fn describe_tokens() {
        let src = "x + 2.5";
        let t = lex(src).unwrap();
        let d: Vec<String> = t.iter().map(|t| describe(src, t)).collect();
        assert_eq!(
            d,
            vec!["name 'x'", "'+'", "number 2.5", "end of expression"]
        );
    }
}
