//! Whitespace-separated tokens with their line and column, as the book's `istream >>` reads.

use super::{M3dError, M3dErrorKind};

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

/// The whitespace `istream >>` skips: space, \t, \n, \v, \f, \r.
const SPACE: [bool; 256] = {
    let mut t = [false; 256];
    t[b' ' as usize] = true;
    t[b'\t' as usize] = true;
    t[b'\n' as usize] = true;
    t[b'\r' as usize] = true;
    t[0x0b] = true;
    t[0x0c] = true;
    t
};

#[inline(always)]
fn is_space(b: u8) -> bool {
    SPACE[b as usize]
}

impl<'a> Lexer<'a> {
    /// A lexer over `src`; a leading UTF-8 byte-order mark (Windows tools write one) is
    /// skipped, columns on the first line still count from the file's first byte.
    pub fn new(file: &'a str, src: &'a [u8]) -> Self {
        let bom = if src.starts_with(b"\xEF\xBB\xBF") {
            3
        } else {
            0
        };
        Self {
            src,
            pos: bom,
            line: 1,
            line_start: 0,
            file,
        }
    }

    /// Bytes not yet read (an upper bound on what the rest of the file can hold).
    pub fn remaining(&self) -> usize {
        self.src.len() - self.pos
    }

    #[inline(always)]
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
            kind: M3dErrorKind::Syntax(message.into()),
        }
    }

    /// An error at the current position (used at the end of the text).
    pub fn error_here(&mut self, message: impl Into<String>) -> M3dError {
        self.skip_space();
        M3dError {
            file: self.file.to_string(),
            line: self.line,
            column: self.pos - self.line_start + 1,
            kind: M3dErrorKind::Syntax(message.into()),
        }
    }

    /// The next token, or an "expected …, found end of file" error.
    pub fn expect(&mut self, what: &str) -> Result<Token<'a>, M3dError> {
        match self.next() {
            Some(t) => Ok(t),
            None => Err(self.error_here(format!("expected {what}, found end of file"))),
        }
    }

    /// True when a token of exactly `len` bytes starts at `start` (whitespace or end after it).
    #[inline(always)]
    fn ends_at(&self, end: usize) -> bool {
        end == self.src.len() || is_space(self.src[end])
    }

    /// Reads a fixed label such as `Position:` (the message is only built on error).
    #[inline]
    pub fn label(&mut self, label: &str) -> Result<(), M3dError> {
        self.skip_space();
        let end = self.pos + label.len();
        if self.src[self.pos..].starts_with(label.as_bytes()) && self.ends_at(end) {
            self.pos = end;
            return Ok(());
        }
        self.label_slow(label).map(|_| ())
    }

    /// Reads a fixed label and returns its token (for errors located at the label).
    pub fn label_token(&mut self, label: &str) -> Result<Token<'a>, M3dError> {
        self.label_slow(label)
    }

    #[cold]
    fn label_slow(&mut self, label: &str) -> Result<Token<'a>, M3dError> {
        match self.next() {
            Some(t) if t.text == label.as_bytes() => Ok(t),
            Some(t) => Err(self.error_at(&t, format!("expected '{label}', found '{}'", t.show()))),
            None => Err(self.error_here(format!("expected '{label}', found end of file"))),
        }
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
    #[inline]
    pub fn f32(&mut self, what: &str) -> Result<f32, M3dError> {
        self.skip_space();
        if let Some((v, len)) = fast_f32(&self.src[self.pos..])
            && self.ends_at(self.pos + len)
        {
            self.pos += len;
            return Ok(v);
        }
        let t = self.expect(what)?;
        self.slow_f32(&t, what)
    }

    #[cold]
    fn slow_f32(&self, t: &Token<'a>, what: &str) -> Result<f32, M3dError> {
        let s = self.text(t, what)?;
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
                    t,
                    format!(
                        "expected {what}, found '{}' (out of the f32 range)",
                        t.show()
                    ),
                ))
            }
            _ => Err(self.error_at(
                t,
                format!("expected {what} (a finite number), found '{}'", t.show()),
            )),
        }
    }

    /// A decimal integer in `[min, max]`.
    pub fn int(&mut self, what: &str, min: i64, max: i64) -> Result<(i64, Token<'a>), M3dError> {
        self.skip_space();
        let (line, column) = (self.line, self.pos - self.line_start + 1);
        let b = &self.src[self.pos..];
        let neg = b.first() == Some(&b'-');
        let digits = b[neg as usize..]
            .iter()
            .take(18)
            .take_while(|c| c.is_ascii_digit())
            .count();
        let len = neg as usize + digits;
        if digits > 0 && digits < 18 && self.ends_at(self.pos + len) {
            let mut v: i64 = 0;
            for c in &b[neg as usize..len] {
                v = v * 10 + (c - b'0') as i64;
            }
            let v = if neg { -v } else { v };
            if (min..=max).contains(&v) {
                let text = &b[..len];
                self.pos += len;
                return Ok((v, Token { text, line, column }));
            }
        }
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

/// Exact powers of ten in f32 (10^10 = 2^10 * 5^10 and 5^10 < 2^24).
const POW10: [f32; 11] = [1.0, 1e1, 1e2, 1e3, 1e4, 1e5, 1e6, 1e7, 1e8, 1e9, 1e10];

/// Clinger's fast path: `[+-]digits[.digits][(e|E)[+-]digits]` whose decimal mantissa is at
/// most 2^24 and whose power of ten is within ±10 is one correctly rounded f32 operation on
/// exact operands, so it equals `str::parse::<f32>`. Returns the value and the bytes it
/// used (the caller checks that the token ends there); anything else returns `None`.
#[inline]
fn fast_f32(b: &[u8]) -> Option<(f32, usize)> {
    let mut i = 0;
    let neg = match b.first()? {
        b'-' => {
            i = 1;
            true
        }
        b'+' => {
            i = 1;
            false
        }
        _ => false,
    };
    let mut mant: u64 = 0;
    let int_start = i;
    while let Some(&c) = b.get(i) {
        let d = c.wrapping_sub(b'0');
        if d > 9 {
            break;
        }
        mant = mant.wrapping_mul(10).wrapping_add(d as u64);
        i += 1;
    }
    let mut digits = i - int_start;
    let mut exp: i32 = 0;
    if b.get(i) == Some(&b'.') {
        i += 1;
        let frac_start = i;
        while let Some(&c) = b.get(i) {
            let d = c.wrapping_sub(b'0');
            if d > 9 {
                break;
            }
            mant = mant.wrapping_mul(10).wrapping_add(d as u64);
            i += 1;
        }
        digits += i - frac_start;
        exp = -((i - frac_start) as i32);
    }
    // More than 18 digits may have wrapped: leave those to the standard parser.
    if digits > 18 {
        return None;
    }
    if digits == 0 {
        return None;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        i += 1;
        let eneg = match b.get(i) {
            Some(b'-') => {
                i += 1;
                true
            }
            Some(b'+') => {
                i += 1;
                false
            }
            _ => false,
        };
        let start = i;
        let mut e: i32 = 0;
        while i < b.len() && b[i].is_ascii_digit() {
            e = e.saturating_mul(10).saturating_add((b[i] - b'0') as i32);
            i += 1;
        }
        if i == start {
            return None;
        }
        exp = exp.saturating_add(if eneg { -e } else { e });
    }
    if mant > (1 << 24) || !(-10..=10).contains(&exp) {
        return None;
    }
    let m = mant as f32;
    let v = if exp >= 0 {
        m * POW10[exp as usize]
    } else {
        m / POW10[(-exp) as usize]
    };
    Some((if neg { -v } else { v }, i))
}

#[cfg(test)]
mod tests {
    use super::fast_f32;

    #[test]
    fn fast_path_equals_the_standard_parser() {
        let cases = [
            "0",
            "-0",
            "1",
            "-0.9983482",
            "67.88861",
            "1.331581E-06",
            "-3.182276E-07",
            "0.0166666",
            "1e10",
            "16777216",
            "16777217",
            "0.1",
            "3.4028235",
            "9999999e3",
            "+5.5",
            ".5",
            "5.",
            "1e-10",
            "123456.7",
        ];
        for c in cases {
            if let Some((v, len)) = fast_f32(c.as_bytes()) {
                assert_eq!(len, c.len(), "{c}");
                assert_eq!(v.to_bits(), c.parse::<f32>().unwrap().to_bits(), "{c}");
            }
        }
        // Every mantissa/exponent combination in a dense sample.
        let mut n = 0;
        for m in (0u32..=16_777_216).step_by(9973) {
            for e in -10..=10 {
                let s = format!("{m}e{e}");
                if let Some((v, _)) = fast_f32(s.as_bytes()) {
                    assert_eq!(v.to_bits(), s.parse::<f32>().unwrap().to_bits(), "{s}");
                    n += 1;
                }
            }
        }
        assert!(n > 30_000);
        for bad in ["", "-", ".", "e5", "1e", "nan", "inf"] {
            assert!(fast_f32(bad.as_bytes()).is_none(), "{bad}");
        }
        // A number followed by more characters stops early; the reader then rejects the token.
        for partial in ["1.2.3", "1x", "5abc"] {
            let (_, len) = fast_f32(partial.as_bytes()).unwrap();
            assert!(len < partial.len(), "{partial}");
        }
    }
}
