//! Byte spans into one model source, carried from the lexer to every diagnostic.

/// A half-open byte range `start..end` in the source of a [`crate::Source`].
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash, Default)]
pub struct Span {
    /// The offset of the first byte.
    pub start: u32,
    /// The offset just past the last byte.
    pub end: u32,
}

impl Span {
    /// The span `start..end`, from byte offsets.
    pub fn new(start: usize, end: usize) -> Span {
        Span {
            start: start as u32,
            end: end as u32,
        }
    }

    /// The smallest span covering both.
    pub fn to(self, other: Span) -> Span {
        Span {
            start: self.start.min(other.start),
            end: self.end.max(other.end),
        }
    }

    /// The span as a range of byte offsets, for slicing the source text.
    pub fn range(self) -> std::ops::Range<usize> {
        self.start as usize..self.end as usize
    }
}

/// A model source: its display name (always a relative path, so diagnostics and
/// generated provenance are the same on every machine) and its text.
#[derive(Clone, Debug)]
pub struct Source {
    /// The display name, always a relative path.
    pub name: String,
    /// The model text.
    pub text: String,
}

impl Source {
    /// A source with this display name and text.
    pub fn new(name: impl Into<String>, text: impl Into<String>) -> Source {
        Source {
            name: name.into(),
            text: text.into(),
        }
    }

    /// 1-based line and column of a byte offset.
    pub fn line_col(&self, offset: u32) -> (usize, usize) {
        let offset = (offset as usize).min(self.text.len());
        let before = &self.text[..offset];
        let line = before.matches('\n').count() + 1;
        let line_start = before.rfind('\n').map_or(0, |i| i + 1);
        let col = self.text[line_start..offset].chars().count() + 1;
        (line, col)
    }

    /// `name:line`, the provenance tag written into generated code.
    pub fn location(&self, span: Span) -> String {
        let (line, _) = self.line_col(span.start);
        format!("{}:{}", self.name, line)
    }
}
