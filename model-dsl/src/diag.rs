//! Model diagnostics: an error code, a message, labelled spans and notes, rendered as
//! `file:line:col` with an excerpt of the source.

use crate::span::{Source, Span};
use codespan_reporting::diagnostic::{Diagnostic as CsDiagnostic, Label as CsLabel};
use codespan_reporting::files::SimpleFile;
use codespan_reporting::term;

/// Stable error codes. Each one has at least one file in the failing-model corpus.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum Code {
    /// A character or token the grammar does not accept.
    Syntax,
    /// A name that is not declared.
    UnknownName,
    /// A name declared twice.
    Duplicate,
    /// Operands whose physical dimensions do not agree.
    Dimension,
    /// A scalar where a vector is needed, a frame where a number is needed, and so on.
    Type,
    /// Definitions that depend on each other in a circle.
    Cycle,
    /// A call with the wrong number of arguments.
    Arity,
    /// A unit name that is not known.
    UnknownUnit,
    /// A declaration that is valid syntax but not allowed where it stands.
    Misplaced,
    /// A closure condition that the closed forms of the model do not satisfy.
    Closure,
    /// A value outside the bound its declaration gives (a negative mass, say).
    Bound,
    /// An expression that the generator cannot lower (for example, a derivative of an
    /// order the coordinates do not carry).
    Lowering,
    /// Joints whose reactions the bodies' equations do not determine: more equations
    /// than reaction components, fewer, or a structurally singular system.
    Reactions,
    /// Sources that do not partition the reaction solve's terms: a term in none, or
    /// in two.
    Sources,
    /// A number, or a constant the generator folds, that overflows to infinity or
    /// is not a number.
    NonFinite,
    /// An input past a limit that keeps every later pass bounded: an expression
    /// nested too deep, a file too large.
    Limit,
}

impl Code {
    /// The code as a diagnostic shows it, `E0001` to `E0016`.
    pub fn as_str(self) -> &'static str {
        match self {
            Code::Syntax => "E0001",
            Code::UnknownName => "E0002",
            Code::Duplicate => "E0003",
            Code::Dimension => "E0004",
            Code::Type => "E0005",
            Code::Cycle => "E0006",
            Code::Arity => "E0007",
            Code::UnknownUnit => "E0008",
            Code::Misplaced => "E0009",
            Code::Closure => "E0010",
            Code::Lowering => "E0011",
            Code::Bound => "E0012",
            Code::Reactions => "E0013",
            Code::Sources => "E0014",
            Code::NonFinite => "E0015",
            Code::Limit => "E0016",
        }
    }
}

/// One labelled span of a diagnostic.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    /// The source text the label points at.
    pub span: Span,
    /// What the label says there.
    pub message: String,
    /// Whether it marks the error itself, rather than a place that explains it.
    pub primary: bool,
}

/// One model error.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    /// The kind of error.
    pub code: Code,
    /// The headline, after `error[CODE]:`.
    pub message: String,
    /// The spans it points at, in the order they were added.
    pub labels: Vec<Label>,
    /// Lines printed after the excerpt, such as "did you mean" hints.
    pub notes: Vec<String>,
}

impl Diagnostic {
    /// A diagnostic with no labels or notes yet.
    pub fn new(code: Code, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            code,
            message: message.into(),
            labels: Vec::new(),
            notes: Vec::new(),
        }
    }

    /// Adds a primary label: where the error is.
    pub fn primary(mut self, span: Span, message: impl Into<String>) -> Diagnostic {
        self.labels.push(Label {
            span,
            message: message.into(),
            primary: true,
        });
        self
    }

    /// Adds a secondary label: a place that explains the error, such as a first
    /// declaration.
    pub fn secondary(mut self, span: Span, message: impl Into<String>) -> Diagnostic {
        self.labels.push(Label {
            span,
            message: message.into(),
            primary: false,
        });
        self
    }

    /// Adds a note.
    pub fn note(mut self, note: impl Into<String>) -> Diagnostic {
        self.notes.push(note.into());
        self
    }

    /// The same diagnostic with every span moved `offset` bytes on: for a text
    /// checked on its own and reported where it stands in a larger file.
    pub fn shifted(mut self, offset: u32) -> Diagnostic {
        for l in &mut self.labels {
            l.span = Span {
                start: l.span.start + offset,
                end: l.span.end + offset,
            };
        }
        self
    }

    /// The span of the first primary label, if any.
    pub fn primary_span(&self) -> Option<Span> {
        self.labels.iter().find(|l| l.primary).map(|l| l.span)
    }

    /// Renders the diagnostic without colour: a header, `┌─ file:line:col`, the excerpt
    /// with its labels, and the notes.
    pub fn render(&self, source: &Source) -> String {
        self.render_in(&SimpleFile::new(source.name.as_str(), source.text.as_str()))
    }

    /// As [`Diagnostic::render`], in a file whose line index is built already.
    fn render_in(&self, file: &SimpleFile<&str, &str>) -> String {
        let labels = self
            .labels
            .iter()
            .map(|l| {
                let label = if l.primary {
                    CsLabel::primary((), l.span.range())
                } else {
                    CsLabel::secondary((), l.span.range())
                };
                label.with_message(&l.message)
            })
            .collect();
        let diagnostic = CsDiagnostic::error()
            .with_code(self.code.as_str())
            .with_message(&self.message)
            .with_labels(labels)
            .with_notes(self.notes.clone());
        let config = term::Config::default();
        term::emit_into_string(&config, file, &diagnostic)
            .unwrap_or_else(|e| format!("error[{}]: {} ({e})\n", self.code.as_str(), self.message))
    }
}

/// All errors found in one model, in source order.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{} error(s) in the model", .diagnostics.len())]
pub struct Diagnostics {
    /// The errors, one diagnostic each.
    pub diagnostics: Vec<Diagnostic>,
}

impl Diagnostics {
    /// Renders each diagnostic as [`Diagnostic::render`] does, one after another, the
    /// first [`MAX_RENDERED`] of them, then how many more there are. The file's line
    /// index is built once, so that rendering is linear in the file and the count.
    pub fn render(&self, source: &Source) -> String {
        let file = SimpleFile::new(source.name.as_str(), source.text.as_str());
        let mut parts: Vec<String> = self
            .diagnostics
            .iter()
            .take(MAX_RENDERED)
            .map(|d| d.render_in(&file))
            .collect();
        let more = self.diagnostics.len().saturating_sub(MAX_RENDERED);
        if more > 0 {
            parts.push(format!(
                "and {more} more error(s) in {}, not shown\n",
                source.name
            ));
        }
        parts.join("\n")
    }
}

/// The most diagnostics [`Diagnostics::render`] shows: past this, more of them help
/// nobody, and the rest are counted.
pub const MAX_RENDERED: usize = 100;

impl From<Diagnostic> for Diagnostics {
    fn from(d: Diagnostic) -> Diagnostics {
        Diagnostics {
            diagnostics: vec![d],
        }
    }
}

/// The closest candidate by edit distance, for "did you mean" hints.
pub fn closest<'a>(name: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (name.chars().count() / 3).max(1);
    // Ties go to the longest common prefix, then to the first name alphabetically.
    let prefix = |c: &str| {
        usize::MAX
            - name
                .chars()
                .zip(c.chars())
                .take_while(|(a, b)| a == b)
                .count()
    };
    let len = name.chars().count();
    candidates
        .into_iter()
        // A length that differs by more than the limit is farther than it.
        .filter(|c| c.chars().count().abs_diff(len) <= limit)
        .map(|c| (edit_distance(name, c), prefix(c), c))
        .filter(|(d, _, _)| *d <= limit)
        .min()
        .map(|(_, _, c)| c)
}

/// Optimal string alignment distance: insertions, deletions, substitutions (case
/// is free) and transpositions of neighbours each cost one.
fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().map(|c| c.to_ascii_lowercase()).collect();
    let b: Vec<char> = b.chars().map(|c| c.to_ascii_lowercase()).collect();
    let (n, m) = (a.len(), b.len());
    let mut d = vec![vec![0usize; m + 1]; n + 1];
    for (i, row) in d.iter_mut().enumerate() {
        row[0] = i;
    }
    for (j, cell) in d[0].iter_mut().enumerate() {
        *cell = j;
    }
    for i in 1..=n {
        for j in 1..=m {
            let cost = usize::from(a[i - 1] != b[j - 1]);
            d[i][j] = (d[i - 1][j] + 1)
                .min(d[i][j - 1] + 1)
                .min(d[i - 1][j - 1] + cost);
            if i > 1 && j > 1 && a[i - 1] == b[j - 2] && a[i - 2] == b[j - 1] {
                d[i][j] = d[i][j].min(d[i - 2][j - 2] + 1);
            }
        }
    }
    d[n][m]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hints() {
        assert_eq!(closest("Lsi", ["Lis", "LCR", "Ry"]), Some("Lis"));
        assert_eq!(closest("sinn", ["sin", "sign"]), Some("sin"));
        assert_eq!(closest("zzz", ["Lis"]), None);
    }
}
