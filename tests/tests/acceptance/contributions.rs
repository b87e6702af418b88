//! Source contributions (issue 5): each source's share of the case forces, from the
//! generated solve with one source's weight at a time, adds up to the whole solve,
//! sample by sample and harmonic by harmonic; the weights' share is the weight of
//! the moving parts.

use bentaxis::analysis::contributions::{Contributions, fraction, phasor};
use bentaxis::analysis::summary::{Analysis, column_harmonics};
use bentaxis::model::drive::Drives;
use bentaxis::physics::hydraulics::Externs;
use bentaxis::run::simulate::{Options, Run, simulate};
use bentaxis_tests::case_channel_names;
use bentaxis_tests::reference;
use generated::{BODIES, SOURCES};

fn run(friction: bool, speed_rpm: &str, yoke_deg: &str) -> Run {
    let p = reference();
    let drives = Drives::parse(speed_rpm, yoke_deg).unwrap();
    let opts = Options {
        friction,
        contributions: true,
        ..Options::default()
    };
    simulate(
        &p,
        &drives,
        0.1,
        10_000.0,
        &opts,
        Externs::for_model(&p),
        &|_| {},
    )
    .unwrap_or_else(|e| panic!("{e}"))
}

fn channel(run: &Run, name: &str) -> usize {
    run.column(&format!(
        "{name}_{}",
        if name == "t_input" {
            "nm"
        } else if name == "p_ram" {
            "pa"
        } else {
            "n"
        }
    ))
    .unwrap_or_else(|| panic!("no column for {name}"))
}

/// The largest gap between the shares' sum and the channel, against the channel's
/// largest value, over every sample and case channel.
fn worst_sample_gap(run: &Run) -> f64 {
    let mut worst = 0.0_f64;
    for (k, name) in case_channel_names().iter().enumerate() {
        let c = channel(run, name);
        let scale = run.values.iter().map(|r| r[c].abs()).fold(1.0, f64::max);
        for (row, shares) in run.values.iter().zip(&run.shares) {
            let sum: f64 = shares.iter().map(|s| s[k]).sum();
            worst = worst.max((sum - row[c]).abs() / scale);
        }
    }
    worst
}

#[test]
fn without_friction_the_shares_add_up_to_every_sample_and_every_harmonic() {
    let run = run(false, "1500", "30");
    assert_eq!(run.shares.len(), run.time.len());
    assert!(run.shares.iter().all(|s| s.len() == SOURCES.len()));
    let gap = worst_sample_gap(&run);
    assert!(gap < 1e-9, "the shares miss the samples by {gap:.3e}");

    let split = Contributions::of(
        &run,
        &Analysis::default(),
        column_harmonics(&run, &Analysis::default()).as_ref(),
    )
    .expect("two revolutions");
    assert_eq!(split.total.len(), case_channel_names().len());
    let mut worst = 0.0_f64;
    for (k, total) in split.total.iter().enumerate() {
        let scale = total
            .iter()
            .map(|h| h.amplitude.abs())
            .fold(1e-300, f64::max);
        for (order, t) in total.iter().enumerate() {
            let (mut re, mut im) = (0.0, 0.0);
            for s in &split.shares[k] {
                let (a, b) = phasor(&s[order]);
                re += a;
                im += b;
            }
            let (tr, ti) = phasor(t);
            worst = worst.max(((re - tr).powi(2) + (im - ti).powi(2)).sqrt() / scale);
        }
    }
    assert!(
        worst < 1e-9,
        "the harmonics' shares miss the total by {worst:.3e}"
    );

    // The split is not trivial: the pressure carries the thrust bearing's mean, and
    // friction (off here) has no share.
    let source = |name: &str| SOURCES.iter().position(|s| s.name == name).unwrap();
    let thrust = case_channel_names()
        .iter()
        .position(|&c| c == "f_thrust_a3")
        .unwrap();
    let pressure = fraction(
        &split.shares[thrust][source("pressure")][0],
        &split.total[thrust][0],
    );
    assert!(
        pressure > 0.9,
        "pressure's share of the thrust mean: {pressure}"
    );
    let f = largest_share(&run, source("friction"));
    assert!(f == 0.0, "friction off has a share of {f:e}");
}

fn largest_share(run: &Run, source: usize) -> f64 {
    run.shares
        .iter()
        .flat_map(|row| row[source].iter().map(|x| x.abs()))
        .fold(0.0, f64::max)
}

/// At constant speed and yoke angle the barrel's inertia and the yoke's exert
/// nothing (each spins about an axis of symmetry, or stands); accelerating both
/// makes every source act, and the shares still add up.
#[test]
fn when_speed_and_yoke_change_every_source_acts() {
    let run = run(false, "1500 + 6000*t", "30 - 50*t");
    let gap = worst_sample_gap(&run);
    assert!(gap < 1e-9, "the shares miss the samples by {gap:.3e}");
    for (s, info) in SOURCES.iter().enumerate() {
        let largest = largest_share(&run, s);
        if info.name == "friction" {
            assert_eq!(largest, 0.0, "friction is off");
        } else {
            assert!(
                largest > 1e-6,
                "`{}` has no share of any case force",
                info.name
            );
        }
    }
}

#[test]
fn the_weights_share_of_the_case_forces_is_the_weight_of_the_moving_parts() {
    let run = run(false, "1500", "30");
    let p = reference();
    let w = SOURCES.iter().position(|s| s.name == "weight").unwrap();
    let sum_of = |names: &[&str], s: &[Vec<f64>]| -> f64 {
        names
            .iter()
            .map(|n| s[w][case_channel_names().iter().position(|c| c == n).unwrap()])
            .sum()
    };
    for (q, shares) in run.coords.iter().zip(&run.shares) {
        let mut weight = 0.0;
        for b in &BODIES {
            let members = match b.family {
                Some(f) => bentaxis::model::params::members(&p, f).unwrap(),
                None => 0..=0,
            };
            for i in members {
                weight += (b.mass)(&p, q, i).weight[1];
            }
        }
        let a1 = sum_of(&["f_ball_a1", "f_thrust_a1", "f_yoke_suction_a1"], shares);
        let a2 = sum_of(
            &[
                "f_ball_a2",
                "f_thrust_a2",
                "f_yoke_suction_a2",
                "f_yoke_discharge_a2",
                "f_ram_a2",
            ],
            shares,
        );
        let a3 = sum_of(
            &[
                "f_thrust_a3",
                "f_yoke_suction_a3",
                "f_yoke_discharge_a3",
                "f_ram_a3",
            ],
            shares,
        );
        assert!(
            (a2 - weight).abs() < 1e-9 * weight,
            "the case carries {a2} N along a2, the parts weigh {weight} N"
        );
        assert!(
            a1.abs() < 1e-9 * weight && a3.abs() < 1e-9 * weight,
            "a1 {a1}, a3 {a3}"
        );
    }
}

#[test]
fn with_friction_the_shares_still_add_up_and_friction_has_one() {
    let run = run(true, "1500", "30");
    let gap = worst_sample_gap(&run);
    assert!(gap < 1e-9, "the shares miss the samples by {gap:.3e}");
    let fr = SOURCES.iter().position(|s| s.name == "friction").unwrap();
    let torque = case_channel_names()
        .iter()
        .position(|&c| c == "t_input")
        .unwrap();
    let mean = run.shares.iter().map(|s| s[fr][torque]).sum::<f64>() / run.shares.len() as f64;
    assert!(
        mean > 1.0,
        "friction's share of the input torque: {mean} N·m"
    );
}

/// A member's solve and sums with one source's weight alone are zero for every
/// source the family does not list (`FamilyReactions::sources`), which is what lets
/// the shares skip them; every source it lists moves some reaction or sum. At random
/// coordinates, pressures, port areas and friction slots, members with their own
/// parameters.
#[test]
fn a_family_s_blocks_hold_only_the_sources_it_lists() {
    use bentaxis_tests::{Hydraulics, Rng, member_stages, preludes, random_coords};
    use generated::{FAMILY_REACTIONS, N_SOURCES, Vars};
    let p = reference();
    let mut rng = Rng::new(17);
    for fr in &FAMILY_REACTIONS {
        let mut moved = [false; N_SOURCES];
        for _ in 0..4 {
            let q = random_coords(&mut rng);
            let h = Hydraulics::random(&mut rng);
            let pre = preludes(&p, &q, &h.global, &[]);
            for (k, i) in (1..=9).enumerate() {
                let v = pre.vars(Vars {
                    own: &h.own[k],
                    global: &h.global,
                    ext_own: &h.ext_own[k],
                    ..Vars::EMPTY
                });
                let stages = member_stages(&p, &q, &v, fr.family, i);
                let n = fr.reactions.len();
                for s in 0..N_SOURCES {
                    let mut weights = [0.0; N_SOURCES];
                    weights[s] = 1.0;
                    // The friction slots that follow the reactions, nonzero: only the
                    // friction source's weight may carry them.
                    let mut lam: Vec<f64> = (0..n + fr.n_friction)
                        .map(|c| if c < n { 0.0 } else { rng.between(-50.0, 50.0) })
                        .collect();
                    let v = stages.vars(Vars {
                        sources: &weights,
                        ..v
                    });
                    (fr.solve)(&p, &q, &v, i, &mut lam).unwrap();
                    let mut sums = vec![0.0; fr.first_sum + fr.n_sums];
                    (fr.sums)(&p, &q, &Vars { lam_own: &lam, ..v }, i, &mut sums);
                    let nonzero = lam[..n].iter().chain(&sums).any(|&x| x != 0.0);
                    assert!(
                        !nonzero || fr.sources.contains(&s),
                        "source {} moves member {i}, and its family does not list it",
                        SOURCES[s].name
                    );
                    moved[s] |= nonzero;
                }
            }
        }
        for &s in fr.sources {
            assert!(
                moved[s],
                "source {} listed and never moves a member",
                SOURCES[s].name
            );
        }
    }
}
