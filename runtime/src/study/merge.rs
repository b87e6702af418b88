//! `bentaxis merge DIR... --out DIR`: the parts of a sharded sweep (`sweep --shard
//! K/N`, run apart, on a cluster's nodes) joined into the directory the whole sweep
//! would have written: its tables with a row per point in the grid's order,
//! `sweep.json`, `scenario.toml`, the plots and the page, byte for byte the same.

use super::{finish_sweep, prepare};
use crate::Error;
use crate::analysis::spectrum::Harmonic;
use crate::analysis::summary_file::Summary;
use crate::analysis::sweep::{Point, PointResult};
use crate::io::{output, run_dir};
use crate::render::figures;
use crate::study::scenario::{Settings, Study};
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// One part of the sweep, as read back.
struct Part {
    dir: PathBuf,
    k: usize,
    n: usize,
    grid: usize,
    /// `sweep.json`'s entries, each with its index in the grid.
    points: Vec<(usize, serde_json::Value)>,
    /// The tables' files.
    tables: Vec<String>,
}

fn refused(message: String) -> Error {
    Error::Setting { message }
}

fn read(dir: &Path, name: &str) -> Result<String, Error> {
    crate::io::input::read_output(dir, name, "sweep part's file")
}

fn unreadable(dir: &Path, name: &str, detail: String) -> Error {
    Error::Unreadable {
        path: dir.join(name),
        what: "sweep part's file",
        detail,
    }
}

impl Part {
    fn read(dir: &Path) -> Result<(Part, Study), Error> {
        let manifest = run_dir::complete(dir)?;
        if manifest.command != "sweep" {
            return Err(refused(format!(
                "{}: a `{}` run, not a part of a sweep",
                dir.display(),
                manifest.command
            )));
        }
        let sweep: serde_json::Value = serde_json::from_str(&read(dir, "sweep.json")?)
            .map_err(|e| unreadable(dir, "sweep.json", e.to_string()))?;
        let shard = &sweep["shard"];
        let whole = |key: &str| {
            shard[key].as_u64().map(|v| v as usize).ok_or_else(|| {
                refused(format!(
                    "{}: a whole sweep, not one of its parts (`sweep --shard K/N` writes those)",
                    dir.display()
                ))
            })
        };
        let (k, n, grid) = (whole("k")?, whole("n")?, whole("grid")?);
        let mut points = Vec::new();
        for p in sweep["points"].as_array().into_iter().flatten() {
            let index = p["index"]
                .as_u64()
                .ok_or_else(|| unreadable(dir, "sweep.json", "a point without its index".into()))?;
            points.push((index as usize, p.clone()));
        }
        let tables = manifest
            .files
            .iter()
            .map(|f| f.path.clone())
            .filter(|f| !f.contains('/') && f.ends_with(".csv"))
            .collect();
        let study = Settings::load(&dir.join("scenario.toml"))?.study()?;
        Ok((
            Part {
                dir: dir.to_path_buf(),
                k,
                n,
                grid,
                points,
                tables,
            },
            study,
        ))
    }
}

/// Joins the parts in `dirs` into `out`.
///
/// # Errors
/// A directory that is not a complete part of a sweep, parts of different studies,
/// a part missing or given twice, tables in a format other than CSV; and, as the
/// whole sweep would, the operating points that failed.
pub fn merge(dirs: &[PathBuf], out: &Path) -> Result<(), Error> {
    let mut parts = Vec::new();
    let mut study: Option<Study> = None;
    for dir in dirs {
        let (part, mut s) = Part::read(dir)?;
        s.shard = None;
        match &study {
            None => study = Some(s),
            Some(first) if first.to_toml("sweep") != s.to_toml("sweep") => {
                return Err(refused(format!(
                    "{} is a part of another study than {}: their scenario.toml differ",
                    dir.display(),
                    dirs[0].display()
                )));
            }
            Some(_) => {}
        }
        parts.push(part);
    }
    let study =
        study.ok_or_else(|| refused("merge takes the directories of a sweep's parts".into()))?;
    let n = parts[0].n;
    let mut seen = BTreeMap::new();
    for part in &parts {
        if part.n != n || part.grid != parts[0].grid {
            return Err(refused(format!(
                "{} is part {}/{} of a grid of {}, {} part {}/{} of a grid of {}",
                part.dir.display(),
                part.k,
                part.n,
                part.grid,
                parts[0].dir.display(),
                parts[0].k,
                n,
                parts[0].grid
            )));
        }
        if let Some(other) = seen.insert(part.k, &part.dir) {
            return Err(refused(format!(
                "part {}/{n} is given twice: {} and {}",
                part.k,
                other.display(),
                part.dir.display()
            )));
        }
    }
    let missing: Vec<String> = (1..=n)
        .filter(|k| !seen.contains_key(k))
        .map(|k| format!("{k}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(refused(format!(
            "the sweep's parts {} are missing: merge takes all {n}",
            missing.join(", ")
        )));
    }
    let grid = study.points()?;
    // Every point of the grid, once, in its order.
    let mut entries: BTreeMap<usize, (&Part, &serde_json::Value)> = BTreeMap::new();
    for part in &parts {
        for (index, entry) in &part.points {
            let expected = grid.get(*index).ok_or_else(|| {
                unreadable(
                    &part.dir,
                    "sweep.json",
                    format!("point {index} is not in the grid"),
                )
            })?;
            let at = (entry["speed_rpm"].as_f64(), entry["yoke_deg"].as_f64());
            if at != (Some(expected.speed_rpm), Some(expected.yoke_deg)) {
                return Err(unreadable(
                    &part.dir,
                    "sweep.json",
                    format!("point {index} is not the grid's {expected:?}"),
                ));
            }
            entries.insert(*index, (part, entry));
        }
    }
    if entries.len() != grid.len() {
        return Err(refused(format!(
            "the parts hold {} of the grid's {} points",
            entries.len(),
            grid.len()
        )));
    }
    let dir = prepare(out, &study, "sweep")?;
    let staging = dir.staging();
    let tables = join_tables(&parts, &staging)?;
    let failed: Vec<String> = entries
        .values()
        .filter_map(|(_, e)| {
            e["error"]
                .as_str()
                .map(|error| format!("{} rpm, {}°: {error}", e["speed_rpm"], e["yoke_deg"]))
        })
        .collect();
    if study.plots {
        let results = results(&entries, &tables)?;
        if !results.is_empty() {
            figures::write_sweep(&results, &staging.join("plots"))?;
        }
    }
    let listing: Vec<serde_json::Value> = entries.values().map(|(_, e)| (*e).clone()).collect();
    let document = serde_json::json!({"points": listing});
    finish_sweep(dir, &document, study.report, failed, grid.len())
}

/// Each channel's table: the header, then every point's row in the grid's order,
/// as the parts wrote them. Returns the rows' numbers by table and point.
fn join_tables(
    parts: &[Part],
    staging: &Path,
) -> Result<BTreeMap<String, BTreeMap<usize, Vec<f64>>>, Error> {
    let mut out = BTreeMap::new();
    let names = &parts[0].tables;
    for part in parts {
        if &part.tables != names {
            return Err(refused(format!(
                "{} holds other tables than {} (merge joins CSV tables; Parquet parts cannot be merged)",
                part.dir.display(),
                parts[0].dir.display()
            )));
        }
    }
    for name in names {
        let mut header = None;
        let mut rows: BTreeMap<usize, (String, Vec<f64>)> = BTreeMap::new();
        for part in parts {
            let text = read(&part.dir, name)?;
            let mut lines = text.lines();
            let head = lines.next().unwrap_or_default().to_string();
            if header.get_or_insert_with(|| head.clone()) != &head {
                return Err(unreadable(
                    &part.dir,
                    name,
                    "its columns differ from the other parts'".into(),
                ));
            }
            // The part's rows are its points that ran, in the grid's order.
            let ran = part
                .points
                .iter()
                .filter(|(_, e)| e.get("error").is_none())
                .map(|(i, _)| *i);
            for (index, line) in ran.zip(lines) {
                let values = line
                    .split(',')
                    .map(|x| x.parse::<f64>())
                    .collect::<Result<Vec<f64>, _>>()
                    .map_err(|e| unreadable(&part.dir, name, e.to_string()))?;
                rows.insert(index, (line.to_string(), values));
            }
        }
        let mut text = header.unwrap_or_default();
        text.push('\n');
        for (line, _) in rows.values() {
            text.push_str(line);
            text.push('\n');
        }
        output::write_to(Some(&staging.join(name)), |w| w.write_all(text.as_bytes()))?;
        out.insert(
            name.trim_end_matches(".csv").to_string(),
            rows.into_iter().map(|(i, (_, v))| (i, v)).collect(),
        );
    }
    Ok(out)
}

/// What the sweep's plots are drawn from, read back from the tables: each point's
/// amplitudes by channel and order, at its speed and yoke angle.
fn results(
    entries: &BTreeMap<usize, (&Part, &serde_json::Value)>,
    tables: &BTreeMap<String, BTreeMap<usize, Vec<f64>>>,
) -> Result<Vec<PointResult>, Error> {
    let columns: Vec<String> = crate::analysis::sweep::channels()
        .iter()
        .filter_map(|id| {
            tables
                .keys()
                .find(|t| t.starts_with(id.info().name) && t.len() > id.info().name.len())
                .cloned()
        })
        .collect();
    let mut out = Vec::new();
    for (index, (part, entry)) in entries {
        if entry.get("error").is_some() {
            continue;
        }
        let point = Point {
            speed_rpm: entry["speed_rpm"].as_f64().unwrap_or_default(),
            yoke_deg: entry["yoke_deg"].as_f64().unwrap_or_default(),
        };
        let summary: Summary = serde_json::from_value(entry["summary"].clone())
            .map_err(|e| unreadable(&part.dir, "sweep.json", e.to_string()))?;
        let harmonics = columns
            .iter()
            .map(|c| {
                // speed, yoke, then the mean and each order's amplitude.
                tables[c][index][2..]
                    .iter()
                    .enumerate()
                    .map(|(order, &amplitude)| Harmonic {
                        order,
                        hz: order as f64 * point.speed_rpm / 60.0,
                        amplitude,
                        phase: f64::NAN,
                    })
                    .collect()
            })
            .collect();
        out.push(PointResult {
            point,
            columns: columns.clone(),
            harmonics,
            summary,
        });
    }
    Ok(out)
}
