//! The scenario corpus: every file under `scenarios/pass` states a whole study, and
//! the study written back as a scenario ([`Study::to_toml`]) reads as the same study;
//! every file under `scenarios/fail` fails with exactly the diagnostics in the
//! `.stderr` file beside it. `BLESS=1 cargo test -p bentaxis-tests --test acceptance scenarios::`
//! rewrites the `.stderr` files. The scenarios shipped in `runtime/scenarios` are
//! checked the same way.

use bentaxis::study::scenario::{Settings, Study};
use bentaxis_tests::{check_expected, root};
use model_dsl::Source;
use std::path::Path;

fn read(rel: &str) -> Result<Study, String> {
    let path = root().join(rel);
    let text = std::fs::read_to_string(&path).unwrap();
    let dir = path.parent().unwrap();
    Settings::parse(&Source::new(rel, text), dir)
        .and_then(Settings::study)
        .map_err(|e| e.to_string())
}

/// The study with what only says where a setting was written, and the path's
/// spelling, taken out.
fn comparable(mut s: Study) -> Study {
    s.speed_rpm.at = None;
    s.yoke_deg.at = None;
    if let Some(t) = &mut s.torque_nm {
        t.at = None;
    }
    s.params = s.params.map(|p| std::fs::canonicalize(&p).unwrap_or(p));
    s
}

fn round_trip(rel: &str) {
    let study = read(rel).unwrap_or_else(|e| panic!("{rel} should read:\n{e}"));
    let printed = study.to_toml("simulate");
    let again = Settings::parse(
        &Source::new("printed.toml", printed.clone()),
        Path::new("/"),
    )
    .and_then(Settings::study)
    .unwrap_or_else(|e| panic!("{rel}, printed, should read:\n{e}\n{printed}"));
    assert_eq!(
        comparable(study),
        comparable(again),
        "{rel}: read → print → read changes the study:\n{printed}"
    );
}

fn check_pass(name: &str) {
    round_trip(&format!("tests/scenarios/pass/{name}"));
}

fn check_fail(name: &str) {
    let rel = format!("tests/scenarios/fail/{name}");
    let rendered = match read(&rel) {
        Ok(_) => panic!("{name} should fail"),
        Err(e) => e,
    };
    check_expected(
        name,
        &rendered,
        &root().join(rel.replace(".toml", ".stderr")),
    );
}

include!(concat!(env!("OUT_DIR"), "/scenario_tests.rs"));

#[test]
fn shipped_scenarios_read_and_round_trip() {
    let dir = root().join("runtime/scenarios");
    let mut names: Vec<String> = std::fs::read_dir(&dir)
        .unwrap()
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().to_string())
        .filter(|n| n.ends_with(".toml"))
        .collect();
    names.sort();
    assert!(!names.is_empty(), "runtime/scenarios ships no scenario");
    for name in names {
        round_trip(&format!("runtime/scenarios/{name}"));
    }
}

#[test]
fn a_flag_overrides_the_file_and_overrides_stack() {
    let file = Settings::parse(
        &Source::new(
            "s.toml",
            "[drive]\nspeed_rpm = 1500\nyoke_deg = 30\n[sampling]\nduration = 0.1\nrate = 1e4\n\
             [pump.overrides]\nR = \"40 mm\"\n[pump.overrides.member.3]\nMp = \"0.3 kg\"\n",
        ),
        Path::new("."),
    )
    .unwrap();
    let flags = Settings {
        duration: Some(0.05),
        friction: Some(false),
        overrides: bentaxis::model::params::Overrides {
            values: vec![(file.overrides.values[0].0, 0.041)],
            members: vec![],
        },
        ..Settings::default()
    };
    let study = flags.or(file).study().unwrap();
    assert_eq!(study.duration, 0.05);
    assert_eq!(study.rate, 1e4);
    assert!(!study.options.friction);
    let p = study.pump().unwrap();
    assert_eq!(p.R, 0.041, "the later override wins");
    assert_eq!(p.member_i(3).Mp, 0.3, "a member's own value");
    assert_eq!(p.member_i(4).Mp, p.Mp);
    // The study as written repeats it, the member's own value with it.
    let again = Settings::parse(
        &Source::new("again.toml", study.to_toml("simulate")),
        Path::new("."),
    )
    .unwrap()
    .study()
    .unwrap()
    .pump()
    .unwrap();
    assert_eq!(again, p);
}

#[test]
fn a_study_without_drives_names_the_flag_and_the_key() {
    let e = Settings::default().study().unwrap_err().to_string();
    assert!(
        e.contains("--speed-rpm") && e.contains("drive.speed_rpm"),
        "{e}"
    );
}

#[test]
fn a_list_is_refused_by_one_operating_point_with_its_line() {
    let study = read("tests/scenarios/pass/sweep_lists.toml").unwrap();
    let e = study.drives().err().expect("lists are a sweep").to_string();
    assert!(
        e.contains("`drive.speed_rpm` at tests/scenarios/pass/sweep_lists.toml:3"),
        "{e}"
    );
    assert_eq!(study.points().unwrap().len(), 15);
    let one = read("tests/scenarios/pass/every_key.toml").unwrap();
    let e = one
        .points()
        .expect_err("expressions are not a sweep")
        .to_string();
    assert!(
        e.contains("every_key.toml:5") && e.contains("1500 + 500*t"),
        "{e}"
    );
}
