//! The reaction solve at one sample: every member's blocks and the global ones, at
//! 1500 rpm and 30°, with friction (cold and warm-started fixed point) and without.
//! Baseline on the same machine: one right-hand side of the hydraulics (what the
//! integrator calls thousands of times a second). The last case is everything
//! `simulate` does per sample: outputs, reactions, balance check, friction power.

use bentaxis::model::drive::Drives;
use bentaxis::model::params::reference;
use bentaxis::physics::hydraulics::{Externs, System};

fn main() {
    divan::main();
}

const T: f64 = 0.0123;

fn with_system(f: impl FnOnce(&System, &[f64])) {
    let p = reference();
    let drives = Drives::parse("1500", "30").expect("constant drives");
    let sys = System::new(&p, &drives.speed, &drives.yoke, Externs::for_model(&p))
        .expect("the reference pump has hydraulics");
    let x = sys.initial();
    f(&sys, &x);
}

/// Friction on, the fixed point started from no friction.
#[divan::bench]
fn reaction_solve(bencher: divan::Bencher) {
    with_system(|sys, x| {
        let (at, sums) = sys.instant(T, x).unwrap();
        let s = sys.snapshot(&at, x, &sums).expect("a snapshot");
        bencher.bench_local(|| s.solve().expect("solves"));
    });
}

/// Friction off: one pass of the blocks, the seed's simplification.
#[divan::bench]
fn reaction_solve_without_friction(bencher: divan::Bencher) {
    with_system(|sys, x| {
        let (at, sums) = sys.instant(T, x).unwrap();
        let mut s = sys.snapshot(&at, x, &sums).expect("a snapshot");
        s.friction = false;
        bencher.bench_local(|| s.solve().expect("solves"));
    });
}

/// The fixed point started from the solution 0.1 ms earlier, as `simulate` does.
#[divan::bench]
fn reaction_solve_warm_started(bencher: divan::Bencher) {
    with_system(|sys, x| {
        let (at0, sums0) = sys.instant(T - 1e-4, x).unwrap();
        let before = sys
            .snapshot(&at0, x, &sums0)
            .expect("a snapshot")
            .solve()
            .expect("solves");
        let (at, sums) = sys.instant(T, x).unwrap();
        let s = sys.snapshot(&at, x, &sums).expect("a snapshot");
        bencher.bench_local(|| s.solve_from(Some(&before)).expect("solves"));
    });
}

#[divan::bench]
fn hydraulic_rhs(bencher: divan::Bencher) {
    with_system(|sys, x| {
        let mut dx = vec![0.0; x.len()];
        bencher.bench_local(|| sys.rhs(divan::black_box(T), x, &mut dx));
    });
}

#[divan::bench]
fn every_output_with_reactions_and_balance(bencher: divan::Bencher) {
    with_system(|sys, x| {
        bencher.bench_local(|| sys.outputs(divan::black_box(T), x).expect("evaluates"));
    });
}

#[divan::bench]
fn hydraulic_jacobian(bencher: divan::Bencher) {
    with_system(|sys, x| {
        bencher.bench_local(|| sys.jacobian(divan::black_box(T), x));
    });
}
