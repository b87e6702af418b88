//! Writes one `#[test]` per file of each corpus (model files, scenario files), so
//! that a new corpus file is a new test without touching any code.

use std::fmt::Write;
use std::path::Path;

/// One `check_pass("NAME")` or `check_fail("NAME")` test per `*.EXT` file under
/// `DIR/pass` and `DIR/fail`, written to `OUT_DIR/DEST`.
fn corpus(dir: &str, ext: &str, dest: &str) {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join(dir);
    println!("cargo::rerun-if-changed={}", dir.display());
    let mut out = String::new();
    for kind in ["pass", "fail"] {
        let sub = dir.join(kind);
        println!("cargo::rerun-if-changed={}", sub.display());
        let mut names: Vec<String> = std::fs::read_dir(&sub)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().to_string())
                    .filter(|n| n.ends_with(ext))
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        for name in names {
            let stem = name.trim_end_matches(ext);
            writeln!(
                out,
                "#[test]\nfn {kind}_{}() {{\n    check_{kind}(\"{name}\");\n}}\n",
                stem.replace('-', "_")
            )
            .unwrap();
        }
    }
    let dest = Path::new(&std::env::var("OUT_DIR").unwrap()).join(dest);
    std::fs::write(dest, out).unwrap();
}

fn main() {
    corpus("corpus", ".bax", "corpus_tests.rs");
    corpus("scenarios", ".toml", "scenario_tests.rs");
}
