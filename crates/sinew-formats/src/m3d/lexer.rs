//! Whitespace-separated tokens with their line and column, as the book's `istream >>` reads.

use super::M3dError;

/// One token: its bytes and where it starts.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Token<'a> {
    pub text: &'a [u8],
    pub line: usize,
    pub column: usize,
}

impl Token<'_> {
    /// The token for messages: lossy UTF-8 with control characters escaped, cut to 40
    /// characters.
    pub fn show(&self) -> String {
        let s = String::from_utf8_lossy(self.text);
        let mut out: String = s.chars().take(40).flat_map(char::escape_debug).collect();
        if s.chars().count() > 40 {
            out.push('…');
        }
        out
    }
}

pub(crate) struct Lexer<'a> {
    src: &'a [u8],
    pos: usize,
    line: usize,
    line_start: usize,
    file: &'a str,
}

#[inline]
fn is_space(b: u8) -> bool {
    matches!(b, b' ' | b'\t' | b'\n' | b'\r' | 0x0b | 0x0c)
}

impl<'a> Lexer<'a> {
    pub fn new(file: &'a str, src: &'a [u8]) -> Self {
        Self {
            src,
            pos: 0,
            line: 1,
            line_start: 0,
            file,
        }
    }

    /// Bytes not yet read (an upper bound on what the rest of the file can hold).
    pub fn remaining(&self) -> usize {
        self.src.len() - self.pos
    }

    fn skip_space(&mut self) {
        while let Some(&b) = self.src.get(self.pos) {
            if !is_space(b) {
                break;
            }
            self.pos += 1;
            if b == b'\n' {
                self.line += 1;
                self.line_start = self.pos;
            }
        }
    }

    /// The next token, or `None` at the end of the text.
    pub fn next(&mut self) -> Option<Token<'a>> {
        self.skip_space();
        if self.pos >= self.src.len() {
            return None;
        }
        let start = self.pos;
        while self.pos < self.src.len() && !is_space(self.src[self.pos]) {
            self.pos += 1;
        }
        Some(Token {
            text: &self.src[start..self.pos],
            line: self.line,
            column: start - self.line_start + 1,
        })
    }

    /// An error at a token.
    pub fn error_at(&self, tok: &Token, message: impl Into<String>) -> M3dError {
        M3dError {
            file: self.file.to_string(),
            line: tok.line,
            column: tok.column,
            message: message.into(),
        }
    }

    /// An error at the current position (used at the end of the text).
    pub fn error_here(&mut self, message: impl Into<String>) -> M3dError {
        self.skip_space();
        M3dError {
            file: self.file.to_string(),
            line: self.line,
            column: self.pos - self.line_start + 1,
            message: message.into(),
        }
    }

    /// The next token, or an "expected …, found end of file" error.
    pub fn expect(&mut self, what: &str) -> Result<Token<'a>, M3dError> {
        match self.next() {
            Some(t) => Ok(t),
            None => Err(self.error_here(format!("expected {what}, found end of file"))),
        }
    }

    /// Reads a fixed label such as `Position:`.
    pub fn label(&mut self, label: &str) -> Result<Token<'a>, M3dError> {
        let t = self.expect(&format!("'{label}'"))?;
        if t.text != label.as_bytes() {
            return Err(self.error_at(&t, format!("expected '{label}', found '{}'", t.show())));
        }
        Ok(t)
    }

    /// Reads a label made of a prefix and a decimal index, e.g. `BoneOffset7` or
    /// `ParentIndexOfBone7:` (the index itself is not checked, as in the book).
    pub fn indexed_label(
        &mut self,
        prefix: &str,
        suffix: &str,
        index: usize,
    ) -> Result<Token<'a>, M3dError> {
        let shown = format!("'{prefix}{index}{suffix}'");
        let t = self.expect(&shown)?;
        let ok = t.text.len() > prefix.len() + suffix.len()
            && t.text.starts_with(prefix.as_bytes())
            && t.text.ends_with(suffix.as_bytes())
            && t.text[prefix.len()..t.text.len() - suffix.len()]
                .iter()
                .all(u8::is_ascii_digit);
        if !ok {
            return Err(self.error_at(&t, format!("expected {shown}, found '{}'", t.show())));
        }
        Ok(t)
    }

    /// Reads a section banner: asterisks around `name`, e.g. `*****Vertices*****`.
    pub fn banner(&mut self, name: &str) -> Result<Token<'a>, M3dError> {
        let what = format!("the '***{name}***' section banner");
        let t = self.expect(&what)?;
        let inner = t.text.iter().position(|b| *b != b'*').map(|s| {
            let e = t.text.iter().rposition(|b| *b != b'*').unwrap_or(s);
            &t.text[s..=e]
        });
        if !t.text.starts_with(b"*") || !t.text.ends_with(b"*") || inner != Some(name.as_bytes()) {
            return Err(self.error_at(&t, format!("expected {what}, found '{}'", t.show())));
        }
        Ok(t)
    }

    fn text(&self, t: &Token<'a>, what: &str) -> Result<&'a str, M3dError> {
        std::str::from_utf8(t.text)
            .map_err(|_| self.error_at(t, format!("expected {what}, found non-UTF-8 bytes")))
    }

    /// A finite float in C-locale syntax (no NaN, no infinity, no overflow).
    pub fn f32(&mut self, what: &str) -> Result<f32, M3dError> {
        let t = self.expect(what)?;
        let s = self.text(&t, what)?;
        let first = s.as_bytes()[0];
        let looks_numeric = first.is_ascii_digit() || matches!(first, b'-' | b'+' | b'.');
        match s.parse::<f32>() {
            Ok(v) if v.is_finite() && looks_numeric => Ok(v),
            Ok(_)
                if looks_numeric
                    && !s
                        .bytes()
                        .any(|b| b.is_ascii_alphabetic() && b != b'e' && b != b'E') =>
            {
                Err(self.error_at(
                    &t,
                    format!(
                        "expected {what}, found '{}' (out of the f32 range)",
                        t.show()
                    ),
                ))
            }
            _ => Err(self.error_at(
                &t,
                format!("expected {what} (a finite number), found '{}'", t.show()),
            )),
        }
    }

    /// A decimal integer in `[min, max]`.
    pub fn int(&mut self, what: &str, min: i64, max: i64) -> Result<(i64, Token<'a>), M3dError> {
        let t = self.expect(what)?;
        let s = self.text(&t, what)?;
        match s.parse::<i64>() {
            Ok(v) if (min..=max).contains(&v) => Ok((v, t)),
            Ok(v) => Err(self.error_at(&t, format!("expected {what} in {min}..={max}, found {v}"))),
            Err(_) => Err(self.error_at(
                &t,
                format!("expected {what} (an integer), found '{}'", t.show()),
            )),
        }
    }

    /// A single-token name (UTF-8; whitespace cannot occur inside a token).
    pub fn name(&mut self, what: &str) -> Result<String, M3dError> {
        let t = self.expect(what)?;
        Ok(self.text(&t, what)?.to_string())
    }
}
