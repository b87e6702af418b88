//! The hydraulics benchmark: 1 s of simulated time at 1500 rpm and 30°, with output
//! at 10 kHz. Before divan times the cases, each is run once and its integrator
//! figures (steps, right-hand sides, Jacobians) are printed.

use bentaxis::model::drive::Drives;
use bentaxis::model::params::reference;
use bentaxis::physics::hydraulics::Externs;
use bentaxis::run::simulate::{Method, Options, simulate};
use generated::{N_PARAMS, PARAMS, Params};

fn with_p_lam(p_lam: f64) -> Params {
    let mut values: [f64; N_PARAMS] = reference().values();
    let k = PARAMS
        .iter()
        .position(|p| p.name == "p_lam")
        .expect("the model has p_lam");
    values[k] = p_lam;
    Params::from_values(&values)
}

/// One case: its parameters, integrator and simulated time.
fn case(
    p: &Params,
    method: Method,
    duration: f64,
) -> Result<bentaxis::run::simulate::Stats, String> {
    let drives = Drives::parse("1500", "30").expect("constant drives");
    let opts = Options {
        method,
        ..Options::default()
    };
    let externs = Externs::for_model(p);
    simulate(p, &drives, duration, 10_000.0, &opts, externs, &|_| {})
        .map(|r| r.stats)
        .map_err(|e| e.to_string())
}

fn main() {
    let cases: [(&str, Params, Method, f64); 4] = [
        ("bdf, 1 s", reference(), Method::Bdf, 1.0),
        (
            "bdf, 1 s, p_lam = 10 Pa (nearly off)",
            with_p_lam(10.0),
            Method::Bdf,
            1.0,
        ),
        (
            "bdf, 1 s, p_lam = 0 (off)",
            with_p_lam(0.0),
            Method::Bdf,
            1.0,
        ),
        (
            "tsit45 (explicit), one revolution",
            reference(),
            Method::Tsit45,
            0.04,
        ),
    ];
    eprintln!(
        "{:<40} {:>9} {:>9} {:>9} {:>9}",
        "case", "steps", "rhs", "jacobian", "wall s"
    );
    for (name, p, method, duration) in &cases {
        match case(p, *method, *duration) {
            Ok(s) => eprintln!(
                "{name:<40} {:>9} {:>9} {:>9} {:>9.3}",
                s.steps, s.rhs_evals, s.jacobian_evals, s.wall_time_s
            ),
            Err(e) => eprintln!("{name:<40} fails: {}", e.lines().next().unwrap_or("")),
        }
    }
    divan::main();
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn bdf_one_second() {
    case(&reference(), Method::Bdf, 1.0).expect("the reference case runs");
}

#[divan::bench(sample_count = 5, sample_size = 1)]
fn bdf_one_second_p_lam_10_pa() {
    case(&with_p_lam(10.0), Method::Bdf, 1.0).expect("runs");
}

#[divan::bench(sample_count = 3, sample_size = 1)]
fn tsit45_one_revolution() {
    case(&reference(), Method::Tsit45, 0.04).expect("runs");
}
