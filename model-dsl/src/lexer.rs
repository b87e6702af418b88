//! Turns model text into tokens with spans. `#` starts a comment that runs to the end of
//! the line; white space and newlines only separate tokens.

use crate::diag::{Code, Diagnostic};
use crate::span::Span;

/// A token of model text.
#[derive(Clone, Debug, PartialEq)]
pub enum Tok {
    /// A name or a keyword: an ASCII letter or `_`, then letters, digits and `_`.
    Ident(String),
    /// A number without its sign, such as `9`, `0.5` or `2.5e-3`; always finite.
    Num(f64),
    /// A doc string: the text between two `"` on one line, without the quotes.
    Str(String),
    /// `(`
    LParen,
    /// `)`
    RParen,
    /// `[`
    LBracket,
    /// `]`
    RBracket,
    /// `{`
    LBrace,
    /// `}`
    RBrace,
    /// `,`
    Comma,
    /// `:`
    Colon,
    /// `=`
    Eq,
    /// `==`
    EqEq,
    /// `<`
    Lt,
    /// `<=`
    Le,
    /// `>`
    Gt,
    /// `>=`
    Ge,
    /// `+`
    Plus,
    /// `-`
    Minus,
    /// `*`
    Star,
    /// `/`
    Slash,
    /// `^`
    Caret,
    /// `.`
    Dot,
    /// `..`
    DotDot,
    /// `->`
    Arrow,
    /// The end of the text: the last token of every lexed source.
    Eof,
}

impl Tok {
    /// How the token is named in a syntax error.
    pub fn describe(&self) -> String {
        match self {
            Tok::Ident(s) => format!("`{s}`"),
            Tok::Num(v) => format!("number `{v}`"),
            Tok::Str(_) => "a string".to_string(),
            Tok::Eof => "the end of the file".to_string(),
            other => format!("`{}`", other.text()),
        }
    }

    fn text(&self) -> &'static str {
        match self {
            Tok::LParen => "(",
            Tok::RParen => ")",
            Tok::LBracket => "[",
            Tok::RBracket => "]",
            Tok::LBrace => "{",
            Tok::RBrace => "}",
            Tok::Comma => ",",
            Tok::Colon => ":",
            Tok::Eq => "=",
            Tok::EqEq => "==",
            Tok::Lt => "<",
            Tok::Le => "<=",
            Tok::Gt => ">",
            Tok::Ge => ">=",
            Tok::Plus => "+",
            Tok::Minus => "-",
            Tok::Star => "*",
            Tok::Slash => "/",
            Tok::Caret => "^",
            Tok::Dot => ".",
            Tok::DotDot => "..",
            Tok::Arrow => "->",
            _ => "?",
        }
    }
}

/// A token and where it stands.
#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    /// The token.
    pub tok: Tok,
    /// Its bytes in the source; empty for [`Tok::Eof`].
    pub span: Span,
}

/// The longest text the lexer takes: a hundred times the pump model, and far inside
/// the 4 GiB that spans can address.
pub const MAX_SOURCE_BYTES: usize = 4 << 20;

/// Splits model text into tokens, ending with [`Tok::Eof`]; reports the first
/// unterminated string, malformed or overflowing number, or unexpected character,
/// and a text longer than [`MAX_SOURCE_BYTES`].
pub fn lex(text: &str) -> Result<Vec<Token>, Diagnostic> {
    if text.len() > MAX_SOURCE_BYTES {
        return Err(Diagnostic::new(
            Code::Limit,
            format!(
                "the text is {} bytes long; a model or an expression may be at most {} MiB",
                text.len(),
                MAX_SOURCE_BYTES >> 20
            ),
        )
        .primary(Span::new(0, 0), "the text starts here"));
    }
    let bytes = text.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < bytes.len() {
        let c = bytes[i];
        let start = i;
        match c {
            b' ' | b'\t' | b'\r' | b'\n' => {
                i += 1;
                continue;
            }
            b'#' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
                continue;
            }
            b'"' => {
                i += 1;
                while i < bytes.len() && bytes[i] != b'"' {
                    if bytes[i] == b'\n' {
                        break;
                    }
                    i += 1;
                }
                if i >= bytes.len() || bytes[i] != b'"' {
                    return Err(Diagnostic::new(Code::Syntax, "unterminated string")
                        .primary(Span::new(start, i), "this string has no closing `\"`"));
                }
                i += 1;
                out.push(Token {
                    tok: Tok::Str(text[start + 1..i - 1].to_string()),
                    span: Span::new(start, i),
                });
                continue;
            }
            b'0'..=b'9' => {
                i = lex_number(bytes, i);
                let lit = &text[start..i];
                let value: f64 = lit.parse().map_err(|_| {
                    Diagnostic::new(Code::Syntax, format!("malformed number `{lit}`"))
                        .primary(Span::new(start, i), "not a number")
                })?;
                if !value.is_finite() {
                    return Err(Diagnostic::new(
                        Code::NonFinite,
                        format!("the number `{lit}` is too large for a 64-bit float"),
                    )
                    .primary(Span::new(start, i), "overflows to infinity")
                    .note("the largest is about 1.8e308"));
                }
                out.push(Token {
                    tok: Tok::Num(value),
                    span: Span::new(start, i),
                });
                continue;
            }
            c if c.is_ascii_alphabetic() || c == b'_' => {
                while i < bytes.len() && (bytes[i].is_ascii_alphanumeric() || bytes[i] == b'_') {
                    i += 1;
                }
                out.push(Token {
                    tok: Tok::Ident(text[start..i].to_string()),
                    span: Span::new(start, i),
                });
                continue;
            }
            _ => {}
        }
        let two = bytes.get(i + 1).copied();
        let (tok, len) = match (c, two) {
            (b'=', Some(b'=')) => (Tok::EqEq, 2),
            (b'<', Some(b'=')) => (Tok::Le, 2),
            (b'>', Some(b'=')) => (Tok::Ge, 2),
            (b'.', Some(b'.')) => (Tok::DotDot, 2),
            (b'-', Some(b'>')) => (Tok::Arrow, 2),
            (b'(', _) => (Tok::LParen, 1),
            (b')', _) => (Tok::RParen, 1),
            (b'[', _) => (Tok::LBracket, 1),
            (b']', _) => (Tok::RBracket, 1),
            (b'{', _) => (Tok::LBrace, 1),
            (b'}', _) => (Tok::RBrace, 1),
            (b',', _) => (Tok::Comma, 1),
            (b':', _) => (Tok::Colon, 1),
            (b'=', _) => (Tok::Eq, 1),
            (b'<', _) => (Tok::Lt, 1),
            (b'>', _) => (Tok::Gt, 1),
            (b'+', _) => (Tok::Plus, 1),
            (b'-', _) => (Tok::Minus, 1),
            (b'*', _) => (Tok::Star, 1),
            (b'/', _) => (Tok::Slash, 1),
            (b'^', _) => (Tok::Caret, 1),
            (b'.', _) => (Tok::Dot, 1),
            _ => {
                let ch = text[i..].chars().next().unwrap_or('?');
                return Err(
                    Diagnostic::new(Code::Syntax, format!("unexpected character `{ch}`"))
                        .primary(Span::new(i, i + ch.len_utf8()), "not part of the language"),
                );
            }
        };
        i += len;
        out.push(Token {
            tok,
            span: Span::new(start, i),
        });
    }
    out.push(Token {
        tok: Tok::Eof,
        span: Span::new(text.len(), text.len()),
    });
    Ok(out)
}

/// The end of a number starting at `i`: digits, an optional fraction (but not the `..`
/// of a range) and an optional exponent.
fn lex_number(b: &[u8], mut i: usize) -> usize {
    let digits = |b: &[u8], mut i: usize| {
        while i < b.len() && b[i].is_ascii_digit() {
            i += 1;
        }
        i
    };
    i = digits(b, i);
    if i + 1 < b.len() && b[i] == b'.' && b[i + 1].is_ascii_digit() {
        i = digits(b, i + 1);
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'-' || b[j] == b'+') {
            j += 1;
        }
        if j < b.len() && b[j].is_ascii_digit() {
            i = digits(b, j);
        }
    }
    i
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ranges_are_not_fractions() {
        let toks: Vec<Tok> = lex("1..N 2.5e-3")
            .unwrap()
            .into_iter()
            .map(|t| t.tok)
            .collect();
        assert_eq!(
            toks,
            vec![
                Tok::Num(1.0),
                Tok::DotDot,
                Tok::Ident("N".into()),
                Tok::Num(2.5e-3),
                Tok::Eof
            ]
        );
    }
}
