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
}

impl Code {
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
        }
    }
}

/// One labelled span of a diagnostic.
#[derive(Clone, Debug, PartialEq)]
pub struct Label {
    pub span: Span,
    pub message: String,
    pub primary: bool,
}

/// One model error.
#[derive(Clone, Debug, PartialEq)]
pub struct Diagnostic {
    pub code: Code,
    pub message: String,
    pub labels: Vec<Label>,
    pub notes: Vec<String>,
}

impl Diagnostic {
    pub fn new(code: Code, message: impl Into<String>) -> Diagnostic {
        Diagnostic {
            code,
            message: message.into(),
            labels: Vec::new(),
            notes: Vec::new(),
        }
    }

    pub fn primary(mut self, span: Span, message: impl Into<String>) -> Diagnostic {
        self.labels.push(Label {
            span,
            message: message.into(),
            primary: true,
        });
        self
    }

    pub fn secondary(mut self, span: Span, message: impl Into<String>) -> Diagnostic {
        self.labels.push(Label {
            span,
            message: message.into(),
            primary: false,
        });
        self
    }

    pub fn note(mut self, note: impl Into<String>) -> Diagnostic {
        self.notes.push(note.into());
        self
    }

    /// The span of the first primary label, if any.
    pub fn primary_span(&self) -> Option<Span> {
        self.labels.iter().find(|l| l.primary).map(|l| l.span)
    }

    /// Renders the diagnostic without colour: a header, `┌─ file:line:col`, the excerpt
    /// with its labels, and the notes.
    pub fn render(&self, source: &Source) -> String {
        let file = SimpleFile::new(source.name.as_str(), source.text.as_str());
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
        term::emit_into_string(&config, &file, &diagnostic)
            .unwrap_or_else(|e| format!("error[{}]: {} ({e})\n", self.code.as_str(), self.message))
    }
}

/// All errors found in one model, in source order.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[error("{} error(s) in the model", .diagnostics.len())]
pub struct Diagnostics {
    pub diagnostics: Vec<Diagnostic>,
}

impl Diagnostics {
    pub fn render(&self, source: &Source) -> String {
        self.diagnostics
            .iter()
            .map(|d| d.render(source))
            .collect::<Vec<_>>()
            .join("\n")
    }
}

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
    candidates
        .into_iter()
        .map(|c| (edit_distance(name, c), c))
        .filter(|(d, _)| *d <= limit)
        .min()
        .map(|(_, c)| c)
}

fn edit_distance(a: &str, b: &str) -> usize {
    let a: Vec<char> = a.chars().collect();
    let b: Vec<char> = b.chars().collect();
    let mut prev: Vec<usize> = (0..=b.len()).collect();
    for (i, ca) in a.iter().enumerate() {
        let mut cur = vec![i + 1];
        for (j, cb) in b.iter().enumerate() {
            let sub = prev[j] + usize::from(!ca.eq_ignore_ascii_case(cb));
            cur.push(sub.min(prev[j + 1] + 1).min(cur[j] + 1));
        }
        prev = cur;
    }
    prev[b.len()]
}
