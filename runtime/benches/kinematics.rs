//! Time of one evaluation of the whole pump's kinematics: every body (each piston and
//! rod included) and every output, at one state.

use bentaxis::kinematics::{body_instances, output_instances};
use bentaxis::params::reference;
use generated::{BODIES, Coords, OUTPUTS};

fn main() {
    divan::main();
}

fn state() -> Coords {
    Coords {
        phi: [0.7, 157.08, 0.0],
        theta: [30f64.to_radians(), 0.0, 0.0],
    }
}

#[divan::bench]
fn whole_pump(bencher: divan::Bencher) {
    let p = reference();
    let bodies = body_instances(&p).unwrap();
    let outputs = output_instances(&p).unwrap();
    let q = state();
    bencher.bench(|| {
        let q = divan::black_box(&q);
        let mut acc = 0.0;
        for b in &bodies {
            acc += (BODIES[b.entity].motion)(&p, q, b.index).alpha[2];
        }
        for o in &outputs {
            if let generated::OutputValue::Scalar(v) = (OUTPUTS[o.entity].eval)(&p, q, o.index) {
                acc += v;
            }
        }
        acc
    });
}

#[divan::bench(args = ["main_shaft", "cross_1", "cross_2", "barrel", "piston", "conrod"])]
fn one_body(bencher: divan::Bencher, name: &str) {
    let p = reference();
    let info = BODIES.iter().find(|b| b.name == name).unwrap();
    let q = state();
    bencher.bench(|| (info.motion)(&p, divan::black_box(&q), 1));
}
