//! The generated tree is fresh, regen is deterministic, and an edited model makes the
//! check fail.

use bentaxis_tests::root;
use xtask::{Mode, REGEN_COMMAND, regen};

#[test]
fn generated_tree_is_fresh() {
    let report = regen(&root(), Mode::Check).unwrap_or_else(|e| panic!("regen failed:\n{e}"));
    assert!(
        report.changed.is_empty() && report.extra.is_empty(),
        "the generated tree is stale: {:?} {:?}\nrun `{REGEN_COMMAND}` and commit the result",
        report.changed,
        report.extra
    );
}

#[test]
fn regen_is_deterministic() {
    // Each run builds its hash maps with fresh random seeds, so any dependence of the
    // output on hash order shows up as a difference.
    let a = xtask::generate(&root()).unwrap_or_else(|e| panic!("{e}"));
    let b = xtask::generate(&root()).unwrap_or_else(|e| panic!("{e}"));
    assert_eq!(a.files.len(), b.files.len());
    for (x, y) in a.files.iter().zip(&b.files) {
        assert_eq!(x.path, y.path);
        assert!(x.text == y.text, "{} differs between two regens", x.path);
        assert!(
            !x.text.contains("/work/") && !x.text.contains("/home/"),
            "{} holds an absolute path",
            x.path
        );
    }
}

/// A copy of the inputs and outputs of regen in a scratch directory.
fn scratch(tag: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("bentaxis-regen-{tag}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    for sub in ["model-dsl/models", "generated/src"] {
        std::fs::create_dir_all(dir.join(sub)).unwrap();
        for entry in std::fs::read_dir(root().join(sub)).unwrap() {
            let entry = entry.unwrap();
            std::fs::copy(entry.path(), dir.join(sub).join(entry.file_name())).unwrap();
        }
    }
    for file in ["EQUATIONS.md", "model.json"] {
        let rel = format!("generated/{file}");
        std::fs::copy(root().join(&rel), dir.join(&rel)).unwrap();
    }
    dir
}

#[test]
fn editing_the_model_makes_check_fail() {
    let dir = scratch("edit");
    let clean = regen(&dir, Mode::Check).unwrap_or_else(|e| panic!("{e}"));
    assert!(clean.changed.is_empty(), "the copy starts fresh");
    let model = dir.join(model_dsl::PUMP_MODEL_PATH);
    let text = std::fs::read_to_string(&model).unwrap();
    let edited = text.replace("cg = rE + rWP*Dp.e3", "cg = rE + 2*rWP*Dp.e3");
    assert_ne!(text, edited, "the edit applies");
    std::fs::write(&model, edited).unwrap();
    let stale = regen(&dir, Mode::Check).unwrap_or_else(|e| panic!("{e}"));
    assert!(
        stale
            .changed
            .contains(&"generated/src/kinematics.rs".to_string()),
        "{:?}",
        stale.changed
    );
    assert!(
        stale
            .changed
            .contains(&"generated/EQUATIONS.md".to_string()),
        "{:?}",
        stale.changed
    );
    // Writing brings the tree back in line; checking again passes.
    regen(&dir, Mode::Write).unwrap();
    assert!(regen(&dir, Mode::Check).unwrap().changed.is_empty());
    // A stray file in generated/src is reported, and removed by a write.
    std::fs::write(dir.join("generated/src/stray.rs"), "// not generated\n").unwrap();
    assert_eq!(
        regen(&dir, Mode::Check).unwrap().extra,
        vec!["generated/src/stray.rs".to_string()]
    );
    regen(&dir, Mode::Write).unwrap();
    assert!(!dir.join("generated/src/stray.rs").exists());
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_broken_model_leaves_the_tree_alone() {
    let dir = scratch("broken");
    let model = dir.join(model_dsl::PUMP_MODEL_PATH);
    let text = std::fs::read_to_string(&model).unwrap();
    std::fs::write(
        &model,
        text.replace("let rJ = [0, 0, Lis]", "let rJ = [0, 0, Lsi]"),
    )
    .unwrap();
    let before = std::fs::read_to_string(dir.join("generated/src/kinematics.rs")).unwrap();
    let err = match regen(&dir, Mode::Write) {
        Ok(_) => panic!("a model with an unknown name must not generate"),
        Err(e) => e.to_string(),
    };
    assert!(
        err.contains("unknown name `Lsi`") && err.contains("did you mean `Lis`?"),
        "{err}"
    );
    assert_eq!(
        before,
        std::fs::read_to_string(dir.join("generated/src/kinematics.rs")).unwrap()
    );
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn a_checkout_with_crlf_line_endings_is_fresh() {
    let dir = scratch("crlf");
    let files = [
        "generated/EQUATIONS.md",
        "generated/model.json",
        "generated/src/kinematics.rs",
    ];
    for rel in files {
        let path = dir.join(rel);
        let text = std::fs::read_to_string(&path).unwrap();
        std::fs::write(&path, text.replace('\n', "\r\n")).unwrap();
    }
    let check = regen(&dir, Mode::Check).unwrap_or_else(|e| panic!("{e}"));
    assert!(check.changed.is_empty(), "{:?}", check.changed);
    assert!(check.functions.is_empty(), "{:?}", check.functions);
    // A write leaves LF, as .gitattributes asks of a checkout.
    regen(&dir, Mode::Write).unwrap();
    for rel in files {
        let text = std::fs::read_to_string(dir.join(rel)).unwrap();
        assert!(!text.contains('\r'), "{rel} keeps CR");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn regen_names_the_functions_an_edit_changes() {
    let dir = scratch("report");
    let model = dir.join(model_dsl::PUMP_MODEL_PATH);
    let text = std::fs::read_to_string(&model).unwrap();
    std::fs::write(
        &model,
        text.replacen("        mass = Mp\n", "        mass = 1.03*Mp\n", 1),
    )
    .unwrap();
    let report = regen(&dir, Mode::Write).unwrap_or_else(|e| panic!("{e}"));
    let mass = report
        .functions
        .iter()
        .find(|f| f.name == "mass_piston")
        .expect("the piston's mass properties change");
    // `mass = 1.03*Mp` and the weight 1.03*g*Mp: one product more each.
    assert_eq!((mass.before, mass.after), (Some(1), Some(3)));
    assert_eq!(mass.word(), "changed");
    assert!(
        report
            .functions
            .iter()
            .all(|f| !f.name.starts_with("body_") && !f.name.starts_with("family_i_")),
        "the piston's mass changes no motion and no hydraulics: {:?}",
        report.functions
    );
    // Regenerating again finds nothing to report.
    let again = regen(&dir, Mode::Write).unwrap();
    assert!(again.functions.is_empty(), "{:?}", again.functions);
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn generated_files_are_marked_for_review_tools() {
    let attributes = std::fs::read_to_string(bentaxis_tests::root().join(".gitattributes"))
        .expect("a .gitattributes at the root");
    let line = attributes
        .lines()
        .find(|l| l.starts_with("generated/**"))
        .expect("a line for generated/**");
    for attr in ["linguist-generated=true", "eol=lf"] {
        assert!(line.contains(attr), "{line} lacks {attr}");
    }
}
