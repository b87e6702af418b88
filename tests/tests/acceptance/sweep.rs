//! Sweeps (issue 5): a sweep's tables hold what the equivalent single runs give.

use bentaxis::analysis::summary::{Analysis, column_harmonics};
use bentaxis::analysis::sweep::{Point, channels, table};
use bentaxis::model::drive::Drives;
use bentaxis::physics::hydraulics::Externs;
use bentaxis::run::simulate::{Options, simulate};
use bentaxis::study::sweep::{grid, sweep};
use bentaxis_tests::reference;

#[test]
fn a_sweep_gives_what_the_single_runs_give() {
    let p = reference();
    let opts = Options::default();
    let a = Analysis::default();
    let points = grid(&[1500.0, 2400.0], &[20.0, 35.0]);
    assert_eq!(points.len(), 4);
    assert_eq!(
        points[1],
        Point {
            speed_rpm: 1500.0,
            yoke_deg: 35.0
        }
    );
    let (duration, rate) = (0.06, 10_000.0);
    let results = sweep(&p, &points, duration, rate, &opts, &a, &|| {});
    for (point, r) in points.iter().zip(&results) {
        let r = r.as_ref().unwrap_or_else(|e| panic!("{point:?}: {e}"));
        assert_eq!(r.point, *point);
        // The single run, as `bentaxis simulate` would be asked for it.
        let drives = Drives::parse(
            &format!("{}", point.speed_rpm),
            &format!("{}", point.yoke_deg),
        )
        .unwrap();
        let run = simulate(
            &p,
            &drives,
            duration,
            rate,
            &opts,
            Externs::for_model(&p),
            &|_| {},
        )
        .unwrap();
        let (_, table) = column_harmonics(&run, &a).unwrap();
        for (k, name) in r.columns.iter().enumerate() {
            let c = run.column(name).unwrap();
            assert_eq!(r.harmonics[k], table[c], "{point:?}, {name}");
        }
        assert_eq!(r.columns.len(), channels().len());
    }
    // The table: one row per point, the mean and every order.
    let ok: Vec<_> = results.into_iter().map(Result::unwrap).collect();
    let mut csv = Vec::new();
    table(&ok, 0).write_csv(&mut csv).unwrap();
    let csv = String::from_utf8(csv).unwrap();
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(&header[..4], ["speed_rpm", "yoke_deg", "mean", "order_1"]);
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|x| x.parse().unwrap()).collect())
        .collect();
    assert_eq!(rows.len(), 4);
    for (row, r) in rows.iter().zip(&ok) {
        assert_eq!(row.len(), header.len());
        assert_eq!(row[3], r.harmonics[0][1].amplitude);
    }
}

#[test]
fn a_failing_point_is_reported_with_its_own_error() {
    let p = reference();
    // 80° is outside the yoke's range: that point fails, the other runs.
    let points = grid(&[1500.0], &[20.0, 80.0]);
    let results = sweep(
        &p,
        &points,
        0.05,
        5_000.0,
        &Options::default(),
        &Analysis::default(),
        &|| {},
    );
    assert!(results[0].is_ok());
    let Err(e) = &results[1] else {
        panic!("80° is infeasible");
    };
    let e = e.to_string();
    assert!(e.contains("outside the yoke's range"), "{e}");
}
