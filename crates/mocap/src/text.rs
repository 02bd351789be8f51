//! Byte-level scanning shared by the readers: a cursor over the input that tracks only a byte
//! offset, and the conversion of an offset to a 1-based line and column, done only when an error
//! is reported.

use crate::{ParseError, ParseErrorKind};

/// Byte classes for the scanners: 1 for blanks (space, tab, vertical tab, form feed), 2 for line
/// ends (CR, LF), 0 for everything else. A table is one load where a `match` is several compares
/// in the innermost loop of the BVH reader.
const CLASS: [u8; 256] = {
    let mut t = [0u8; 256];
    t[b' ' as usize] = 1;
    t[b'\t' as usize] = 1;
    t[0x0b] = 1;
    t[0x0c] = 1;
    t[b'\n' as usize] = 2;
    t[b'\r' as usize] = 2;
    t
};

/// Space, tab, vertical tab and form feed: whitespace that does not end a line.
#[inline(always)]
pub(crate) fn is_blank(b: u8) -> bool {
    CLASS[b as usize] == 1
}

/// Any whitespace, line ends included.
#[inline(always)]
pub(crate) fn is_space(b: u8) -> bool {
    CLASS[b as usize] != 0
}

/// 1-based line and column (in characters) of byte `offset` in `bytes`. CR, LF and CRLF each end
/// one line; bytes that are not valid UTF-8 count as one character each.
pub(crate) fn line_column(bytes: &[u8], offset: usize) -> (usize, usize) {
    let offset = offset.min(bytes.len());
    let mut line = 1;
    let mut line_start = 0;
    let mut i = 0;
    while i < offset {
        match bytes[i] {
            b'\n' => {
                line += 1;
                line_start = i + 1;
            }
            b'\r' => {
                line += 1;
                if bytes.get(i + 1) == Some(&b'\n') && i + 1 < offset {
                    i += 1;
                }
                line_start = i + 1;
            }
            _ => {}
        }
        i += 1;
    }
    // UTF-8 continuation bytes (0b10xx_xxxx) do not start a character.
    let column = 1 + bytes[line_start..offset]
        .iter()
        .filter(|&&b| (b & 0xc0) != 0x80)
        .count();
    (line, column)
}

/// Quotes a token for an error message: `'text'`, shortened and with control characters escaped,
/// or `end of file` for an empty token at the end.
pub(crate) fn quote(token: &[u8]) -> String {
    if token.is_empty() {
        return "end of file".into();
    }
    const MAX: usize = 40;
    let text = String::from_utf8_lossy(&token[..token.len().min(MAX)]);
    let mut s = String::with_capacity(text.len() + 4);
    s.push('\'');
    for c in text.chars() {
        if c.is_control() {
            s.extend(c.escape_default());
        } else {
            s.push(c);
        }
    }
    if token.len() > MAX {
        s.push('…');
    }
    s.push('\'');
    s
}

/// A position in the input: a byte offset. Errors are built from it with [`Cursor::error_at`].
#[derive(Clone, Debug)]
pub(crate) struct Cursor<'a> {
    pub(crate) bytes: &'a [u8],
    pub(crate) pos: usize,
}

impl<'a> Cursor<'a> {
    pub(crate) fn new(bytes: &'a [u8]) -> Self {
        Cursor { bytes, pos: 0 }
    }

    pub(crate) fn at_eof(&self) -> bool {
        self.pos >= self.bytes.len()
    }

    /// Skips all whitespace, line ends included.
    pub(crate) fn skip_space(&mut self) {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !is_space(b) {
                break;
            }
            self.pos += 1;
        }
    }

    /// Skips spaces and tabs, stopping at a line end.
    pub(crate) fn skip_blank(&mut self) {
        while let Some(&b) = self.bytes.get(self.pos) {
            if !is_blank(b) {
                break;
            }
            self.pos += 1;
        }
    }

    /// Skips whitespace, then returns the next whitespace-delimited token and its start offset
    /// (an empty token at the end of the input).
    pub(crate) fn token(&mut self) -> (usize, &'a [u8]) {
        self.skip_space();
        self.token_here()
    }

    /// The whitespace-delimited token starting at the cursor (which must not be on whitespace).
    pub(crate) fn token_here(&mut self) -> (usize, &'a [u8]) {
        let start = self.pos;
        while let Some(&b) = self.bytes.get(self.pos) {
            if is_space(b) {
                break;
            }
            self.pos += 1;
        }
        (start, &self.bytes[start..self.pos])
    }

    /// Like [`Cursor::token`] without consuming it.
    pub(crate) fn peek_token(&self) -> (usize, &'a [u8]) {
        let mut c = self.clone();
        c.token()
    }

    /// The rest of the current line with surrounding spaces trimmed, and its start offset; the
    /// cursor moves to the line end (not past it).
    pub(crate) fn rest_of_line(&mut self) -> (usize, &'a [u8]) {
        self.skip_blank();
        let start = self.pos;
        while let Some(&b) = self.bytes.get(self.pos) {
            if b == b'\n' || b == b'\r' {
                break;
            }
            self.pos += 1;
        }
        let mut end = self.pos;
        while end > start && is_blank(self.bytes[end - 1]) {
            end -= 1;
        }
        (start, &self.bytes[start..end])
    }

    /// Moves past the next line end (CR, LF or CRLF), or to the end of the input.
    pub(crate) fn next_line(&mut self) {
        while let Some(&b) = self.bytes.get(self.pos) {
            self.pos += 1;
            if b == b'\n' {
                return;
            }
            if b == b'\r' {
                if self.bytes.get(self.pos) == Some(&b'\n') {
                    self.pos += 1;
                }
                return;
            }
        }
    }

    /// An error of `kind` at byte `offset`.
    pub(crate) fn error_at(&self, offset: usize, kind: ParseErrorKind) -> ParseError {
        let (line, column) = line_column(self.bytes, offset);
        ParseError { line, column, kind }
    }

    /// An `Unexpected` error at `offset` saying what was expected and quoting `found`.
    pub(crate) fn unexpected(&self, offset: usize, expected: &str, found: &[u8]) -> ParseError {
        self.error_at(
            offset,
            ParseErrorKind::Unexpected {
                expected: expected.into(),
                found: quote(found),
            },
        )
    }

    /// Expects the token `word` next.
    pub(crate) fn keyword(&mut self, word: &str) -> Result<usize, ParseError> {
        let (at, t) = self.token();
        if t != word.as_bytes() {
            return Err(self.unexpected(at, &format!("'{word}'"), t));
        }
        Ok(at)
    }

    /// Parses the next token as a number (see [`crate::number::parse_number_token`]).
    pub(crate) fn number(&mut self) -> Result<f64, ParseError> {
        let (at, t) = self.token();
        crate::number::parse_number_token(t).map_err(|kind| self.error_at(at, kind))
    }
}

/// A decimal non-negative integer that fits `usize` (at most 18 digits).
pub(crate) fn parse_usize(t: &[u8]) -> Option<usize> {
    if t.is_empty() || t.len() > 18 || !t.iter().all(u8::is_ascii_digit) {
        return None;
    }
    Some(
        t.iter()
            .fold(0usize, |n, &d| n * 10 + usize::from(d - b'0')),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn line_column_counts_cr_lf_and_crlf_as_one_line_end_each() {
        let s = b"a\r\nb\rc\nd";
        assert_eq!(line_column(s, 0), (1, 1));
        assert_eq!(line_column(s, 3), (2, 1));
        assert_eq!(line_column(s, 5), (3, 1));
        assert_eq!(line_column(s, 7), (4, 1));
        // Pointing at the LF of a CRLF still reports the line the CR ended.
        assert_eq!(line_column(s, 2), (2, 1));
    }

    #[test]
    fn columns_count_characters_not_bytes() {
        let s = "é x".as_bytes();
        assert_eq!(line_column(s, 3), (1, 3));
    }

    #[test]
    fn quote_escapes_control_characters() {
        assert_eq!(quote(b"a\x01"), "'a\\u{1}'");
        assert_eq!(quote(b""), "end of file");
    }
}
