//! `bentaxis report DIR`: one self-contained HTML page of a `simulate` run for a
//! review: its summary, the harmonic and contribution tables of the case forces, a
//! transient's energy, and the plots inline (the SVGs themselves, so the page needs
//! no other file). For a `sweep` directory: every operating point's figures, its
//! errors, and the sweep's plots.

use crate::analysis::summary_file::Summary;
use crate::error::Error;
use std::fmt::Write as _;
use std::path::Path;

fn read(dir: &Path, name: &str) -> Result<String, Error> {
    let path = dir.join(name);
    std::fs::read_to_string(&path).map_err(|source| Error::Io { path, source })
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// A number as a table shows it: four significant digits.
fn number(x: f64) -> String {
    if !x.is_finite() {
        return "null".to_string();
    }
    if x != 0.0 && (x.abs() >= 1e5 || x.abs() < 1e-2) {
        format!("{x:.4e}")
    } else {
        format!("{x:.4}")
    }
}

/// A JSON value as a table shows it: a number as [`number`] does.
fn cell(v: &serde_json::Value) -> String {
    match v.as_f64() {
        Some(x) => number(x),
        None => escape(&v.to_string()),
    }
}

fn json(dir: &Path, name: &str) -> Result<serde_json::Value, Error> {
    serde_json::from_str(&read(dir, name)?).map_err(|e| Error::Unreadable {
        path: dir.join(name),
        what: "sweep.json",
        detail: e.to_string(),
    })
}

fn head(title: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{title}</title>\n\
         <style>body{{font-family:sans-serif;max-width:1100px;margin:auto}}table{{border-collapse:collapse;margin:1em 0}}\
         td,th{{border:1px solid #ccc;padding:2px 8px;text-align:right}}th{{background:#eee}}svg{{max-width:100%;height:auto}}</style>\n\
         </head><body>\n<h1>{title}</h1>\n"
    )
}

/// An object's scalar entries as a two-column table under a heading.
fn object_table(page: &mut String, title: &str, value: &serde_json::Value) {
    if let Some(map) = value.as_object() {
        let _ = writeln!(page, "<h3>{}</h3>\n<table>", escape(title));
        for (k, v) in map {
            if v.is_number() || v.is_boolean() || v.is_string() {
                let _ = writeln!(page, "<tr><th>{}</th><td>{}</td></tr>", escape(k), cell(v));
            }
        }
        page.push_str("</table>\n");
    }
}

/// The summary in `dir`, read as the type `simulate` writes: a file that does not
/// hold it is refused with the key that is wrong.
fn summary(dir: &Path) -> Result<Summary, Error> {
    let path = dir.join("summary.json");
    let text = read(dir, "summary.json")?;
    let de = &mut serde_json::Deserializer::from_str(&text);
    serde_path_to_error::deserialize(de).map_err(|e| Error::Unreadable {
        path,
        what: "summary.json",
        detail: format!("at `{}`: {}", e.path(), e.inner()),
    })
}

/// A run's files as the page reads them.
pub struct RunFiles<'a> {
    /// Where the files are.
    pub dir: &'a Path,
    /// The run directory the page names (the files may be staged elsewhere).
    pub shown: &'a Path,
    /// The run's files, relative to `dir`, in path order: only these are read.
    pub files: &'a [String],
}

impl RunFiles<'_> {
    fn has(&self, name: &str) -> bool {
        self.files.iter().any(|f| f == name)
    }
}

/// The page for a run: a `simulate` run, or a `sweep` (with `sweep.json` and no
/// `summary.json`).
///
/// # Errors
/// A file of the run that is missing or not what `simulate` or `sweep` writes.
pub fn html(run: &RunFiles) -> Result<String, Error> {
    if !run.has("summary.json") && run.has("sweep.json") {
        return sweep_html(run);
    }
    let dir = run.dir;
    let summary = summary(dir)?;
    let value = summary.to_json();
    let mut page = head("bentaxis run");
    let _ = writeln!(page, "<p>{}</p>", escape(&run.shown.display().to_string()));
    page.push_str("<h2>Summary</h2>\n<table>\n");
    if let Some(map) = value.as_object() {
        for (k, v) in map {
            if v.is_number() || v.is_boolean() || v.is_string() {
                let _ = writeln!(page, "<tr><th>{}</th><td>{}</td></tr>", escape(k), cell(v));
            }
        }
    }
    page.push_str("</table>\n");
    object_table(&mut page, "Power balance", &value["power_balance"]);
    object_table(&mut page, "Energy of the transient", &value["energy"]);
    if let Some(channels) = &summary.harmonics.channels {
        page.push_str("<h2>Harmonics of the case forces</h2>\n<table>\n<tr><th>channel</th><th>mean</th><th colspan=\"5\">strongest orders: order (Hz) amplitude</th></tr>\n");
        for (name, c) in channels {
            let _ = write!(
                page,
                "<tr><th>{}</th><td>{}</td>",
                escape(name),
                number(c.mean.unwrap_or(f64::NAN))
            );
            for h in &c.strongest {
                let _ = write!(
                    page,
                    "<td>{} ({:.1} Hz) {}</td>",
                    h.order,
                    h.hz,
                    number(h.amplitude)
                );
            }
            page.push_str("</tr>\n");
        }
        page.push_str("</table>\n");
    }
    if let Some(contributions) = &summary.contributions
        && !contributions.channels.is_empty()
    {
        let _ = writeln!(
            page,
            "<h2>Source contributions</h2>\n<p>{}</p>",
            escape(&contributions.method)
        );
        for (name, lines) in &contributions.channels {
            let Some(first) = lines.first() else { continue };
            let sources: Vec<&String> = first.sources.keys().collect();
            let _ = write!(
                page,
                "<h3>{}</h3>\n<table>\n<tr><th>order</th><th>amplitude</th>",
                escape(name)
            );
            for s in &sources {
                let _ = write!(page, "<th>{}</th>", escape(s));
            }
            page.push_str("</tr>\n");
            for l in lines {
                let _ = write!(
                    page,
                    "<tr><th>{}</th><td>{}</td>",
                    l.order,
                    number(l.amplitude)
                );
                for s in &sources {
                    let f = l.sources.get(*s).map_or(f64::NAN, |x| x.fraction);
                    let _ = write!(page, "<td>{:.2} %</td>", 100.0 * f);
                }
                page.push_str("</tr>\n");
            }
            page.push_str("</table>\n");
        }
    }
    plots(&mut page, run)?;
    page.push_str("</body></html>\n");
    Ok(page)
}

/// A sweep's page: a row per operating point with its figures or its error.
fn sweep_html(run: &RunFiles) -> Result<String, Error> {
    let sweep = json(run.dir, "sweep.json")?;
    let mut page = head("bentaxis sweep");
    let _ = writeln!(page, "<p>{}</p>", escape(&run.shown.display().to_string()));
    const KEYS: [&str; 5] = [
        "mean_flow_lpm",
        "flow_ripple_pct",
        "max_cylinder_pressure_pa",
        "min_cylinder_pressure_pa",
        "steps",
    ];
    page.push_str(
        "<h2>Operating points</h2>\n<table>\n<tr><th>speed [rpm]</th><th>yoke [deg]</th>",
    );
    for k in KEYS {
        let _ = write!(page, "<th>{}</th>", escape(k));
    }
    page.push_str("<th>shaft power [W]</th></tr>\n");
    for point in sweep["points"].as_array().into_iter().flatten() {
        let _ = write!(
            page,
            "<tr><td>{}</td><td>{}</td>",
            cell(&point["speed_rpm"]),
            cell(&point["yoke_deg"])
        );
        match point["error"].as_str() {
            Some(e) => {
                let _ = write!(
                    page,
                    "<td colspan=\"{}\" style=\"text-align:left\">{}</td>",
                    KEYS.len() + 1,
                    escape(e)
                );
            }
            None => {
                for k in KEYS {
                    let _ = write!(page, "<td>{}</td>", cell(&point["summary"][k]));
                }
                let _ = write!(
                    page,
                    "<td>{}</td>",
                    cell(&point["summary"]["power_balance"]["shaft_w"])
                );
            }
        }
        page.push_str("</tr>\n");
    }
    page.push_str("</table>\n");
    plots(&mut page, run)?;
    page.push_str("</body></html>\n");
    Ok(page)
}

/// Every SVG of the run under `plots/`, inline, in name order.
fn plots(page: &mut String, run: &RunFiles) -> Result<(), Error> {
    let svgs: Vec<&String> = run
        .files
        .iter()
        .filter(|f| f.starts_with("plots/") && f.ends_with(".svg"))
        .collect();
    if !svgs.is_empty() {
        page.push_str("<h2>Plots</h2>\n");
    }
    for name in svgs {
        page.push_str("<figure>\n");
        page.push_str(&read(run.dir, name)?);
        page.push_str("\n</figure>\n");
    }
    Ok(())
}
