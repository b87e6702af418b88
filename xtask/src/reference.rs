//! The reference runs the runtime's numerics are held to: each case in
//! `tests/reference/` is a scenario, integrated by `cargo xtask reference` at a
//! tolerance ten thousand times tighter than the default into a CSV of its case
//! channels, a cylinder's pressure and the flows, every tenth sample. The acceptance
//! test `reference::` runs each at the default tolerance and compares.

use std::path::{Path, PathBuf};
use std::process::Command;

/// The cases, by file stem under `tests/reference/`.
pub const CASES: [&str; 5] = [
    "design_point_1s",
    "yoke_0",
    "yoke_40",
    "rpm_3000",
    "braking_event",
];

/// The relative tolerance the references are integrated at.
pub const RTOL: f64 = 1e-10;

/// Every how many samples of the run the record keeps one.
pub const DECIMATION: usize = 10;

/// Whether the record keeps a time-series column: the time, cylinder 1's pressure,
/// the kidneys' flows, the accumulators' pressures, the case forces, the input torque
/// and the coordinates.
pub fn kept(column: &str) -> bool {
    column == "time_s"
        || column.starts_with("p_cyl_1_")
        || column.starts_with("q_")
        || column.starts_with("p_hpa")
        || column.starts_with("p_lpa")
        || column.starts_with("f_")
        || column.starts_with("t_input")
        || column.starts_with("omega")
        || column.starts_with("phi")
        || column.starts_with("theta")
}

/// The folder of the cases and their records.
pub fn folder(root: &Path) -> PathBuf {
    root.join("tests/reference")
}

/// Integrates each of `cases` with the `bentaxis` binary `bin` and writes its record.
///
/// # Errors
/// The binary cannot run or fails, or a file cannot be read or written; the message
/// names the case.
pub fn record(root: &Path, bin: &Path, cases: &[&str]) -> Result<(), String> {
    let dir = folder(root);
    for &case in cases {
        let out =
            std::env::temp_dir().join(format!("bentaxis-reference-{case}-{}", std::process::id()));
        let status = Command::new(bin)
            .arg("simulate")
            .arg("--scenario")
            .arg(dir.join(format!("{case}.toml")))
            .args(["--rtol", &RTOL.to_string(), "--out"])
            .arg(&out)
            .status()
            .map_err(|e| format!("{case}: cannot run {}: {e}", bin.display()))?;
        if !status.success() {
            return Err(format!(
                "{case}: {} simulate failed ({status})",
                bin.display()
            ));
        }
        let series = std::fs::read_to_string(out.join("timeseries.csv"))
            .map_err(|e| format!("{case}: {e}"))?;
        let record = decimate(&series).ok_or_else(|| format!("{case}: an empty time series"))?;
        std::fs::write(dir.join(format!("{case}.csv")), record)
            .map_err(|e| format!("{case}: {e}"))?;
        std::fs::remove_dir_all(&out).map_err(|e| format!("{case}: {e}"))?;
    }
    Ok(())
}

/// The kept columns of every `DECIMATION`-th row of a time-series CSV.
pub fn decimate(series: &str) -> Option<String> {
    let mut lines = series.lines();
    let header: Vec<&str> = lines.next()?.split(',').collect();
    let keep: Vec<usize> = (0..header.len()).filter(|&k| kept(header[k])).collect();
    let pick = |fields: Vec<&str>| {
        keep.iter()
            .map(|&k| fields[k])
            .collect::<Vec<_>>()
            .join(",")
    };
    let mut out = pick(header.clone()) + "\n";
    for line in lines.step_by(DECIMATION) {
        out += &pick(line.split(',').collect());
        out.push('\n');
    }
    Some(out)
}
