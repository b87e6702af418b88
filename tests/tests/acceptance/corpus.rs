//! The model corpus: every file under `corpus/pass` generates, and round-trips through
//! the printer; every file under `corpus/fail` fails with exactly the diagnostics in
//! the `.stderr` file beside it. `BLESS=1 cargo test -p bentaxis-tests --test acceptance corpus::`
//! rewrites the `.stderr` files.

use bentaxis_tests::{check_expected, root};
use model_dsl::{Source, parser::parse, printer::print_file};

fn source(kind: &str, name: &str) -> Source {
    let rel = format!("tests/corpus/{kind}/{name}");
    let text = std::fs::read_to_string(root().join(&rel)).unwrap();
    Source::new(rel, text)
}

/// The corpus models carry their parameter values as defaults, so their parameter
/// file is empty.
fn generate(model: Source) -> Result<codegen::Generated, codegen::Error> {
    codegen::generate(model, Source::new("params.toml", ""))
}

fn check_pass(name: &str) {
    let model = source("pass", name);
    if let Err(e) = generate(model.clone()) {
        panic!("{name} should generate:\n{e}");
    }
    let printed = print_file(&parse(&model.text).unwrap());
    let reprinted = print_file(&parse(&printed).unwrap());
    assert_eq!(
        printed, reprinted,
        "{name}: print → parse → print changes the text"
    );
    if let Err(e) = generate(Source::new(name, printed.clone())) {
        panic!("{name}, printed, should generate:\n{e}\n{printed}");
    }
}

fn check_fail(name: &str) {
    let model = source("fail", name);
    let rendered = match generate(model) {
        Ok(_) => panic!("{name} should fail"),
        Err(e) => e.to_string(),
    };
    let expected = root().join(format!(
        "tests/corpus/fail/{}",
        name.replace(".bax", ".stderr")
    ));
    check_expected(name, &rendered, &expected);
}

include!(concat!(env!("OUT_DIR"), "/corpus_tests.rs"));
