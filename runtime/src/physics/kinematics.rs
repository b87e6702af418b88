//! Sampling the driven coordinates and evaluating every body and output of the
//! generated model along the way.

use crate::error::{Error, NonFinite};
use crate::limits::{MAX_MEMORY, MAX_SAMPLES};
use crate::model::drive::Drives;
use crate::model::params::{describe, members};
use generated::{BODIES, BodyMotion, Coords, FAMILIES, OUTPUTS, OutputValue, Params};

/// The sample times and the coordinates at each.
pub struct Trajectory {
    /// The sample times, `k/rate` from t = 0, s.
    pub time: Vec<f64>,
    /// The driven coordinates at each sample.
    pub coords: Vec<Coords>,
}

/// One sample at every `t = k/rate` for `k = 0 … rate·duration`. The shaft angle
/// starts at 0 (piston 1 at TDC) and integrates the speed.
pub fn trajectory(drives: &Drives, duration: f64, rate: f64) -> Result<Trajectory, Error> {
    if !(duration.is_finite() && duration >= 0.0) {
        return Err(Error::Setting {
            message: format!("--duration must be a non-negative number of seconds, not {duration}"),
        });
    }
    if !(rate.is_finite() && rate > 0.0) {
        return Err(Error::Setting {
            message: format!("--rate must be a positive number of samples per second, not {rate}"),
        });
    }
    let n = (duration * rate + 1e-9).floor();
    if n + 1.0 > MAX_SAMPLES as f64 {
        return Err(Error::Setting {
            message: format!(
                "{duration} s at {rate} samples per second is {:.0} samples; a study may record at most {MAX_SAMPLES}: lower --rate or --duration",
                n + 1.0
            ),
        });
    }
    let n = n as usize;
    let mut time = Vec::with_capacity(n + 1);
    let mut coords = Vec::with_capacity(n + 1);
    let mut phi = 0.0;
    for k in 0..=n {
        let t = k as f64 / rate;
        if k > 0 {
            phi += drives.speed.integral(time[k - 1], t);
        }
        let w = drives.speed.at(t);
        let th = drives.yoke.at(t);
        time.push(t);
        coords.push(Coords {
            phi: [phi, w.v, w.d1],
            theta: [th.v, th.d1, th.d2],
        });
    }
    Ok(Trajectory { time, coords })
}

/// A body instance: a body, or one member of a family of bodies.
#[derive(Clone, Debug)]
pub struct Instance {
    /// `main_shaft`, `piston_3`.
    pub name: String,
    /// Index into [`BODIES`] or [`OUTPUTS`].
    pub entity: usize,
    /// The member index; 0 outside a family.
    pub index: usize,
    /// The family, an index into [`FAMILIES`], if any.
    pub family: Option<usize>,
}

fn instances(
    p: &Params,
    entities: impl Iterator<Item = (usize, &'static str, Option<usize>)>,
) -> Result<Vec<Instance>, Error> {
    let mut out = Vec::new();
    for (k, name, family) in entities {
        match family {
            None => out.push(Instance {
                name: name.to_string(),
                entity: k,
                index: 0,
                family: None,
            }),
            Some(f) => {
                for i in members(p, f)? {
                    out.push(Instance {
                        name: format!("{name}_{i}"),
                        entity: k,
                        index: i,
                        family: Some(f),
                    });
                }
            }
        }
    }
    Ok(out)
}

/// Every body instance, in the order of [`BODIES`].
pub fn body_instances(p: &Params) -> Result<Vec<Instance>, Error> {
    instances(
        p,
        BODIES
            .iter()
            .enumerate()
            .map(|(k, b)| (k, b.name, b.family)),
    )
}

/// Every kinematic output instance, in the order of [`OUTPUTS`]; the outputs that
/// read the hydraulics belong to `simulate`.
pub fn output_instances(p: &Params) -> Result<Vec<Instance>, Error> {
    instances(
        p,
        OUTPUTS
            .iter()
            .enumerate()
            .filter(|(_, o)| !o.dynamic)
            .map(|(k, o)| (k, o.name, o.family)),
    )
}

/// The motion of every body instance and the value of every output instance at
/// every sample.
pub struct Record {
    /// The sample times, s.
    pub time: Vec<f64>,
    /// The driven coordinates at each sample.
    pub coords: Vec<Coords>,
    /// Every body instance, in the order of [`BODIES`].
    pub bodies: Vec<Instance>,
    /// `motion[sample][body instance]`
    pub motion: Vec<Vec<BodyMotion>>,
    /// Every kinematic output instance, in the order of [`OUTPUTS`].
    pub outputs: Vec<Instance>,
    /// `values[sample][output instance]`
    pub values: Vec<Vec<OutputValue>>,
}

fn finite(v: &OutputValue) -> bool {
    match v {
        OutputValue::Scalar(x) => x.is_finite(),
        OutputValue::Vector(x) => x.iter().all(|c| c.is_finite()),
        OutputValue::Matrix(m) => m.iter().flatten().all(|c| c.is_finite()),
    }
}

fn motion_finite(m: &BodyMotion) -> bool {
    let vs = [m.omega, m.alpha, m.r_cg, m.v_cg, m.a_cg];
    vs.iter().flatten().all(|c| c.is_finite()) && m.rotation.iter().flatten().all(|c| c.is_finite())
}

/// The motion of every body instance and the value of every kinematic output instance
/// at each sample of `traj`.
///
/// # Errors
/// A family's bounds that are not whole numbers in order, or a motion or value that is
/// not finite, with the time and the state.
pub fn evaluate(p: &Params, traj: &Trajectory) -> Result<Record, Error> {
    let bodies = body_instances(p)?;
    let outputs = output_instances(p)?;
    let per_sample = bodies.len() * std::mem::size_of::<BodyMotion>()
        + outputs.len() * std::mem::size_of::<OutputValue>()
        + std::mem::size_of::<Coords>()
        + 96;
    let bytes = (traj.time.len() * per_sample) as u64;
    if bytes > MAX_MEMORY {
        return Err(Error::Setting {
            message: format!(
                "{} samples of {} bodies' motion take about {:.1} GiB; a study may take at most {} GiB: lower --rate or --duration",
                traj.time.len(),
                bodies.len(),
                crate::limits::gib(bytes),
                MAX_MEMORY >> 30
            ),
        });
    }
    let mut motion = Vec::with_capacity(traj.time.len());
    let mut values = Vec::with_capacity(traj.time.len());
    // Each member's frame, computed once per sample for all of its bodies (with the
    // member's reaction motion, which it reads, from the coordinates alone), and each
    // family's preludes once per sample for all of its members.
    let mut frames: Vec<(Option<usize>, usize, generated::Frame)> = Vec::new();
    for (t, q) in traj.time.iter().zip(&traj.coords) {
        frames.clear();
        let mut row = Vec::with_capacity(bodies.len());
        for b in &bodies {
            let info = &BODIES[b.entity];
            let k = match frames
                .iter()
                .position(|(f, i, _)| *f == b.family && *i == b.index)
            {
                Some(k) => k,
                None => {
                    let first = frames.iter().find(|(g, _, _)| *g == b.family);
                    let frame = match (first, b.family) {
                        (Some((_, _, first)), Some(f)) => first.for_member(p, q, f, b.index),
                        _ => generated::Frame::of(p, q, b.family, b.index),
                    };
                    frames.push((b.family, b.index, frame));
                    frames.len() - 1
                }
            };
            let m = (info.motion)(p, q, &frames[k].2.vars(), b.index);
            if !motion_finite(&m) {
                return Err(non_finite(
                    &format!("the motion of body `{}`", b.name),
                    info.source,
                    *t,
                    q,
                    b,
                ));
            }
            row.push(m);
        }
        motion.push(row);
        let mut row = Vec::with_capacity(outputs.len());
        for o in &outputs {
            let info = &OUTPUTS[o.entity];
            let v = (info.eval)(p, q, &generated::Vars::EMPTY, o.index);
            if !finite(&v) {
                return Err(non_finite(
                    &format!("output `{}`", o.name),
                    info.source,
                    *t,
                    q,
                    o,
                ));
            }
            row.push(v);
        }
        values.push(row);
    }
    Ok(Record {
        time: traj.time.clone(),
        coords: traj.coords.clone(),
        bodies,
        motion,
        outputs,
        values,
    })
}

fn non_finite(entity: &str, source: &str, t: f64, q: &Coords, inst: &Instance) -> Error {
    Error::NonFinite(Box::new(NonFinite {
        entity: entity.to_string(),
        source_location: source.to_string(),
        time: t,
        state: describe(q, inst.family.map(|f| (FAMILIES[f].index, inst.index))),
    }))
}
