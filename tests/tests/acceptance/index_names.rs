//! A family's index is bound once wherever the emitted code binds it, whatever the
//! model calls it: the names the emitted code binds beside it are [`BESIDE_INDEX`],
//! and an index of one of those names, of a keyword or of a coordinate's binding is
//! renamed in the code alone.

use bentaxis_tests::root;
use codegen::naming::{BESIDE_INDEX, is_keyword};
use model_dsl::Source;
use proc_macro2::{Delimiter, TokenStream, TokenTree};

/// What one parameter list binds, and the `let` bindings of the body after it (a
/// `fn`'s, or a closure's braced body).
struct Binding {
    params: Vec<String>,
    lets: Vec<String>,
}

/// The names a parameter list binds: each entry's first identifier before its `:`
/// (`fn`) or each identifier (closure), `_` included.
fn fn_params(list: TokenStream) -> Vec<String> {
    let tokens: Vec<TokenTree> = list.into_iter().collect();
    let mut names = Vec::new();
    let mut entry_start = true;
    for (k, t) in tokens.iter().enumerate() {
        match t {
            TokenTree::Punct(p) if p.as_char() == ',' => entry_start = true,
            TokenTree::Ident(id) if entry_start => {
                if matches!(tokens.get(k + 1), Some(TokenTree::Punct(c)) if c.as_char() == ':') {
                    names.push(id.to_string());
                }
                entry_start = false;
            }
            _ => entry_start = false,
        }
    }
    names
}

/// `let NAME` and `let mut NAME` in a body, nested blocks included.
fn lets(body: TokenStream, out: &mut Vec<String>) {
    let tokens: Vec<TokenTree> = body.into_iter().collect();
    for (k, t) in tokens.iter().enumerate() {
        match t {
            TokenTree::Ident(id) if id == "let" => {
                let next = match tokens.get(k + 1) {
                    Some(TokenTree::Ident(m)) if m == "mut" => tokens.get(k + 2),
                    other => other,
                };
                if let Some(TokenTree::Ident(name)) = next {
                    out.push(name.to_string());
                }
            }
            TokenTree::Group(g) => lets(g.stream(), out),
            _ => {}
        }
    }
}

/// Every `fn`'s and closure's bindings in `tokens`, nested ones included.
fn bindings(tokens: TokenStream, out: &mut Vec<Binding>) {
    let tokens: Vec<TokenTree> = tokens.into_iter().collect();
    let mut k = 0;
    while k < tokens.len() {
        match &tokens[k] {
            TokenTree::Ident(f) if f == "fn" => {
                // `fn name(params) -> ret { body }`
                let params = tokens[k..].iter().find_map(|t| match t {
                    TokenTree::Group(g) if g.delimiter() == Delimiter::Parenthesis => {
                        Some(g.stream())
                    }
                    _ => None,
                });
                let body = tokens[k..].iter().find_map(|t| match t {
                    TokenTree::Group(g) if g.delimiter() == Delimiter::Brace => Some(g.stream()),
                    _ => None,
                });
                if let Some(params) = params {
                    let mut found = Vec::new();
                    if let Some(body) = body {
                        lets(body, &mut found);
                    }
                    out.push(Binding {
                        params: fn_params(params),
                        lets: found,
                    });
                }
            }
            TokenTree::Punct(p) if p.as_char() == '|' => {
                // `|a, b, _| body`: identifiers and commas up to the closing `|`.
                let mut names = Vec::new();
                let mut end = None;
                for (j, t) in tokens.iter().enumerate().skip(k + 1) {
                    match t {
                        TokenTree::Punct(c) if c.as_char() == '|' => {
                            end = Some(j);
                            break;
                        }
                        TokenTree::Punct(c) if c.as_char() == ',' => {}
                        TokenTree::Ident(id) => names.push(id.to_string()),
                        _ => break,
                    }
                }
                if let Some(end) = end {
                    let mut found = Vec::new();
                    if let Some(TokenTree::Group(g)) = tokens.get(end + 1)
                        && g.delimiter() == Delimiter::Brace
                    {
                        lets(g.stream(), &mut found);
                    }
                    out.push(Binding {
                        params: names,
                        lets: found,
                    });
                    k = end;
                }
            }
            TokenTree::Group(g) => bindings(g.stream(), out),
            _ => {}
        }
        k += 1;
    }
}

/// The bindings of every Rust file in `texts`.
fn all_bindings<'t>(texts: impl IntoIterator<Item = &'t str>) -> Vec<Binding> {
    let mut out = Vec::new();
    for text in texts {
        let tokens: TokenStream = text.parse().expect("emitted Rust tokenizes");
        bindings(tokens, &mut out);
    }
    out
}

/// Whether `name` binds the index `index` (or its unused form, `_index`).
fn binds(name: &str, index: &str) -> bool {
    name.strip_prefix('_').unwrap_or(name) == index
}

/// `text` with every word `from` (letters, digits and `_`) made `to`: a model's
/// index renamed, `kg` left as it is.
fn rename_word(text: &str, from: &str, to: &str) -> String {
    let mut out = String::new();
    let mut word = String::new();
    for c in text.chars().chain(std::iter::once('\n')) {
        if c.is_ascii_alphanumeric() || c == '_' {
            word.push(c);
            continue;
        }
        out.push_str(if word == from { to } else { &word });
        word.clear();
        out.push(c);
    }
    out.pop();
    out
}

/// The corpus's family model, whose index `k` is renamed `index`.
fn family_model(index: &str) -> String {
    let text = std::fs::read_to_string(root().join("tests/corpus/pass/family.bax"))
        .expect("the corpus's family model");
    rename_word(&text, "k", index)
}

/// The Rust files generated from the family model with its index named `index`.
fn generated_rust(index: &str) -> Vec<String> {
    let g = codegen::generate(
        Source::new("family.bax", family_model(index)),
        Source::new("params.toml", ""),
    )
    .unwrap_or_else(|e| panic!("the family model over `{index}` generates:\n{e}"));
    g.files
        .into_iter()
        .filter(|f| f.path.ends_with(".rs"))
        .map(|f| f.text)
        .collect()
}

/// The list is whole: in the shipped pump's code (its index `i`; hydraulics,
/// reactions, dynamics and all) and the corpus's family model's (`k`), every name
/// a parameter list binds beside the index is one of [`BESIDE_INDEX`].
#[test]
fn an_index_is_bound_beside_none_of_these() {
    let pump: Vec<String> = std::fs::read_dir(root().join("generated/src"))
        .expect("the generated tree")
        .map(|e| std::fs::read_to_string(e.expect("an entry").path()).expect("a file"))
        .collect();
    for (what, texts, index) in [
        ("the pump", pump, "i"),
        ("the family model", generated_rust("k"), "k"),
    ] {
        let lists = all_bindings(texts.iter().map(String::as_str));
        let beside: Vec<&Binding> = lists
            .iter()
            .filter(|b| b.params.iter().any(|n| binds(n, index)))
            .collect();
        assert!(
            beside.len() > 20,
            "{what}: {} parameter lists bind the index",
            beside.len()
        );
        for b in beside {
            for name in &b.params {
                let bare = name.strip_prefix('_').unwrap_or(name);
                assert!(
                    bare.is_empty() || bare == index || BESIDE_INDEX.contains(&bare),
                    "{what}: `{name}` is bound beside the index `{index}` ({:?}) but is not in BESIDE_INDEX",
                    b.params
                );
            }
        }
    }
}

/// An index named as the emitted code binds a name itself (each of
/// [`BESIDE_INDEX`], a keyword, a coordinate's binding) generates code in which
/// every parameter list binds each name once and no `let` shadows the index but
/// its own conversion to a number; the model's name stays in the documents.
#[test]
fn an_index_named_as_the_emitted_code_binds_is_renamed() {
    let names = BESIDE_INDEX
        .iter()
        .copied()
        .chain(["type", "match", "phi_d", "theta"]);
    for index in names {
        if index == "theta" {
            // A coordinate's own name is the model's to refuse, as a duplicate.
            assert!(
                codegen::generate(
                    Source::new("family.bax", family_model(index)),
                    Source::new("params.toml", "")
                )
                .is_err(),
                "an index named as a coordinate is refused"
            );
            continue;
        }
        let texts = generated_rust(index);
        let ident = format!("{index}_");
        assert!(!is_keyword(&ident) && !BESIDE_INDEX.contains(&ident.as_str()));
        let lists = all_bindings(texts.iter().map(String::as_str));
        let mut uses = 0;
        for b in &lists {
            let mut seen = std::collections::BTreeSet::new();
            for name in b.params.iter().filter(|n| *n != "_") {
                assert!(
                    seen.insert(name.as_str()),
                    "over `{index}`: `{name}` is bound twice in {:?}",
                    b.params
                );
            }
            if b.params.iter().any(|n| binds(n, &ident)) {
                uses += 1;
                let shadows = b.lets.iter().filter(|l| **l == ident).count();
                assert!(
                    shadows <= 1,
                    "over `{index}`: the index is bound {shadows} times in a body"
                );
            }
        }
        assert!(
            uses > 20,
            "over `{index}`: the index `{ident}` is bound {uses} times"
        );
        let all = texts.concat();
        assert!(
            all.contains(&format!("family {index}")),
            "over `{index}`: the documents name the model's index"
        );
    }
}

/// The shipped pump over an index named `q`, as the generated Rust names the
/// coordinates in every function: its code binds the index as `q_` and compiles
/// without a warning, and its tables fill every stage the shipped code's fill (a
/// stage missed would leave a closure that does nothing, and NaN where it is read).
#[test]
fn the_pump_over_an_index_named_q() {
    let read = |rel: &str| std::fs::read_to_string(root().join(rel)).expect("a shipped file");
    let model = rename_word(&read(model_dsl::PUMP_MODEL_PATH), "i", "q");
    let g = codegen::generate(
        Source::new(model_dsl::PUMP_MODEL_PATH, model),
        Source::new(
            model_dsl::REFERENCE_PARAMS_PATH,
            read(model_dsl::REFERENCE_PARAMS_PATH),
        ),
    )
    .unwrap_or_else(|e| panic!("the pump over `q` generates:\n{e}"));
    crate::corpus::assert_compiles("pump-over-q", &g);
    let tables = g
        .files
        .iter()
        .find(|f| f.path == "generated/src/tables.rs")
        .expect("the tables");
    let does_nothing = |text: &str| text.matches("| {}").count();
    assert_eq!(
        does_nothing(&tables.text),
        does_nothing(&read("generated/src/tables.rs")),
        "closures that do nothing over `q_` against `i`"
    );
    assert!(tables.text.contains("|p, q, v, q_, out|"));
}
