//! Time of one body's motion at one state. The whole pump, against a baseline, is
//! `cargo bench -p bentaxis-tests --bench compiled_vs_interpreted`.

use bentaxis::model::params::reference;
use generated::{BODIES, Coords};

fn main() {
    divan::main();
}

fn state() -> Coords {
    Coords {
        phi: [0.7, 157.08, 0.0],
        theta: [30f64.to_radians(), 0.0, 0.0],
    }
}

#[divan::bench(args = ["main_shaft", "cross_1", "cross_2", "barrel", "piston", "conrod"])]
fn one_body(bencher: divan::Bencher, name: &str) {
    let p = reference();
    let info = BODIES.iter().find(|b| b.name == name).unwrap();
    let q = state();
    bencher.bench(|| info.motion_at(&p, divan::black_box(&q), 1));
}
