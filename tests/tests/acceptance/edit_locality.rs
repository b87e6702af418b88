//! A model edit changes only what it changes: typical edits of the model, applied to a
//! copy of the inputs and regenerated there, change a bounded set of lines of the
//! listing, of the Rust and of model.json.

use bentaxis_tests::root;
use similar::{ChangeTag, TextDiff};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use xtask::{Mode, regen};

/// A scratch copy of the model, its reference parameters and the generated tree.
fn scratch(tag: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("bentaxis-locality-{tag}-{}", std::process::id()));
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

/// Every generated file's text, by path.
fn tree(dir: &Path) -> BTreeMap<String, String> {
    let mut out = BTreeMap::new();
    for rel in ["generated/EQUATIONS.md", "generated/model.json"] {
        out.insert(
            rel.to_string(),
            std::fs::read_to_string(dir.join(rel)).unwrap(),
        );
    }
    for entry in std::fs::read_dir(dir.join("generated/src")).unwrap() {
        let path = entry.unwrap().path();
        let rel = format!(
            "generated/src/{}",
            path.file_name().unwrap().to_string_lossy()
        );
        out.insert(rel, std::fs::read_to_string(&path).unwrap());
    }
    out
}

/// Lines changed (removed plus added) per group of files: the listing, the Rust and
/// model.json; and the functions regen reports changed.
#[derive(Debug, Default)]
struct Changed {
    listing: usize,
    rust: usize,
    json: usize,
    /// The changed lines themselves: `-` or `+`, and the file and text.
    lines: Vec<(char, String)>,
    functions: Vec<String>,
}

fn changed(before: &BTreeMap<String, String>, after: &BTreeMap<String, String>) -> Changed {
    let mut out = Changed::default();
    let empty = String::new();
    let paths: std::collections::BTreeSet<&String> = before.keys().chain(after.keys()).collect();
    for path in paths {
        let a = before.get(path).unwrap_or(&empty);
        let b = after.get(path).unwrap_or(&empty);
        let diff = TextDiff::from_lines(a, b);
        let mut n = 0;
        for change in diff.iter_all_changes() {
            let sign = match change.tag() {
                ChangeTag::Equal => continue,
                ChangeTag::Delete => '-',
                ChangeTag::Insert => '+',
            };
            n += 1;
            out.lines
                .push((sign, format!("{path}: {}", change.value().trim_end())));
        }
        if path.ends_with(".md") {
            out.listing += n;
        } else if path.ends_with(".json") {
            out.json += n;
        } else {
            out.rust += n;
        }
    }
    out
}

/// An edit of one input file: its path and what it does to the text.
type Edit<'a> = (&'a str, &'a dyn Fn(&str) -> String);

/// Applies `edit` to the named model input files of a scratch copy, regenerates, and
/// returns what changed.
fn apply(tag: &str, edits: &[Edit]) -> Changed {
    let dir = scratch(tag);
    let before = tree(&dir);
    for (rel, edit) in edits {
        let path = dir.join(rel);
        let text = std::fs::read_to_string(&path).unwrap();
        let new = edit(&text);
        assert_ne!(text, new, "{tag}: the edit of {rel} applies");
        std::fs::write(&path, new).unwrap();
    }
    let report = regen(&dir, Mode::Write).unwrap_or_else(|e| panic!("{tag}: regen failed:\n{e}"));
    let after = tree(&dir);
    std::fs::remove_dir_all(&dir).unwrap();
    let mut c = changed(&before, &after);
    c.functions = report.functions.into_iter().map(|f| f.name).collect();
    eprintln!(
        "{tag}: listing {} rust {} json {}, functions {:?}",
        c.listing, c.rust, c.json, c.functions
    );
    c
}

/// Holds the lines changed to bounds: about one and a half times what the edit
/// changed when this test was written, so that a generator change that spreads a
/// diff fails here.
#[track_caller]
fn within(c: &Changed, listing: usize, rust: usize, json: usize) {
    assert!(
        c.listing <= listing && c.rust <= rust && c.json <= json,
        "listing {} (at most {listing}), rust {} (at most {rust}), json {} (at most {json}):\n{}",
        c.listing,
        c.rust,
        c.json,
        report(c)
    );
}

const MODEL: &str = model_dsl::PUMP_MODEL_PATH;
const PARAMS: &str = model_dsl::REFERENCE_PARAMS_PATH;

fn replace_once(text: &str, from: &str, to: &str) -> String {
    assert_eq!(text.matches(from).count(), 1, "`{from}` occurs once");
    text.replacen(from, to, 1)
}

/// Replaces the whole word `from` by `to`.
fn rename(text: &str, from: &str, to: &str) -> String {
    let mut out = String::new();
    let bytes = text.as_bytes();
    let word = |c: u8| c.is_ascii_alphanumeric() || c == b'_';
    let mut k = 0;
    while k < text.len() {
        if text[k..].starts_with(from)
            && (k == 0 || !word(bytes[k - 1]))
            && bytes.get(k + from.len()).is_none_or(|c| !word(*c))
        {
            out.push_str(to);
            k += from.len();
        } else {
            let c = text[k..].chars().next().unwrap();
            out.push(c);
            k += c.len_utf8();
        }
    }
    out
}

fn report(c: &Changed) -> String {
    c.lines
        .iter()
        .map(|(sign, l)| format!("{sign} {}", l.chars().take(200).collect::<String>()))
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn a_comment_changes_nothing() {
    let c = apply(
        "comment",
        &[(MODEL, &|t: &str| {
            replace_once(
                t,
                "param g: m/s^2",
                "# A note added by a reviewer.\nparam g: m/s^2",
            )
        })],
    );
    assert_eq!(c.listing + c.rust + c.json, 0, "{}", report(&c));
    assert!(c.functions.is_empty(), "{:?}", c.functions);
}

#[test]
fn a_coefficient_changes_the_friction_it_enters() {
    let c = apply(
        "coefficient",
        &[(MODEL, &|t: &str| {
            replace_once(t, "then 0.0905 - 0.0716", "then 0.0950 - 0.0716")
        })],
    );
    // The coefficient reads the member's sliding speed, neither the reactions nor
    // the accelerations: the member's motion in the reaction solve computes it once
    // per instant, and the friction reads it by its new name.
    assert_eq!(c.functions, ["friction_i", "motion_i_reactions"]);
    within(&c, 24, 30, 36);
    assert!(
        c.lines.iter().any(|(_, l)| l.contains("0.095")),
        "{}",
        report(&c)
    );
}

#[test]
fn a_mass_factor_changes_what_the_mass_enters() {
    let c = apply(
        "mass",
        &[(MODEL, &|t: &str| {
            replace_once(t, "mass = Mp\n", "mass = 1.03*Mp\n")
        })],
    );
    // The piston's mass enters its mass properties, its force balances (the
    // members' block of pistons, rods and the bore's side forces) and the
    // generalized forces and inertia; no motion, no hydraulics, no global body.
    assert_eq!(
        c.functions,
        [
            "mass_piston",
            "reactions_i_0_rhs",
            "generalized_i",
            "generalized_inertia_i"
        ]
    );
    within(&c, 370, 360, 180);
}

#[test]
fn a_new_load_changes_its_function_and_its_body_block() {
    let c = apply(
        "load",
        &[(MODEL, &|t: &str| {
            let t = replace_once(
                t,
                "output power_film:",
                "load yoke_extra: yoke at rK {\n    force = [0, 200 [N], 0]\n} \"a constant load on the yoke\"\n\noutput power_film:",
            );
            replace_once(
                &t,
                "hose_suction, hose_discharge \"",
                "hose_suction, hose_discharge, yoke_extra \"",
            )
        })],
    );
    // At the yoke's axis it does no virtual work: only the yoke's block changes.
    assert_eq!(c.functions, ["load_yoke_extra", "reactions_global_16_rhs"]);
    within(&c, 115, 135, 30);
    // The new terms stand on lines of their own.
    let new_terms: Vec<&String> = c
        .lines
        .iter()
        .filter(|(sign, l)| *sign == '+' && l.contains("200"))
        .map(|(_, l)| l)
        .collect();
    assert!(!new_terms.is_empty(), "{}", report(&c));
    assert!(
        new_terms.iter().all(|l| l.len() < 120),
        "{}",
        new_terms
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    );
}

#[test]
fn a_rename_changes_the_lines_with_the_name() {
    let c = apply(
        "rename",
        &[
            (MODEL, &|t: &str| rename(t, "Ry", "R_yoke")),
            (PARAMS, &|t: &str| rename(t, "Ry", "R_yoke")),
        ],
    );
    let strays: Vec<&String> = c
        .lines
        .iter()
        .map(|(_, l)| l)
        .filter(|l| !l.contains("Ry") && !l.contains("R_yoke"))
        .collect();
    assert!(
        strays.is_empty(),
        "{} changed lines hold neither name:\n{}",
        strays.len(),
        strays
            .iter()
            .map(|s| s.as_str())
            .collect::<Vec<_>>()
            .join("\n")
    );
    // Each changed line is the same line with the other name: nothing moved.
    let removed = c.lines.iter().filter(|(sign, _)| *sign == '-').count();
    let added = c.lines.iter().filter(|(sign, _)| *sign == '+').count();
    assert_eq!(removed, added, "{}", report(&c));
    // model.json names a symbol once, at its node, and the stage fields named
    // for what they compute from it: every changed line of it is one of those, and
    // the node's line is one line.
    let json: Vec<&String> = c
        .lines
        .iter()
        .map(|(_, l)| l)
        .filter(|l| l.starts_with("generated/model.json"))
        .collect();
    let node = |l: &str| l.contains(r#""sym",{"kind":"param","name":"#);
    let field = |l: &str| l.contains(r#"{"name":""#) && l.contains(r#"","nodes":["#);
    assert!(json.iter().all(|l| node(l) || field(l)), "{}", report(&c));
    assert_eq!(json.iter().filter(|l| node(l)).count(), 2, "{}", report(&c));
}

#[test]
fn a_body_s_point_changes_its_own_motion_and_not_its_member_s_frame() {
    let c = apply(
        "cg",
        &[(MODEL, &|t: &str| {
            replace_once(t, "cg = rB + rCR*u_rod", "cg = rB + 1.01*rCR*u_rod")
        })],
    );
    // The rod's centre of gravity is its own among its member's bodies and joints:
    // the frame's member stage, which holds only what two or more of them share,
    // stays as it is, and so does every other body's motion. The reaction solve and
    // the generalized forces read the rod's acceleration. (The reaction solve's
    // motion holds each inertial term's part at rest and its coefficient of each
    // acceleration, apart since the stages' affine forms: 858 → 880 lines of Rust
    // and 530 → 558 of model.json, the same functions.)
    assert_eq!(
        c.functions,
        [
            "body_conrod",
            "reactions_i_0_coefficients",
            "reactions_i_0_rhs",
            "generalized_i",
            "generalized_inertia_i",
            "generalized_slots_i",
            "motion_i_reactions",
            "member_i_reactions",
            "member_i_dynamics"
        ]
    );
    within(&c, 650, 880, 570);
}

#[test]
fn a_load_s_force_changes_its_own_function_and_not_its_member_s_frame() {
    let c = apply(
        "jet",
        &[(MODEL, &|t: &str| {
            replace_once(
                t,
                "force = -rho*Q_port^2/max(A_port, 1 [mm^2])*Dp.e3",
                "force = -1.01*rho*Q_port^2/max(A_port, 1 [mm^2])*Dp.e3",
            )
        })],
    );
    // The jet's force reads the hydraulics; its point and direction are what the
    // member's other entities share in the frame, which stays as it is. The oil's
    // reaction blocks and the generalized forces carry the jet's force.
    assert_eq!(
        c.functions,
        [
            "load_jet",
            "reactions_i_2_rhs",
            "reactions_i_3_rhs",
            "reactions_i_4_rhs",
            "generalized_i"
        ]
    );
    within(&c, 70, 75, 75);
}
