//! The shipped model and parameter file load cleanly, and the printer round-trips.

use model_dsl::{PUMP_MODEL_PATH, Source, load, parser::parse, printer::print_file};
use model_shipped::PUMP_MODEL;

#[test]
fn pump_model_loads() {
    let source = Source::new(PUMP_MODEL_PATH, PUMP_MODEL);
    match load(source.clone()) {
        Ok(model) => {
            assert_eq!(
                model.bodies.len(),
                12,
                "bodies declared once each; pistons, rods and their oil as a family"
            );
            assert_eq!(
                model.families.len(),
                1,
                "one family of pistons, rods and oil"
            );
        }
        Err(d) => panic!("{}", d.render(&source)),
    }
}

#[test]
fn print_parse_print_is_stable() {
    let first = print_file(&parse(PUMP_MODEL).unwrap());
    let second = print_file(&parse(&first).unwrap());
    assert_eq!(first, second);
    // The printed model is the same model: it checks, with the same declarations.
    let a = load(Source::new("a", PUMP_MODEL)).unwrap();
    let b = load(Source::new("b", first)).unwrap();
    assert_eq!(a.params.len(), b.params.len());
    assert_eq!(a.lets.len(), b.lets.len());
    assert_eq!(a.bodies.len(), b.bodies.len());
    assert_eq!(a.joints.len(), b.joints.len());
}
