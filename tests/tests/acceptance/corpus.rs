//! The model corpus: every file under `corpus/pass` generates Rust that compiles
//! without a warning, and round-trips through the printer; every file under
//! `corpus/fail` fails with exactly the diagnostics in the `.stderr` file beside it.
//! `BLESS=1 cargo test -p bentaxis-tests --test acceptance corpus::` rewrites the
//! `.stderr` files.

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

/// Compiles the generated crate `g` (its metadata: every type and borrow checked)
/// with rustc's warnings denied (the workspace lints the pump's with clippy too);
/// panics with rustc's messages where it does not, and keeps the crate there.
pub(crate) fn assert_compiles(what: &str, g: &codegen::Generated) {
    let dir = std::path::Path::new(env!("CARGO_TARGET_TMPDIR"))
        .join(format!("corpus-{}-{what}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for f in g.files.iter().filter(|f| f.path.ends_with(".rs")) {
        let path = dir.join(&f.path);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, &f.text).unwrap();
    }
    let rustc = std::env::var("RUSTC").unwrap_or_else(|_| "rustc".into());
    let out = std::process::Command::new(rustc)
        .args([
            "--edition",
            "2024",
            "--crate-type",
            "lib",
            "--crate-name",
            "generated",
        ])
        .args(["--emit=metadata", "-D", "warnings", "-o"])
        .arg(dir.join("generated.rmeta"))
        .arg(dir.join("generated/src/lib.rs"))
        .output()
        .expect("rustc runs");
    // Kept where it fails, for a look at the code.
    assert!(
        out.status.success(),
        "{what}: the generated crate in {} does not compile cleanly:\n{}",
        dir.display(),
        String::from_utf8_lossy(&out.stderr)
    );
    let _ = std::fs::remove_dir_all(&dir);
}

fn check_pass(name: &str) {
    let model = source("pass", name);
    match generate(model.clone()) {
        Ok(g) => assert_compiles(name, &g),
        Err(e) => panic!("{name} should generate:\n{e}"),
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
