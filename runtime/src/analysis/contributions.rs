//! Source contributions: each case channel's harmonics split into the shares of the
//! model's sources (`source` declarations: pressure, film, inertia groups, weight,
//! friction).
//!
//! The reaction solve is linear in its terms once the friction is given, and so
//! are the case channels and the harmonics (a DFT, after a linear resampling), so
//! each source's share of a harmonic is the harmonic of its share of the channel,
//! and the shares' complex amplitudes add up to the channel's. With friction off
//! the split is exact. With friction on, the friction of the converged fixed point
//! is held as a given load: the `friction` source is the response to it, and the
//! others are the responses to their own terms with that friction in place (the
//! friction's own dependence on the other terms is not split further).

use crate::analysis::spectrum::{Harmonic, Revolutions};
use crate::analysis::summary::{Analysis, Harmonics};
use crate::analysis::summary_file;
use crate::io::table::{Table, Values};
use crate::run::simulate::Run;
use generated::SOURCES;
use rayon::prelude::*;
use std::collections::BTreeMap;

/// Every case channel's harmonics, in total and per source.
#[derive(Clone, Debug)]
pub struct Contributions {
    /// The whole revolutions the harmonics are taken over: those of the run's totals.
    pub revolutions: Revolutions,
    /// The column of each case channel, in the order of [`generated::CASE_CHANNELS`].
    pub columns: Vec<usize>,
    /// `total[channel][order]`
    pub total: Vec<Vec<Harmonic>>,
    /// `shares[channel][source][order]`, sources in the order of [`SOURCES`].
    pub shares: Vec<Vec<Vec<Harmonic>>>,
}

/// The complex amplitude of a harmonic (order 0: the signed mean).
pub fn phasor(h: &Harmonic) -> (f64, f64) {
    (h.amplitude * h.phase.cos(), h.amplitude * h.phase.sin())
}

/// The part of `total` along its own phase that `share` makes up: the fractions of
/// all sources add up to 1. Zero for a vanishing total.
pub fn fraction(share: &Harmonic, total: &Harmonic) -> f64 {
    let (sr, si) = phasor(share);
    let (tr, ti) = phasor(total);
    let norm = tr * tr + ti * ti;
    if norm > 0.0 {
        (sr * tr + si * ti) / norm
    } else {
        0.0
    }
}

impl Contributions {
    /// The split of a run that recorded its shares (`Options::contributions`), over
    /// the revolutions of its harmonics (`None` for a run shorter than one), which
    /// are the totals; `None` if it recorded none.
    pub fn of(run: &Run, a: &Analysis, harmonics: Option<&Harmonics>) -> Option<Contributions> {
        let (rev, table) = harmonics?;
        if run.shares.len() != run.time.len() || run.shares.is_empty() {
            return None;
        }
        let grid = crate::analysis::summary::angle_grid(run, rev);
        let lines = |x: &[f64]| grid.harmonics(&run.time, x, a.max_order, a.window);
        let columns: Vec<usize> = generated::CASE_CHANNELS
            .iter()
            .filter_map(|id| run.columns.iter().position(|c| c.output == id.0))
            .collect();
        let total = columns.iter().map(|&c| table[c].clone()).collect();
        // Each share's harmonics on any core (a run's split is some hundred of them,
        // each over every sample, and the run waits for them); `collect` keeps the
        // order.
        let shares = (0..columns.len())
            .into_par_iter()
            .map(|k| {
                (0..SOURCES.len())
                    .into_par_iter()
                    .map(|s| lines(&run.shares.iter().map(|r| r[s][k]).collect::<Vec<_>>()))
                    .collect()
            })
            .collect();
        Some(Contributions {
            revolutions: rev.clone(),
            columns,
            total,
            shares,
        })
    }

    /// `contributions`: one row per case channel, shaft order and source, with the
    /// share's own amplitude and phase and its fraction of the total; no rows for a
    /// run too short to split (`split` is `None`).
    pub fn table(split: Option<&Contributions>, run: &Run) -> Table {
        // (case channel, source, this source's line, the total's line)
        let mut rows: Vec<(usize, usize, &Harmonic, &Harmonic)> = Vec::new();
        if let Some(split) = split {
            for (k, &c) in split.columns.iter().enumerate() {
                for (order, total) in split.total[k].iter().enumerate() {
                    for s in 0..SOURCES.len() {
                        rows.push((c, s, &split.shares[k][s][order], total));
                    }
                }
            }
        }
        let float = |f: fn(&Harmonic) -> f64| Values::Float(rows.iter().map(|r| f(r.2)).collect());
        Table::default()
            .with(
                "channel",
                Values::Text(rows.iter().map(|r| run.columns[r.0].name.clone()).collect()),
            )
            .with(
                "order",
                Values::Int(rows.iter().map(|r| r.2.order as i64).collect()),
            )
            .with("frequency_hz", float(|h| h.hz))
            .with(
                "source",
                Values::Text(rows.iter().map(|r| SOURCES[r.1].name.to_string()).collect()),
            )
            .with("amplitude", float(|h| h.amplitude))
            .with("phase_rad", float(|h| h.phase))
            .with(
                "fraction",
                Values::Float(rows.iter().map(|r| fraction(r.2, r.3)).collect()),
            )
    }

    /// For `summary.json`: the method, the sources, and for each case channel its
    /// mean and its five strongest orders, each with every source's amplitude and
    /// fraction (no channels for a run too short to split).
    pub fn json(
        split: Option<&Contributions>,
        run: &Run,
        friction: bool,
    ) -> summary_file::Contributions {
        summary_file::Contributions {
            method: if friction {
                "the friction of the converged fixed point held as a given load: `friction` is the response to it, every other source the response to its own terms"
            } else {
                "exact: the reaction solve is linear in its terms"
            }
            .to_string(),
            sources: SOURCES
                .iter()
                .map(|s| summary_file::SourceDoc {
                    name: s.name.to_string(),
                    doc: s.doc.to_string(),
                })
                .collect(),
            channels: split.map(|s| s.channels(run)).unwrap_or_default(),
        }
    }

    fn channels(&self, run: &Run) -> BTreeMap<String, Vec<summary_file::SplitLine>> {
        let mut channels = BTreeMap::new();
        for (k, &c) in self.columns.iter().enumerate() {
            let mut orders: Vec<usize> = (1..self.total[k].len()).collect();
            orders.sort_by(|&x, &y| {
                self.total[k][y]
                    .amplitude
                    .total_cmp(&self.total[k][x].amplitude)
            });
            orders.truncate(5);
            orders.insert(0, 0);
            let lines = orders
                .iter()
                .map(|&o| {
                    let total = &self.total[k][o];
                    let sources = SOURCES
                        .iter()
                        .enumerate()
                        .map(|(s, info)| {
                            let h = &self.shares[k][s][o];
                            (
                                info.name.to_string(),
                                summary_file::Share {
                                    amplitude: h.amplitude,
                                    fraction: fraction(h, total),
                                },
                            )
                        })
                        .collect();
                    summary_file::SplitLine {
                        order: o,
                        hz: total.hz,
                        amplitude: total.amplitude,
                        sources,
                    }
                })
                .collect();
            channels.insert(run.columns[c].name.clone(), lines);
        }
        channels
    }
}
