//! Errors of the readers: where (1-based line and column, and the file at the load layer), what
//! was expected and what was found.

use std::fmt;
use std::path::PathBuf;

/// A reader's error: a 1-based `line` and `column` (in characters) and what went wrong there.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{line}:{column}: {kind}")]
pub struct ParseError {
    /// 1-based line of the offending token (CR, LF and CRLF each end a line).
    pub line: usize,
    /// 1-based column, counted in characters, of the offending token.
    pub column: usize,
    /// What was wrong.
    pub kind: ParseErrorKind,
}

/// What a reader found wrong.
#[derive(Clone, Debug, PartialEq)]
pub enum ParseErrorKind {
    /// A token other than the one the grammar allows here.
    Unexpected {
        /// What the grammar allows, in words (`"'{'"`, `"a number"`, `"a channel name"`).
        expected: String,
        /// What the file has there, quoted, or `"end of file"`.
        found: String,
    },
    /// The `Frames:` count (or the AMC frame numbering) disagrees with the data.
    FrameCount {
        /// Frames the header declares.
        declared: usize,
        /// Frames present.
        found: usize,
    },
    /// Content after the last frame (an error unless the reader is lenient).
    TrailingData {
        /// The first characters of what follows.
        found: String,
    },
    /// A number that is not finite, or too large to be a sane coordinate or angle.
    BadNumber {
        /// The text of the number.
        found: String,
    },
    /// A name that was referenced but never defined (an AMC bone missing from the ASF, say).
    UnknownName {
        /// What kind of name (`"bone"`, `"joint"`).
        what: &'static str,
        /// The name.
        name: String,
    },
    /// Anything else, said in one sentence.
    Invalid(String),
}

impl fmt::Display for ParseErrorKind {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            ParseErrorKind::Unexpected { expected, found } => {
                write!(f, "expected {expected}, found {found}")
            }
            ParseErrorKind::FrameCount { declared, found } => {
                write!(f, "header declares {declared} frames, found {found}")
            }
            ParseErrorKind::TrailingData { found } => {
                write!(f, "unexpected data after the last frame: {found}")
            }
            ParseErrorKind::BadNumber { found } => {
                write!(f, "expected a finite number of sane size, found {found}")
            }
            ParseErrorKind::UnknownName { what, name } => write!(f, "unknown {what} '{name}'"),
            ParseErrorKind::Invalid(msg) => f.write_str(msg),
        }
    }
}

impl ParseError {
    /// An `Unexpected` error at `line:column`.
    pub fn unexpected(
        line: usize,
        column: usize,
        expected: impl Into<String>,
        found: impl Into<String>,
    ) -> ParseError {
        ParseError {
            line,
            column,
            kind: ParseErrorKind::Unexpected {
                expected: expected.into(),
                found: found.into(),
            },
        }
    }
}

/// An error of a `load` function: the file, and what went wrong reading or parsing it.
#[derive(Debug, thiserror::Error)]
pub enum LoadError {
    /// The file could not be read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file.
        path: PathBuf,
        /// The I/O error.
        source: std::io::Error,
    },
    /// The file was read but does not parse. Displays as `file:line:column: message`.
    #[error("{}:{source}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where and what.
        source: ParseError,
    },
    /// A binary file (C3D) does not parse. Displays as `file: byte OFFSET: expected …, found …`.
    #[error("{}: byte {offset}: expected {expected}, found {found}", path.display())]
    Binary {
        /// The file.
        path: PathBuf,
        /// 0-based byte offset of the offending field.
        offset: u64,
        /// What the format allows there, in words.
        expected: String,
        /// What the file has there.
        found: String,
    },
    /// The file's format could not be told from its name or contents.
    #[error("{}: {message}", path.display())]
    Format {
        /// The file.
        path: PathBuf,
        /// What is wrong, in one sentence.
        message: String,
    },
}
