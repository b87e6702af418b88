//! Plots (issue 5): every figure type renders to a valid, non-empty SVG and PNG
//! that carry its axis labels.

use bentaxis::analysis::contributions::Contributions;
use bentaxis::analysis::summary::{Analysis, column_harmonics};
use bentaxis::render::figures;
use bentaxis::render::plot::Figure;
use bentaxis::run::simulate::{Options, Run};
use bentaxis::study::sweep::{grid, sweep};
use bentaxis_tests::reference;

fn run() -> Run {
    let p = reference();
    let opts = Options {
        contributions: true,
        ..Options::default()
    };
    let point = grid(&[1500.0], &[30.0])[0];
    bentaxis::study::sweep::run_point(&p, point, 0.1, 10_000.0, &opts).unwrap()
}

/// The figure as both formats, checked: an SVG document with the labels as text,
/// and a PNG of the figure's size with more than a background's few colours.
fn check(f: &Figure) {
    let svg = f.svg().unwrap();
    assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
    // A figure of small multiples labels each panel's axes.
    let charts: Vec<&Figure> = if f.panels.is_empty() {
        vec![f]
    } else {
        f.panels.iter().collect()
    };
    for chart in charts {
        for text in [&chart.x_label, &chart.y_label] {
            assert!(svg.contains(text.as_str()), "the SVG labels `{text}`");
        }
    }
    for panel in &f.panels {
        assert!(
            svg.contains(panel.title.as_str()),
            "the SVG titles `{}`",
            panel.title
        );
    }
    assert!(
        svg.matches("<polyline").count()
            + svg.matches("<circle").count()
            + svg.matches("<line").count()
            > 10
    );

    let png = f.png().unwrap();
    let decoder = png::Decoder::new(std::io::Cursor::new(&png));
    let mut reader = decoder.read_info().unwrap();
    let mut buf = vec![0; reader.output_buffer_size()];
    let info = reader.next_frame(&mut buf).unwrap();
    assert_eq!((info.width, info.height), f.size());
    let mut colours: Vec<&[u8]> = buf[..info.buffer_size()].chunks(3).collect();
    colours.sort_unstable();
    colours.dedup();
    assert!(
        colours.len() > 20,
        "{} colours: a blank image",
        colours.len()
    );
    let dark = buf.chunks(3).filter(|c| c.iter().all(|&v| v < 80)).count();
    assert!(dark > 500, "text and axes are drawn: {dark} dark pixels");
}

#[test]
fn a_runs_figures_render() {
    let run = run();
    let a = Analysis::default();
    let harmonics = column_harmonics(&run, &a);
    let (rev, table) = harmonics.as_ref().unwrap();
    let c = run.column("f_thrust_a3_n").unwrap();
    check(&figures::time_history(&run, c, rev));
    check(&figures::spectrum(&run, c, &table[c]));
    let split = Contributions::of(&run, &a, harmonics.as_ref()).unwrap();
    let k = split.columns.iter().position(|&x| x == c).unwrap();
    let sources = figures::contributions(&run, &split, k);
    assert_eq!(sources.log_y, Some(4), "the sources' shares on a log axis");
    check(&sources);
    // A transient's figures: the motion through the run and a spectrogram.
    for (_, f) in figures::transient(&run) {
        check(&f);
    }
    let sgs = bentaxis::analysis::summary::spectrograms(&run);
    let (column, sg) = sgs.iter().find(|(x, _)| *x == c).unwrap();
    assert!(!sg.time.is_empty(), "the run is longer than a segment");
    let map = figures::spectrogram(&run, *column, sg);
    check(&map);
    assert!(
        map.svg().unwrap().matches("<rect").count() > sg.time.len() * 10,
        "a cell per segment and bin"
    );
}

#[test]
fn a_sweeps_figures_render() {
    let p = reference();
    let points = grid(&[1200.0, 1800.0], &[15.0, 30.0]);
    let results: Vec<_> = sweep(
        &p,
        &points,
        0.1,
        5_000.0,
        &Options::default(),
        &Analysis::default(),
        &|| {},
    )
    .into_iter()
    .map(Result::unwrap)
    .collect();
    let yoke = figures::against_yoke(&results, 0);
    // A panel per strongest order, a line per speed in each.
    assert_eq!(yoke.panels.len(), 3);
    assert!(yoke.panels.iter().all(|p| p.series.len() == 2));
    assert!(yoke.panels.iter().all(|p| p.title.starts_with("order ")));
    check(&yoke);
    check(&figures::campbell(&results, 0, 30.0));
}
