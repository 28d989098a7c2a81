//! The error family shared by every part of the core: each error says what and where, in one line.

use thiserror::Error;

/// A location in a source file: 1-based line and column.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Location {
    pub line: u32,
    pub col: u32,
}

impl Location {
    /// The line and column of byte `offset` in `src`.
    pub fn of_offset(src: &str, offset: usize) -> Location {
        let offset = offset.min(src.len());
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

    /// Build an error from a TOML parse failure, collapsed to one line.
    pub fn from_toml(kind: ErrorKind, file: &str, src: &str, err: &toml::de::Error) -> Self {
        let location = err.span().map(|s| Location::of_offset(src, s.start));
        let message = err.message().trim().replace('\n', " ");
        TumbleError { kind, file: Some(file.to_string()), location, message }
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
    fn renders_one_line_with_file_and_position() {
        let e = TumbleError::new(ErrorKind::Figure, "mass must be positive")
            .at(Some("f.toml"), Some(Location { line: 3, col: 8 }));
        assert_eq!(e.to_string(), "f.toml:3:8: mass must be positive");
    }
}
