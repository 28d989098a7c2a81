//! The error family shared by every part of the core: each error says what and where, in one line.

use thiserror::Error;

/// A location in a source file: 1-based line and column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    pub line: u32,
    pub col: u32,
}

impl Location {
    /// The line and column of byte `offset` in `src` (clamped to the source and to the start of
    /// the character it falls in, so any offset is safe).
    pub fn of_offset(src: &str, offset: usize) -> Location {
        let mut offset = offset.min(src.len());
        while !src.is_char_boundary(offset) {
            offset -= 1;
        }
        let before = &src[..offset];
        let line = before.matches('\n').count() as u32 + 1;
        let line_start = before.rfind('\n').map(|i| i + 1).unwrap_or(0);
        let col = before[line_start..].chars().count() as u32 + 1;
        Location { line, col }
    }
}

/// What kind of input an error is about; the Python binding maps each kind to an exception class.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum ErrorKind {
    Figure,
    Terrain,
    Task,
    Motion,
    Input,
}

/// An error in user input: a file, a value, an argument. Displayed as one line
/// `file:line:col: message` (the parts that are known).
#[derive(Debug, Clone, Error, PartialEq)]
#[error("{}", self.render())]
pub struct TumbleError {
    pub kind: ErrorKind,
    pub file: Option<String>,
    pub location: Option<Location>,
    pub message: String,
}

impl TumbleError {
    pub fn new(kind: ErrorKind, message: impl Into<String>) -> Self {
        TumbleError { kind, file: None, location: None, message: message.into() }
    }

    pub fn input(message: impl Into<String>) -> Self {
        Self::new(ErrorKind::Input, message)
    }

    pub fn at(mut self, file: Option<&str>, location: Option<Location>) -> Self {
        if self.file.is_none() {
            self.file = file.map(str::to_string);
        }
        if self.location.is_none() {
            self.location = location;
        }
        self
    }

    /// Build an error from a TOML parse failure, collapsed to one line; an unknown field or
    /// variant gets a "did you mean" from the names serde expected.
    pub fn from_toml(kind: ErrorKind, file: &str, src: &str, err: &toml::de::Error) -> Self {
        let location = err.span().map(|s| Location::of_offset(src, s.start));
        let message = with_suggestion(&one_line(err.message()));
        TumbleError { kind, file: Some(file.to_string()), location, message }
    }

    /// Build an error from a JSON parse failure: serde_json's position becomes the location,
    /// the message is one line, and an unknown field or variant gets a "did you mean".
    pub fn from_json(kind: ErrorKind, file: &str, err: &serde_json::Error) -> Self {
        let text = err.to_string();
        let suffix = format!(" at line {} column {}", err.line(), err.column());
        let message = text.strip_suffix(&suffix).unwrap_or(&text);
        let location = (err.line() > 0).then(|| Location { line: err.line() as u32, col: err.column().max(1) as u32 });
        TumbleError { kind, file: Some(file.to_string()), location, message: with_suggestion(&one_line(message)) }
    }

    /// Refuse a source larger than [`MAX_SOURCE_BYTES`], before anything is parsed.
    pub fn check_source_size(kind: ErrorKind, file: &str, src: &str) -> Result<(), TumbleError> {
        if src.len() > MAX_SOURCE_BYTES {
            return Err(TumbleError::new(
                kind,
                format!("the file is {} bytes; the limit is {MAX_SOURCE_BYTES} bytes (8 MiB)", src.len()),
            )
            .at(Some(file), None));
        }
        Ok(())
    }

    fn render(&self) -> String {
        let mut out = String::new();
        if let Some(f) = &self.file {
            out.push_str(f);
            if let Some(l) = self.location {
                out.push_str(&format!(":{}:{}", l.line, l.col));
            }
            out.push_str(": ");
        } else if let Some(l) = self.location {
            out.push_str(&format!("line {}, column {}: ", l.line, l.col));
        }
        out.push_str(&self.message);
        out
    }
}

pub type Result<T, E = TumbleError> = std::result::Result<T, E>;

/// Largest source any loader (figure, terrain, task, motion inputs) reads, bytes; a larger one
/// is refused before it is parsed, so no file can make a loader allocate without bound.
pub const MAX_SOURCE_BYTES: usize = 8 << 20;

/// A number for a message: plain when of ordinary size (`0.2`, `-1`, `1000000000`), else in
/// exponent form (`1e300`, `5e-324`), never hundreds of digits.
pub fn show(v: f64) -> String {
    let a = v.abs();
    if !v.is_finite() || a == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// A message on one line: inner newlines and runs of spaces become single spaces.
fn one_line(m: &str) -> String {
    m.split_whitespace().collect::<Vec<_>>().join(" ")
}

/// serde's "unknown field `x`, expected one of `a`, `b`" (or "unknown variant") with
/// " (did you mean `a`?)" after the unknown name when one of the expected names is close.
fn with_suggestion(message: &str) -> String {
    for head in ["unknown field `", "unknown variant `"] {
        let Some(start) = message.find(head) else { continue };
        let name_start = start + head.len();
        let Some(len) = message[name_start..].find('`') else { continue };
        let name_end = name_start + len;
        let name = &message[name_start..name_end];
        let rest = &message[name_end + 1..];
        let Some(exp) = rest.find("expected") else { continue };
        let expected: Vec<&str> = rest[exp..].split('`').skip(1).step_by(2).collect();
        if let Some(s) = suggest(name, expected.iter().copied()) {
            return format!("{} (did you mean `{s}`?){rest}", &message[..name_end + 1]);
        }
    }
    message.to_string()
}

/// Edit distance (optimal string alignment: insertions, deletions, substitutions, adjacent
/// transpositions), by characters.
pub fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let w = b.len() + 1;
    let mut d = vec![0usize; (a.len() + 1) * w];
    for i in 0..=a.len() {
        for j in 0..=b.len() {
            d[i * w + j] = if i == 0 {
                j
            } else if j == 0 {
                i
            } else {
                let cost = usize::from(a[i - 1] != b[j - 1]);
                let mut v = (d[(i - 1) * w + j] + 1).min(d[i * w + j - 1] + 1).min(d[(i - 1) * w + j - 1] + cost);
                if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                    v = v.min(d[(i - 2) * w + j - 2] + 1);
                }
                v
            };
        }
    }
    d[a.len() * w + b.len()]
}

/// Longest name a suggestion is looked for (longer ones are not typos, and the edit distance
/// costs the product of the lengths).
const SUGGEST_MAX_LEN: usize = 64;

/// The closest candidate to `name`, if close enough to be a likely typo: the same letters
/// ignoring case, or within about one edit per three characters.
pub fn suggest<'a>(name: &str, candidates: impl Iterator<Item = &'a str>) -> Option<&'a str> {
    let n = name.chars().count();
    if n > SUGGEST_MAX_LEN {
        return None;
    }
    let limit = if n < 3 { 0 } else { (n / 3).max(1) };
    let mut best: Option<(usize, &str)> = None;
    for c in candidates {
        if c.chars().count() > SUGGEST_MAX_LEN {
            continue;
        }
        let d = if c.eq_ignore_ascii_case(name) { 0 } else { edit_distance(name, c) };
        let better = match best {
            None => true,
            Some((bd, _)) => d < bd,
        };
        if d <= limit && better {
            best = Some((d, c));
        }
    }
    best.map(|(_, c)| c)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn location_counts_lines_and_columns_from_one() {
        let src = "a = 1\nbb = 2\n";
        assert_eq!(Location::of_offset(src, 0), Location { line: 1, col: 1 });
        assert_eq!(Location::of_offset(src, 6), Location { line: 2, col: 1 });
        assert_eq!(Location::of_offset(src, 9), Location { line: 2, col: 4 });
    }

    #[test]
    fn location_of_an_offset_inside_a_character_does_not_panic() {
        let src = "a = \"\u{e9}\u{e9}\"\nb";
        // byte 6 is inside the first 'e-acute' (bytes 5..7)
        assert_eq!(Location::of_offset(src, 6), Location { line: 1, col: 6 });
        assert_eq!(Location::of_offset(src, 1000), Location { line: 2, col: 2 });
    }

    #[test]
    fn unknown_field_gets_did_you_mean_from_the_expected_names() {
        let m = "unknown field `frction`, expected one of `stiffness`, `damping`, `friction`";
        assert_eq!(
            with_suggestion(m),
            "unknown field `frction` (did you mean `friction`?), expected one of `stiffness`, `damping`, `friction`"
        );
        let two = "unknown field `lenght`, expected `length` or `mass`";
        assert!(with_suggestion(two).contains("(did you mean `length`?)"), "{}", with_suggestion(two));
        // nothing close: unchanged
        let far = "unknown field `gravity`, expected one of `name`, `link`";
        assert_eq!(with_suggestion(far), far);
        assert_eq!(with_suggestion("missing field `name`"), "missing field `name`");
    }

    #[test]
    fn numbers_in_messages_stay_short() {
        assert_eq!(show(0.2), "0.2");
        assert_eq!(show(-1.0), "-1");
        assert_eq!(show(1e9), "1000000000");
        assert_eq!(show(1e300), "1e300");
        assert_eq!(show(-5e-324), "-5e-324");
        assert_eq!(show(f64::NAN), "NaN");
        assert_eq!(show(f64::NEG_INFINITY), "-inf");
    }

    #[test]
    fn suggestions_skip_names_too_long_to_be_typos() {
        let long = "a".repeat(100_000);
        assert_eq!(suggest(&long, ["a", "aa"].into_iter()), None);
        assert_eq!(suggest("Depth", ["depth"].into_iter()), Some("depth"));
        assert_eq!(suggest("x", ["y"].into_iter()), None);
    }

    #[test]
    fn renders_one_line_with_file_and_position() {
        let e = TumbleError::new(ErrorKind::Figure, "mass must be positive")
            .at(Some("f.toml"), Some(Location { line: 3, col: 8 }));
        assert_eq!(e.to_string(), "f.toml:3:8: mass must be positive");
    }
}
