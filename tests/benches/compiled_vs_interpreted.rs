//! The whole pump's kinematics at one state, compiled (the generated crate) against the
//! baseline of the symbolic engine's interpreter evaluating the same DAG.

use bentaxis::physics::kinematics::{body_instances, output_instances};
use codegen::plan::{Kind, plan};
use codegen::probe::eval;
use generated::{BODIES, Coords, OUTPUTS, OutputValue};
use model_dsl::{PUMP_MODEL_PATH, Source};
use model_shipped::PUMP_MODEL;

fn main() {
    divan::main();
}

fn state() -> Coords {
    Coords {
        phi: [0.7, 157.08, 0.0],
        theta: [30f64.to_radians(), 0.0, 0.0],
    }
}

#[divan::bench]
fn compiled(bencher: divan::Bencher) {
    let p = bentaxis::model::params::reference();
    let bodies = body_instances(&p).unwrap();
    let outputs = output_instances(&p).unwrap();
    let q = state();
    bencher.bench(|| {
        let q = divan::black_box(&q);
        let mut acc = 0.0;
        for b in &bodies {
            acc += BODIES[b.entity].motion_at(&p, q, b.index).alpha[2];
        }
        for o in &outputs {
            if let OutputValue::Scalar(v) =
                (OUTPUTS[o.entity].eval)(&p, q, &generated::Vars::EMPTY, o.index)
            {
                acc += v;
            }
        }
        acc
    });
}

#[divan::bench]
fn interpreted(bencher: divan::Bencher) {
    let model = model_dsl::load(Source::new(PUMP_MODEL_PATH, PUMP_MODEL)).unwrap();
    let (low, plan) = plan(&model).unwrap();
    let p = bentaxis::model::params::reference().values().to_vec();
    let q = state();
    let work: Vec<(Vec<codegen::sym::NodeId>, Vec<Option<f64>>)> = plan
        .functions
        .iter()
        .filter(|f| matches!(f.kind, Kind::Body | Kind::Output))
        .map(|f| {
            let mut roots = Vec::new();
            f.ret.roots(&mut roots);
            let members = match f.family {
                Some(_) => (1..=9).map(|i| Some(i as f64)).collect(),
                None => vec![None],
            };
            (roots, members)
        })
        .collect();
    bencher.bench(|| {
        let q = divan::black_box(&q);
        let mut acc = 0.0;
        for (roots, members) in &work {
            for i in members {
                acc += eval(&low.g, roots, &p, &[q.phi, q.theta], *i)[0];
            }
        }
        acc
    });
}
