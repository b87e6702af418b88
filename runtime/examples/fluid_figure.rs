//! The README's figure of the fluid model: cylinder 1's pressure over a revolution at
//! 1500 rpm and 40°, with the reference oil's air and as the pure liquid, and the
//! strongest lines of the case channels in both.
//!
//! `cargo run --release -p bentaxis --example fluid_figure -- runtime/docs` writes
//! `DIR/fluid_pressure_40deg.png` and prints the lines as a Markdown table.

use bentaxis::analysis::summary::{Analysis, column_harmonics};
use bentaxis::model::drive::Drives;
use bentaxis::model::params::{load_with, reference};
use bentaxis::physics::hydraulics::Externs;
use bentaxis::render::plot::{Figure, Mark, Series};
use bentaxis::run::simulate::{Options, Run, simulate};
use std::path::PathBuf;

/// Two revolutions: the first settles the seed's start, the second is shown.
const DURATION: f64 = 0.08;

fn run(p: &generated::Params) -> Result<Run, bentaxis::Error> {
    let drives = Drives::parse("1500", "40")?;
    simulate(
        p,
        &drives,
        DURATION,
        20_000.0,
        &Options::default(),
        Externs::for_model(p),
        &|_| {},
    )
}

fn main() -> Result<(), Box<dyn std::error::Error>> {
    let dir = PathBuf::from(std::env::args().nth(1).unwrap_or_else(|| ".".into()));
    let air = reference();
    let pure = load_with(None, &Default::default(), |p| p.air_content = 0.0)?;
    // The pure liquid is drawn first, so that the air's line shows where it differs.
    let runs = [
        ("pure liquid", run(&pure)?),
        ("with air (reference oil)", run(&air)?),
    ];
    let series = runs
        .iter()
        .map(|(name, r)| {
            let c = r.column("p_cyl_1_pa").expect("a pressure column");
            let phi0 = r.coords[0].phi[0];
            let points = (0..r.time.len())
                .filter(|&k| r.time[k] >= DURATION / 2.0)
                .map(|k| {
                    let deg = (r.coords[k].phi[0] - phi0).to_degrees() - 360.0;
                    (deg, r.values[k][c] / 1e6)
                })
                .collect();
            Series::new(*name, Mark::Line, points)
        })
        .collect();
    let figure = Figure {
        title: "cylinder 1 over its second revolution, 1500 rpm, 40°".into(),
        x_label: "shaft angle from the start [deg]".into(),
        y_label: "absolute pressure [MPa]".into(),
        series,
        // From 20 MPa down past the vapour pressure's 2 kPa: the air holds the
        // undershoot near 1 bar, the pure liquid falls to the vapour pressure.
        log_y: Some(5),
        integer_x: false,
        colour_scale: None,
        panels: Vec::new(),
    };
    std::fs::write(dir.join("fluid_pressure_40deg.png"), figure.png()?)?;
    let analysis = Analysis {
        skip: 1,
        ..Analysis::default()
    };
    let tables: Vec<_> = runs
        .iter()
        .map(|(_, r)| column_harmonics(r, &analysis).expect("a whole revolution"))
        .collect();
    println!("| channel | order | with air [N] | pure liquid [N] | change |");
    println!("|---|---|---|---|---|");
    let r = &runs[1].1;
    for id in generated::CASE_CHANNELS {
        let c = r
            .columns
            .iter()
            .position(|col| col.output == id.0)
            .expect("a case channel's column");
        for order in [9, 18, 27] {
            let (a, b) = (
                tables[1].1[c][order].amplitude,
                tables[0].1[c][order].amplitude,
            );
            println!(
                "| {} | {order} | {a:.1} | {b:.1} | {:+.1} % |",
                r.columns[c].name,
                100.0 * (a - b) / b
            );
        }
    }
    Ok(())
}
