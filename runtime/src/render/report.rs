//! `bentaxis report DIR`: one self-contained HTML page of a `simulate` run for a
//! review: its summary, the harmonic and contribution tables of the case forces, a
//! transient's energy, and the plots inline (the SVGs themselves, or a large one's
//! PNG as a data URI, so the page needs no other file). For a `sweep` directory: every
//! operating point's figures, its errors, and the sweep's plots; for a `montecarlo`
//! one, each channel's strongest lines with their percentiles, the samples that
//! failed, and the plots.

use crate::analysis::summary_file::Summary;
use crate::error::Error;
use std::fmt::Write as _;
use std::path::Path;

fn read(dir: &Path, name: &str) -> Result<String, Error> {
    crate::io::input::read_output(dir, name, "run file")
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

/// A JSON value as a table shows it: a whole number (a count: steps, samples) as
/// it is, another number as [`number`] does.
fn cell(v: &serde_json::Value) -> String {
    if let Some(n) = v.as_u64() {
        return n.to_string();
    }
    if let Some(n) = v.as_i64() {
        return n.to_string();
    }
    match v.as_f64() {
        Some(x) => number(x),
        None => escape(&v.to_string()),
    }
}

fn json(dir: &Path, name: &str) -> Result<serde_json::Value, Error> {
    serde_json::from_str(&read(dir, name)?).map_err(|e| Error::Unreadable {
        path: dir.join(name),
        what: "run's JSON file",
        detail: e.to_string(),
    })
}

fn head(title: &str) -> String {
    format!(
        "<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\"><title>{title}</title>\n\
         <style>body{{font-family:sans-serif;max-width:1100px;margin:auto}}table{{border-collapse:collapse;margin:1em 0}}\
         td,th{{border:1px solid #ccc;padding:2px 8px;text-align:right}}th{{background:#eee}}svg,img{{max-width:100%;height:auto}}</style>\n\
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
    if !run.has("summary.json") && run.has("montecarlo.json") {
        return montecarlo_html(run);
    }
    let dir = run.dir;
    let summary = summary(dir)?;
    let value = summary.to_json();
    let mut page = head("bentaxis run");
    let _ = writeln!(page, "<p>{}</p>", escape(&run.shown.display().to_string()));
    // The answer first: the forces on the case, their lines and their sources; then
    // how the run went.
    forces(&mut page, &summary);
    page.push_str("<h2>Summary</h2>\n<table>\n");
    if let Some(map) = value.as_object() {
        for (k, v) in map {
            if v.is_number() || v.is_boolean() || v.is_string() {
                let _ = writeln!(page, "<tr><th>{}</th><td>{}</td></tr>", escape(k), cell(v));
            }
        }
    }
    page.push_str("</table>\n");
    cavitation(&mut page, &summary.cavitation);
    object_table(&mut page, "Power balance", &value["power_balance"]);
    object_table(&mut page, "Energy of the transient", &value["energy"]);
    plots(&mut page, run)?;
    page.push_str("</body></html>\n");
    Ok(page)
}

/// The case forces' strongest lines and each source's share of them.
fn forces(page: &mut String, summary: &Summary) {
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
}

/// A sweep's page: a row per operating point with its figures or its error.
/// Each cylinder's free air and vapour over the run: their largest shares of its
/// volume, and how long it held more than the threshold of each (the summary has them
/// revolution by revolution).
fn cavitation(page: &mut String, c: &crate::analysis::cavitation::Cavitation) {
    let _ = writeln!(
        page,
        "<h3>Free air and vapour</h3>\n<p>Time with more than {} of a cylinder's volume, over the run; per revolution in <code>summary.json</code>.</p>\n<table>\n<tr><th>cylinder</th><th>largest share of free air</th><th>time with free air [s]</th><th>largest share of vapour</th><th>time with vapour [s]</th></tr>",
        number(c.threshold)
    );
    let most = |x: &[f64]| x.iter().copied().fold(0.0, f64::max);
    for cyl in &c.cylinders {
        let _ = writeln!(
            page,
            "<tr><th>{}</th><td>{}</td><td>{}</td><td>{}</td><td>{}</td></tr>",
            cyl.cylinder,
            number(most(&cyl.gas_max)),
            number(cyl.gas_s.iter().sum()),
            number(most(&cyl.vapour_max)),
            number(cyl.vapour_s.iter().sum())
        );
    }
    page.push_str("</table>\n");
}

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

/// The lines a Monte Carlo page lists per channel: those the tolerances raise most,
/// by P95 less the nominal pump's amplitude.
const MONTECARLO_LINES: usize = 6;

fn montecarlo_html(run: &RunFiles) -> Result<String, Error> {
    let mc = json(run.dir, "montecarlo.json")?;
    let mut page = head("bentaxis Monte Carlo study");
    let _ = writeln!(page, "<p>{}</p>", escape(&run.shown.display().to_string()));
    page.push_str("<table>\n");
    for k in ["speed_rpm", "yoke_deg", "samples", "failed", "seed"] {
        let _ = writeln!(page, "<tr><th>{k}</th><td>{}</td></tr>", cell(&mc[k]));
    }
    page.push_str("</table>\n<h2>The lines the tolerances raise most</h2>\n");
    page.push_str(
        "<p>Per channel, the lines whose P95 over the samples stands furthest above the nominal pump's amplitude; percentiles.csv has every line.</p>\n\
         <table>\n<tr><th>channel</th><th>order</th><th>nominal</th><th>P5</th><th>P50</th><th>P95</th><th>P99</th><th>P95 / nominal</th></tr>\n",
    );
    let lines = mc["lines"].as_array().map_or(&[][..], Vec::as_slice);
    let mut channels: Vec<&str> = lines.iter().filter_map(|l| l["channel"].as_str()).collect();
    channels.dedup();
    for channel in channels {
        let mut of: Vec<&serde_json::Value> =
            lines.iter().filter(|l| l["channel"] == channel).collect();
        let p95 = |l: &serde_json::Value| l["p95"].as_f64().unwrap_or(0.0);
        let growth = |l: &serde_json::Value| p95(l) - l["nominal"].as_f64().unwrap_or(0.0);
        of.sort_by(|a, b| growth(b).total_cmp(&growth(a)));
        of.truncate(MONTECARLO_LINES);
        of.sort_by_key(|l| l["order"].as_u64());
        for l in of {
            let ratio = p95(l) / l["nominal"].as_f64().unwrap_or(f64::NAN);
            let _ = write!(
                page,
                "<tr><td style=\"text-align:left\">{}</td>",
                escape(channel)
            );
            for k in ["order", "nominal", "p5", "p50", "p95", "p99"] {
                let _ = write!(page, "<td>{}</td>", cell(&l[k]));
            }
            let _ = writeln!(page, "<td>{}</td></tr>", number(ratio));
        }
    }
    page.push_str("</table>\n");
    let failed: Vec<&serde_json::Value> = mc["results"]
        .as_array()
        .into_iter()
        .flatten()
        .filter(|r| r.get("error").is_some())
        .collect();
    if !failed.is_empty() {
        page.push_str("<h2>Samples that failed</h2>\n<table>\n");
        for r in failed {
            let _ = writeln!(
                page,
                "<tr><td>{}</td><td style=\"text-align:left\">{}</td></tr>",
                cell(&r["sample"]),
                escape(r["error"].as_str().unwrap_or_default())
            );
        }
        page.push_str("</table>\n");
    }
    plots(&mut page, run)?;
    page.push_str("</body></html>\n");
    Ok(page)
}

/// An SVG larger than this is shown by its PNG instead: a long transient's
/// spectrogram draws a rectangle per cell (3.4 MB for the 5 s braking event, 48 MB of
/// page for its fourteen), where its PNG is 140 kB.
const INLINE_SVG_MAX: u64 = 512 * 1024;

/// Every SVG of the run under `plots/`, inline, in name order; one past
/// [`INLINE_SVG_MAX`] with a PNG beside it as that PNG, inline as a data URI.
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
        let path = run.dir.join(name);
        let size = std::fs::metadata(&path)
            .map_err(|source| Error::Io {
                path: path.clone(),
                source,
            })?
            .len();
        let png = name.replace(".svg", ".png");
        if size > INLINE_SVG_MAX && run.has(&png) {
            let bytes = crate::io::input::read_output_bytes(run.dir, &png, "run file")?;
            let _ = write!(
                page,
                "<img alt=\"{}\" src=\"data:image/png;base64,{}\">",
                escape(&png),
                base64(&bytes)
            );
        } else {
            page.push_str(&read(run.dir, name)?);
        }
        page.push_str("\n</figure>\n");
    }
    Ok(())
}

/// `bytes` in base64 (RFC 4648, with padding).
fn base64(bytes: &[u8]) -> String {
    const ALPHABET: &[u8; 64] = b"ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    let mut out = String::with_capacity(bytes.len().div_ceil(3) * 4);
    for chunk in bytes.chunks(3) {
        let b = [
            chunk[0],
            *chunk.get(1).unwrap_or(&0),
            *chunk.get(2).unwrap_or(&0),
        ];
        let n = (u32::from(b[0]) << 16) | (u32::from(b[1]) << 8) | u32::from(b[2]);
        for k in 0..4 {
            if k <= chunk.len() {
                out.push(ALPHABET[(n >> (18 - 6 * k) & 63) as usize] as char);
            } else {
                out.push('=');
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Counts show as counts; measured values keep four figures.
    #[test]
    fn a_count_shows_whole() {
        let v: serde_json::Value =
            serde_json::from_str(r#"[25001, -3, 2.5, 1.0, 240489.0]"#).unwrap();
        let shown: Vec<String> = v.as_array().unwrap().iter().map(cell).collect();
        assert_eq!(shown, ["25001", "-3", "2.5000", "1.0000", "2.4049e5"]);
    }

    #[test]
    fn base64_is_rfc_4648() {
        for (text, want) in [
            ("", ""),
            ("f", "Zg=="),
            ("fo", "Zm8="),
            ("foo", "Zm9v"),
            ("foob", "Zm9vYg=="),
            ("fooba", "Zm9vYmE="),
            ("foobar", "Zm9vYmFy"),
        ] {
            assert_eq!(base64(text.as_bytes()), want, "{text:?}");
        }
        assert_eq!(base64(&[0xff, 0xfe, 0x00]), "//4A");
    }

    /// A small SVG is inlined; one past the limit is shown by its PNG; one past the
    /// limit with no PNG beside it is still inlined.
    #[test]
    fn a_large_svg_is_shown_by_its_png() {
        let dir = std::env::temp_dir().join(format!("bentaxis-report-{}", std::process::id()));
        std::fs::create_dir_all(dir.join("plots")).unwrap();
        let big = format!("<svg>{}</svg>", "x".repeat(INLINE_SVG_MAX as usize));
        std::fs::write(dir.join("plots/big.svg"), &big).unwrap();
        std::fs::write(dir.join("plots/big.png"), b"PNG").unwrap();
        std::fs::write(dir.join("plots/lone.svg"), &big).unwrap();
        std::fs::write(dir.join("plots/small.svg"), "<svg>small</svg>").unwrap();
        std::fs::write(dir.join("plots/small.png"), b"PNG").unwrap();
        let files: Vec<String> = ["big.png", "big.svg", "lone.svg", "small.png", "small.svg"]
            .iter()
            .map(|f| format!("plots/{f}"))
            .collect();
        let run = RunFiles {
            dir: &dir,
            shown: &dir,
            files: &files,
        };
        let mut page = String::new();
        plots(&mut page, &run).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        assert!(
            page.contains("src=\"data:image/png;base64,UE5H\""),
            "{}",
            &page[..200]
        );
        assert_eq!(
            page.matches(&big).count(),
            1,
            "only the SVG without a PNG is inlined"
        );
        assert!(page.contains("<svg>small</svg>"));
    }
}
