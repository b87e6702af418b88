//! Structured mutations: a seed's text is cut into tokens (names, numbers, strings,
//! comments, punctuation, space), and each mutation edits tokens as an author's
//! slip or a hostile input would: deletes, duplicates and swaps them, puts in
//! extreme numbers, other names, deep nesting and long chains, foreign characters,
//! lines of another seed, or cuts the text short.

use codegen::probe::Rng;

/// A piece of a text, as the mutations see it.
#[derive(Clone, Debug, PartialEq)]
pub struct Token {
    /// What it is.
    pub kind: Kind,
    /// Its text.
    pub text: String,
}

/// What a token is.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Kind {
    /// A name or a keyword.
    Word,
    /// A number.
    Number,
    /// A quoted string.
    Str,
    /// White space, a comment, a line break.
    Space,
    /// Anything else: one character of punctuation.
    Punct,
}

/// `text` as tokens; their texts joined give it back.
pub fn tokens(text: &str) -> Vec<Token> {
    let chars: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < chars.len() {
        let c = chars[i];
        let start = i;
        let kind = if c.is_alphabetic() || c == '_' {
            while i < chars.len() && (chars[i].is_alphanumeric() || chars[i] == '_') {
                i += 1;
            }
            Kind::Word
        } else if c.is_ascii_digit() {
            while i < chars.len()
                && (chars[i].is_ascii_alphanumeric() || chars[i] == '.' || chars[i] == '_')
            {
                i += 1;
            }
            Kind::Number
        } else if c == '"' {
            i += 1;
            while i < chars.len() && chars[i] != '"' && chars[i] != '\n' {
                i += 1;
            }
            i = (i + 1).min(chars.len());
            Kind::Str
        } else if c == '#' {
            while i < chars.len() && chars[i] != '\n' {
                i += 1;
            }
            Kind::Space
        } else if c.is_whitespace() {
            while i < chars.len() && chars[i].is_whitespace() {
                i += 1;
            }
            Kind::Space
        } else {
            i += 1;
            Kind::Punct
        };
        out.push(Token {
            kind,
            text: chars[start..i].iter().collect(),
        });
    }
    out
}

/// Numbers that find the edges: zeros, extremes, overflow, the smallest subnormal,
/// integers past 2^53, and texts that only look like numbers.
const NUMBERS: &[&str] = &[
    "0",
    "-0",
    "1",
    "-1",
    "0.5",
    "1e308",
    "1.8e308",
    "1e400",
    "-1e400",
    "5e-324",
    "1e-400",
    "9007199254740993",
    "18446744073709551616",
    "1e",
    "1.",
    ".5",
    "0x10",
    "1_000",
    "nan",
    "inf",
    "-inf",
    "1e-9",
    "360",
    "1e6",
    "1e9",
];

/// Words the inputs use, for a name to become another kind of word.
const WORDS: &[&str] = &[
    "param",
    "derived",
    "coord",
    "state",
    "extern",
    "let",
    "frame",
    "body",
    "joint",
    "load",
    "assume",
    "gravity",
    "source",
    "output",
    "case",
    "closure",
    "require",
    "for",
    "in",
    "if",
    "then",
    "else",
    "der",
    "sum",
    "force",
    "moment",
    "sin",
    "cos",
    "sqrt",
    "abs",
    "atan2",
    "t",
    "w",
    "pi",
    "m",
    "mm",
    "kg",
    "s",
    "rad",
    "deg",
    "rpm",
    "Pa",
    "MPa",
    "kHz",
    "ms",
    "drive",
    "speed_rpm",
    "yoke_deg",
    "torque_nm",
    "inertia",
    "sampling",
    "duration",
    "rate",
    "solver",
    "method",
    "rtol",
    "start",
    "periodic",
    "friction",
    "max_steps",
    "max_wall_time",
    "outputs",
    "pump",
    "params",
    "overrides",
    "control",
    "kp",
    "true",
    "false",
    "theta_min",
    "theta_max",
    "Mp",
    "R",
    "N",
    "i",
];

/// Punctuation and operators to put in.
const PUNCT: &[&str] = &[
    "(", ")", "[", "]", "{", "}", "=", "==", "<", ">=", "+", "-", "*", "/", "^", ".", "..", ",",
    ":", "->", "\"", "#", "\n", "[[", "]]",
];

/// Characters no input should hold.
const FOREIGN: &[&str] = &[
    "\0", "\u{7f}", "\u{feff}", "é", "∑", "\u{202e}", "\r", "\t", "🦀", "\\",
];

fn pick<'a>(rng: &mut Rng, from: &'a [&'a str]) -> &'a str {
    from[below(rng, from.len())]
}

/// Uniform in `0..n` (`n` > 0).
pub fn below(rng: &mut Rng, n: usize) -> usize {
    ((rng.uniform() * n as f64) as usize).min(n.saturating_sub(1))
}

/// The index of a random token of `kind`, if there is one (looked for from a random
/// start).
fn of_kind(rng: &mut Rng, toks: &[Token], kind: Kind) -> Option<usize> {
    if toks.is_empty() {
        return None;
    }
    let start = below(rng, toks.len());
    (0..toks.len())
        .map(|k| (start + k) % toks.len())
        .find(|&k| toks[k].kind == kind)
}

fn word(text: &str) -> Token {
    Token {
        kind: Kind::Word,
        text: text.to_string(),
    }
}

/// The bytes of `toks`.
fn size(toks: &[Token]) -> usize {
    toks.iter().map(|t| t.text.len()).sum()
}

/// Applies one random mutation to `toks`; `other` is another seed's text, for a
/// splice. A mutation that would grow the text past `room` more bytes is not made.
pub fn mutate(rng: &mut Rng, toks: &mut Vec<Token>, other: &str, room: usize) {
    if toks.is_empty() {
        toks.push(word(pick(rng, WORDS)));
        return;
    }
    let n = toks.len();
    let at = below(rng, n);
    match below(rng, 14) {
        // Delete a run of tokens.
        0 => {
            let len = 1 + below(rng, 8);
            toks.drain(at..(at + len).min(n));
        }
        // Duplicate a run of tokens.
        1 => {
            let len = 1 + below(rng, 8);
            let run: Vec<Token> = toks[at..(at + len).min(n)].to_vec();
            if size(&run) <= room {
                let to = below(rng, toks.len() + 1);
                toks.splice(to..to, run);
            }
        }
        // Swap two tokens.
        2 => {
            let b = below(rng, n);
            toks.swap(at, b);
        }
        // An extreme number.
        3 => {
            let k = of_kind(rng, toks, Kind::Number).unwrap_or(at);
            toks[k] = Token {
                kind: Kind::Number,
                text: pick(rng, NUMBERS).to_string(),
            };
        }
        // Another name: one of the text's own, or a word the inputs use.
        4 => {
            let k = of_kind(rng, toks, Kind::Word).unwrap_or(at);
            let text = if rng.uniform() < 0.5 {
                of_kind(rng, toks, Kind::Word)
                    .map_or_else(|| pick(rng, WORDS).to_string(), |j| toks[j].text.clone())
            } else {
                pick(rng, WORDS).to_string()
            };
            toks[k] = word(&text);
        }
        // A token put in.
        5 => {
            let t = if rng.uniform() < 0.5 {
                word(pick(rng, WORDS))
            } else {
                Token {
                    kind: Kind::Punct,
                    text: pick(rng, PUNCT).to_string(),
                }
            };
            toks.insert(at, t);
        }
        // Deep nesting around a token.
        6 => {
            let depth = [2, 50, 127, 128, 129, 1_000, 20_000][below(rng, 7)];
            let (open, close) = [("(", ")"), ("[", "]"), ("-", ""), ("abs(", ")")][below(rng, 4)];
            if (open.len() + close.len()) * depth <= room {
                toks.insert(at + 1, word(&close.repeat(depth)));
                toks.insert(at, word(&open.repeat(depth)));
            }
        }
        // A long chain after a token.
        7 => {
            let terms = [2, 127, 129, 5_000, 20_000][below(rng, 5)];
            let op = [" + ", "*", "^", " - "][below(rng, 4)];
            let term = toks[at].text.trim();
            if (term.len() + op.len()) * terms <= room {
                let chain = format!("{op}{}", vec![term; terms].join(op));
                toks.insert(at + 1, word(&chain));
            }
        }
        // Cut the text short.
        8 => toks.truncate(at),
        // A foreign character.
        9 => toks.insert(
            at,
            Token {
                kind: Kind::Punct,
                text: pick(rng, FOREIGN).to_string(),
            },
        ),
        // A line of another seed.
        10 => {
            let lines: Vec<&str> = other.lines().collect();
            if !lines.is_empty() {
                let line = lines[below(rng, lines.len())];
                if line.len() + 1 > room {
                    return;
                }
                let mut splice = tokens(line);
                splice.push(Token {
                    kind: Kind::Space,
                    text: "\n".into(),
                });
                toks.splice(at..at, splice);
            }
        }
        // A string's content emptied or doubled.
        11 => {
            if let Some(k) = of_kind(rng, toks, Kind::Str) {
                let s = toks[k].text.clone();
                toks[k].text = if rng.uniform() < 0.5 || s.len() > room {
                    "\"\"".into()
                } else {
                    format!("{s}{s}")
                };
            }
        }
        // A line duplicated many times.
        12 => {
            let starts: Vec<usize> = (0..n)
                .filter(|&k| k == 0 || toks[k - 1].text.contains('\n'))
                .collect();
            let s = starts[below(rng, starts.len())];
            let e = (s..n)
                .find(|&k| toks[k].text.contains('\n'))
                .map_or(n, |k| k + 1);
            let line: Vec<Token> = toks[s..e].to_vec();
            let times = [2, 10, 1_000][below(rng, 3)];
            if size(&line) * times <= room {
                let copies: Vec<Token> = (0..times).flat_map(|_| line.iter().cloned()).collect();
                toks.splice(e..e, copies);
            }
        }
        // A number's sign or magnitude turned.
        _ => {
            if let Some(k) = of_kind(rng, toks, Kind::Number) {
                let t = toks[k].text.clone();
                if t.len() <= room {
                    toks[k].text = [
                        format!("-{t}"),
                        format!("{t}e300"),
                        format!("{t}e-300"),
                        format!("{t}{t}"),
                    ][below(rng, 4)]
                    .clone();
                }
            }
        }
    }
}

/// The text of `toks`.
pub fn text(toks: &[Token]) -> String {
    toks.iter().map(|t| t.text.as_str()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tokens_give_the_text_back() {
        let text = "param a: m = 1.5e3 [mm] \"doc # not a comment\" # a comment\nx=(a+b)^2\n";
        assert_eq!(super::text(&tokens(text)), text);
        let kinds: Vec<Kind> = tokens("a 1 \"s\" (").iter().map(|t| t.kind).collect();
        assert_eq!(
            kinds,
            [
                Kind::Word,
                Kind::Space,
                Kind::Number,
                Kind::Space,
                Kind::Str,
                Kind::Space,
                Kind::Punct
            ]
        );
    }

    #[test]
    fn mutations_stay_within_their_room() {
        let mut rng = Rng::new(3);
        let mut toks = tokens("x = (a + b) * \"doc\"\ny = 2\n");
        for _ in 0..2_000 {
            let room = (1 << 16) - size(&toks).min(1 << 16);
            mutate(&mut rng, &mut toks, "z = [1, 2, 3]\n", room);
            assert!(size(&toks) <= (1 << 16) + 64, "{} bytes", size(&toks));
        }
    }

    #[test]
    fn mutations_are_reproducible_from_the_seed() {
        let run = |seed| {
            let mut rng = Rng::new(seed);
            let mut toks = tokens("speed_rpm = 1500\nyoke_deg = \"30\"\n");
            for _ in 0..20 {
                mutate(&mut rng, &mut toks, "rate = 5000\n", 1 << 20);
            }
            text(&toks)
        };
        assert_eq!(run(7), run(7));
        assert_ne!(run(7), run(8));
    }
}
