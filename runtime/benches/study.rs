//! The figures as whole studies, what `bentaxis simulate` and `bentaxis
//! sweep` do from their flags to their files: the 1 s design point (1500 rpm, 30°,
//! 10 kHz) with the defaults (friction, contributions and plots on) and with all
//! three off, a sweep of 40 points (5 speeds × 8 yoke angles, 0.2 s each, defaults)
//! and the braking event, its first 0.4 s and whole. Each writes into a scratch
//! directory.

use bentaxis::study::scenario::{Given, Setting, Settings, Study};
use std::path::PathBuf;

fn main() {
    divan::main();
}

fn scratch(name: &str) -> PathBuf {
    std::env::temp_dir().join(format!("bentaxis-bench-{name}-{}", std::process::id()))
}

fn flag(setting: Setting) -> Option<Given> {
    Some(Given { setting, at: None })
}

fn design_point(lean: bool) -> Study {
    let off = lean.then_some(false);
    Settings {
        speed_rpm: flag(Setting::Expr("1500".into())),
        yoke_deg: flag(Setting::Expr("30".into())),
        duration: Some(1.0),
        rate: Some(10_000.0),
        friction: off,
        contributions: off,
        plots: off,
        ..Settings::default()
    }
    .study()
    .expect("the design point is a study")
}

/// `bentaxis simulate --speed-rpm 1500 --yoke-deg 30 --duration 1 --rate 10000`.
#[divan::bench(sample_count = 5, sample_size = 1)]
fn design_point_one_second_defaults() {
    let out = scratch("defaults");
    bentaxis::study::simulate(&design_point(false), &out, &|_| {}).expect("runs");
    std::fs::remove_dir_all(&out).expect("scratch removed");
}

/// The same with `--friction off --contributions off --plots off`.
#[divan::bench(sample_count = 5, sample_size = 1)]
fn design_point_one_second_lean() {
    let out = scratch("lean");
    bentaxis::study::simulate(&design_point(true), &out, &|_| {}).expect("runs");
    std::fs::remove_dir_all(&out).expect("scratch removed");
}

/// `bentaxis sweep --speed-rpm 1000,1500,2000,2500,3000 --yoke-deg 5,10,…,40
/// --duration 0.2`, defaults otherwise.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn sweep_of_forty_points() {
    let study = Settings {
        speed_rpm: flag(Setting::List(vec![1000.0, 1500.0, 2000.0, 2500.0, 3000.0])),
        yoke_deg: flag(Setting::List((1..=8).map(|k| 5.0 * k as f64).collect())),
        duration: Some(0.2),
        rate: Some(10_000.0),
        ..Settings::default()
    }
    .study()
    .expect("the grid is a study");
    let out = scratch("sweep");
    bentaxis::study::sweep(&study, &out, &|| {}).expect("runs");
    std::fs::remove_dir_all(&out).expect("scratch removed");
}

fn scenario(path: PathBuf) {
    let study = Settings::load(&path)
        .and_then(Settings::study)
        .expect("the scenario reads");
    let out = scratch("braking");
    bentaxis::study::simulate(&study, &out, &|_| {}).expect("runs");
    std::fs::remove_dir_all(&out).expect("scratch removed");
}

/// The braking event's first 0.4 s, as the reference run records it:
/// `bentaxis simulate --scenario tests/reference/braking_event.toml`.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn braking_event_first_0_4_s() {
    scenario(
        PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../tests/reference/braking_event.toml"),
    );
}

/// The whole braking event, 5 s:
/// `bentaxis simulate --scenario runtime/scenarios/braking_event.toml`.
#[divan::bench(sample_count = 3, sample_size = 1)]
fn braking_event_whole() {
    scenario(PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("scenarios/braking_event.toml"));
}
