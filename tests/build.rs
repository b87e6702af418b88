//! Writes one `#[test]` per file of the model corpus, so that a new corpus file is a
//! new test without touching any code.

use std::fmt::Write;
use std::path::Path;

fn main() {
    let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("corpus");
    println!("cargo::rerun-if-changed={}", dir.display());
    let mut out = String::new();
    for kind in ["pass", "fail"] {
        let sub = dir.join(kind);
        println!("cargo::rerun-if-changed={}", sub.display());
        let mut names: Vec<String> = std::fs::read_dir(&sub)
            .map(|d| {
                d.filter_map(|e| e.ok())
                    .map(|e| e.file_name().to_string_lossy().to_string())
                    .filter(|n| n.ends_with(".bax"))
                    .collect()
            })
            .unwrap_or_default();
        names.sort();
        for name in names {
            let stem = name.trim_end_matches(".bax");
            writeln!(
                out,
                "#[test]\nfn {kind}_{}() {{\n    check_{kind}(\"{name}\");\n}}\n",
                stem.replace('-', "_")
            )
            .unwrap();
        }
    }
    let dest = Path::new(&std::env::var("OUT_DIR").unwrap()).join("corpus_tests.rs");
    std::fs::write(dest, out).unwrap();
}
