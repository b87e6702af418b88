//! The parameter set as `bentaxis params` prints it, and parameter files it refuses.

use super::*;

#[test]
fn params_prints_si_with_the_seed_names() {
    let v = json(&ok(&["params"]));
    assert_eq!(v["R"]["value"], 0.039);
    assert_eq!(v["R"]["unit"], "m");
    assert_eq!(v["rp"]["value"], 0.009);
    assert_eq!(v["theta_max"]["value"], 45f64.to_radians());
    assert_eq!(v["Ac"]["derived"], true);
    for name in [
        "R", "r", "Ry", "Lis", "LCR", "rp", "L3", "L4", "Mp", "Ims33", "rOSz",
    ] {
        assert!(v.get(name).is_some(), "`{name}` is listed");
    }
}

#[test]
fn params_toml_loads_back() {
    let toml = ok(&["params", "--format", "toml"]);
    let path = scratch("roundtrip.toml");
    std::fs::write(&path, toml).unwrap();
    let again = ok(&["params", "--params", path.to_str().unwrap()]);
    assert_eq!(json(&again), json(&ok(&["params"])));
}

#[test]
fn bad_parameter_files_are_refused() {
    let typo = reference_with("Lis = ", "Lsi = ", "typo.toml");
    refused(
        &["params", "--params", typo.to_str().unwrap()],
        &[
            "unknown parameter `Lsi`",
            "did you mean `Lis`?",
            "typo.toml:",
        ],
    );
    let unit = reference_with("R = \"39 mm\"", "R = \"39 kg\"", "unit.toml");
    refused(
        &["params", "--params", unit.to_str().unwrap()],
        &["dimension mismatch: `R` is in m"],
    );
    let negative = reference_with("Mp = \"0.070 kg\"", "Mp = \"-0.070 kg\"", "negative.toml");
    refused(
        &["params", "--params", negative.to_str().unwrap()],
        &["non-physical value: `Mp` must be > 0"],
    );
    let short_rods = reference_with("LCR = \"92 mm\"", "LCR = \"20 mm\"", "short.toml");
    refused(
        &["params", "--params", short_rods.to_str().unwrap()],
        &[
            "infeasible geometry",
            "requirement `rod_reach`",
            "change `LCR`",
            "declared in model-dsl/models/pump.bax: `family i / requirement rod_reach`",
        ],
    );
    let tilted = reference_with("LCR = \"92 mm\"", "LCR = \"60 mm\"", "tilted.toml");
    refused(
        &["params", "--params", tilted.to_str().unwrap()],
        &[
            "requirement `rod_angle`",
            "change `LCR` or `Lis`",
            "theta = 45.00 deg",
        ],
    );
    let collide = reference_with("r_im = \"16 mm\"", "r_im = \"30 mm\"", "collide.toml");
    refused(
        &["params", "--params", collide.to_str().unwrap()],
        &["requirement `cv_clearance`", "change `R`", "theta = "],
    );
    let half = reference_with("N = 9", "N = 8.5", "half.toml");
    refused(
        &["params", "--params", half.to_str().unwrap()],
        &["`N`", "whole numbers"],
    );
    refused(
        &["params", "--params", "/nonexistent/pump.toml"],
        &["/nonexistent/pump.toml"],
    );
    let broken = scratch("broken.toml");
    std::fs::write(&broken, "R = \"39 mm\nr = 1").unwrap();
    refused(
        &["params", "--params", broken.to_str().unwrap()],
        &["not valid TOML", "broken.toml:1:"],
    );
}
