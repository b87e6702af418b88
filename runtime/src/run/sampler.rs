//! A run's samples, taken on the other cores while the integrator steps on.
//!
//! A sample's outputs (its reaction solve, the sources' shares, the balance checks)
//! cost as much as the steps between two samples or more, and nothing of them feeds
//! back into the integration: the integrator hands the samples' times and states, in
//! batches over a bounded queue, to samplers on their own threads, each with a
//! [`System`] of the same run. The record does not depend on how many samplers there
//! are or which took which batch; a sample that fails stops the integrator soon
//! after and is the run's error.

use crate::error::{Error, LeftRange, NonFinite};
use crate::physics::dynamics::Coordinate;
use crate::physics::hydraulics::{Externs, System};
use crate::run::simulate::{Column, describe_state, scalar};
use generated::{Coords, OUTPUTS, Params};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Arc, Mutex, mpsc};

/// Samples in a batch: enough that handing one over costs nothing beside its
/// reaction solves, few enough that a 1 s run at 10 kHz has work for every core.
const BATCH: usize = 250;

/// Batches the integrator may run ahead of the samplers: enough to ride out the
/// steps' uneven pace, few enough that a failed sample stops the run soon.
const QUEUE: usize = 4;

/// The most sampler threads a run starts.
const MAX_SAMPLERS: usize = 8;

/// What a run records at each sample, in sample order.
#[derive(Default)]
pub struct Record {
    /// The sample times, s.
    pub time: Vec<f64>,
    /// The coordinates at each sample, with a free coordinate's solved acceleration.
    pub coords: Vec<Coords>,
    /// `values[sample][column]`.
    pub values: Vec<Vec<f64>>,
    /// The state at the first sample.
    pub first_state: Vec<f64>,
    /// The largest relative residual of the moving assembly's balance.
    pub global_balance: f64,
    /// The joints' friction power at each sample, W.
    pub friction_power: Vec<f64>,
    /// The non-driving reactions' power at each sample, W.
    pub constraint_power: Vec<f64>,
    /// The solves the friction's fixed point took at each sample.
    pub friction_iterations: Vec<usize>,
    /// `shares[sample][source][k]`, when the sources' shares are asked for.
    pub shares: Vec<Vec<Vec<f64>>>,
    /// The moving parts' kinetic energy at each sample, J; empty for a run without
    /// free coordinates.
    pub kinetic: Vec<f64>,
    /// The drive lines' force laws' power at each sample, W.
    pub drive_power: Vec<f64>,
    /// The position controllers' power at each sample, W.
    pub control_power: Vec<f64>,
}

/// What every sample reads besides its time and state.
pub struct Plan<'p> {
    /// The outputs whose sources' shares are recorded (empty: none).
    pub share_outputs: &'p [usize],
    /// Each free coordinate with a range, and the range it must stay in.
    pub ranges: &'p [(usize, f64, f64)],
    /// The time series' columns.
    pub columns: &'p [Column],
}

impl Record {
    /// Appends the next batch's record.
    fn extend(&mut self, next: Record) {
        if self.time.is_empty() {
            self.first_state = next.first_state;
        }
        self.time.extend(next.time);
        self.coords.extend(next.coords);
        self.values.extend(next.values);
        self.global_balance = self.global_balance.max(next.global_balance);
        self.friction_power.extend(next.friction_power);
        self.constraint_power.extend(next.constraint_power);
        self.friction_iterations.extend(next.friction_iterations);
        self.shares.extend(next.shares);
        self.kinetic.extend(next.kinetic);
        self.drive_power.extend(next.drive_power);
        self.control_power.extend(next.control_power);
    }

    /// Evaluates and records the sample at `(t, x)`.
    fn take(&mut self, sys: &System, plan: &Plan, t: f64, x: &[f64]) -> Result<(), Error> {
        if self.first_state.is_empty() {
            self.first_state = x.to_vec();
        }
        let o = sys.outputs_with_shares(t, x, plan.share_outputs)?;
        let q_values = o.q.values();
        for &(k, lo, hi) in plan.ranges {
            let v = q_values[k][0];
            if !(lo..=hi).contains(&v) {
                return Err(Error::LeftRange(Box::new(LeftRange {
                    coordinate: generated::COORDS[k].name.to_string(),
                    lo,
                    hi,
                    value: v,
                    time: t,
                    state: describe_state(sys, x),
                })));
            }
        }
        let row: Vec<f64> = o.samples.iter().map(|(_, _, v)| scalar(v)).collect();
        if let Some(bad) = row.iter().position(|v| !v.is_finite()) {
            return Err(Error::NonFinite(Box::new(NonFinite {
                entity: format!("column `{}`", plan.columns[bad].name),
                source_location: OUTPUTS[plan.columns[bad].output].source.to_string(),
                time: t,
                state: describe_state(sys, x),
            })));
        }
        self.global_balance = self.global_balance.max(o.balance);
        self.friction_power.push(o.friction_power);
        self.constraint_power.push(o.constraint_power);
        self.friction_iterations.push(o.iterations);
        self.kinetic.extend(o.kinetic);
        self.drive_power.push(o.drive_power);
        self.control_power.push(o.control_power);
        if !plan.share_outputs.is_empty() {
            self.shares.push(o.shares);
        }
        self.time.push(t);
        self.coords.push(o.q);
        self.values.push(row);
        Ok(())
    }
}

/// The run's own system, built again for each sampler's thread: the same parameters,
/// coordinates, runtime functions and friction, so the same outputs.
#[derive(Clone)]
pub struct Twin<'a> {
    /// The parameters.
    pub p: &'a Params,
    /// The coordinates, as the integrator's system has them.
    pub coordinates: Vec<Coordinate<'a>>,
    /// The runtime functions, shared.
    pub externs: Externs,
    /// Whether the joints' friction acts.
    pub friction: bool,
    /// The tolerance of the free coordinates' accelerations.
    pub tolerance: f64,
}

/// A batch's samples, `(t, x)` each, with the batch's place in the run.
type Batch = (usize, Vec<(f64, Vec<f64>)>);

/// A batch's record, or the error of its first sample that failed.
type Done = (usize, Result<Record, Error>);

/// The samplers a run starts: as many as the cores this process may use.
pub fn cores() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get().min(MAX_SAMPLERS))
}

/// Runs `integrate` with `samplers` samplers on their own threads: `integrate` gets
/// the callback that takes each sample. The samples go in batches of [`BATCH`] to
/// the samplers; each batch starts its friction's fixed point
/// afresh, so that which sampler took which batch changes nothing. The first failed
/// sample's error, if one failed, is the run's (it is the earlier one: the
/// integrator only runs ahead); else the integrator's result is, with the record.
///
/// # Errors
/// A sample that fails, or the integrator's error.
pub fn alongside<T>(
    twin: Twin<'_>,
    plan: &Plan,
    samplers: usize,
    integrate: impl FnOnce(&mut dyn FnMut(f64, &[f64]) -> Result<(), Error>) -> Result<T, Error>,
) -> Result<(T, Record), Error> {
    let failed = AtomicBool::new(false);
    let (tx, rx) = mpsc::sync_channel::<Batch>(QUEUE);
    // Only the samplers hold the queue's end: once every one has stopped (a panic
    // included), a send fails instead of waiting for a sampler that is gone.
    let rx = Arc::new(Mutex::new(rx));
    let (done_tx, done_rx) = mpsc::channel::<Done>();
    std::thread::scope(|scope| {
        for _ in 0..samplers {
            let (twin, rx, done_tx, failed) = (twin.clone(), rx.clone(), done_tx.clone(), &failed);
            scope.spawn(move || {
                let sys = match System::with_coordinates(twin.p, twin.coordinates, twin.externs) {
                    Ok(mut sys) => {
                        sys.friction = twin.friction;
                        sys.tolerance = twin.tolerance;
                        sys
                    }
                    Err(e) => {
                        failed.store(true, Ordering::Relaxed);
                        let _ = done_tx.send((0, Err(e)));
                        return;
                    }
                };
                loop {
                    // The lock is held only to take the next batch.
                    let next = rx.lock().unwrap_or_else(|e| e.into_inner()).recv();
                    let Ok((index, batch)) = next else {
                        return;
                    };
                    sys.forget_reactions();
                    let mut record = Record::default();
                    let result = batch
                        .iter()
                        .try_for_each(|(t, x)| record.take(&sys, plan, *t, x))
                        .map(|()| record);
                    if result.is_err() {
                        failed.store(true, Ordering::Relaxed);
                    }
                    if done_tx.send((index, result)).is_err() {
                        return;
                    }
                }
            });
        }
        drop((done_tx, rx));
        let stopped = || Error::Setting {
            message: "a sample failed".into(),
        };
        let mut batch = Vec::with_capacity(BATCH);
        let mut sent = 0;
        let result = integrate(&mut |t, x| {
            if failed.load(Ordering::Relaxed) {
                return Err(stopped());
            }
            batch.push((t, x.to_vec()));
            if batch.len() == BATCH {
                let full = std::mem::replace(&mut batch, Vec::with_capacity(BATCH));
                // A send fails only when every sampler has stopped.
                tx.send((sent, full)).map_err(|_| stopped())?;
                sent += 1;
            }
            Ok(())
        });
        if !batch.is_empty() && !failed.load(Ordering::Relaxed) {
            let _ = tx.send((sent, std::mem::take(&mut batch)));
        }
        drop(tx);
        let mut parts: Vec<Done> = done_rx.iter().collect();
        parts.sort_by_key(|(index, _)| *index);
        let mut record = Record::default();
        for (_, part) in parts {
            record.extend(part?);
        }
        Ok((result?, record))
    })
}
