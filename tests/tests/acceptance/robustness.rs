//! Bad model text gets diagnostics, never a panic: the pump model, cut short and
//! mutated at random, goes through the whole pipeline.

use bentaxis_tests::Rng;
use model_dsl::Source;
use model_shipped::{PUMP_MODEL, REFERENCE_PARAMS};

fn run(text: &str) -> Result<(), String> {
    let text = text.to_string();
    std::panic::catch_unwind(move || {
        let _ = codegen::generate(
            Source::new("mutant.bax", text),
            Source::new("reference.toml", REFERENCE_PARAMS),
        );
    })
    .map_err(|e| {
        e.downcast_ref::<String>()
            .cloned()
            .or_else(|| e.downcast_ref::<&str>().map(|s| s.to_string()))
            .unwrap_or_default()
    })
}

#[test]
fn mutated_models_never_panic() {
    let mut rng = Rng::new(17);
    let bytes: Vec<char> = PUMP_MODEL.chars().collect();
    let junk = [
        '(', ')', '[', ']', '{', '}', '=', '*', '^', '.', ',', '0', 'x', ' ', '\n', '"', '-', '/',
    ];
    let mut generated = 0;
    for round in 0..160 {
        let mut text = bytes.clone();
        match round % 4 {
            // Cut the file short.
            0 => text.truncate((rng.uniform() * text.len() as f64) as usize),
            // Delete a span.
            1 => {
                let at = (rng.uniform() * text.len() as f64) as usize;
                let len = 1 + (rng.uniform() * 12.0) as usize;
                text.drain(at..(at + len).min(text.len()));
            }
            // Replace a character.
            2 => {
                let at = (rng.uniform() * text.len() as f64) as usize;
                text[at] = junk[(rng.uniform() * junk.len() as f64) as usize];
            }
            // Swap two lines.
            _ => {
                let s: String = text.iter().collect();
                let mut lines: Vec<&str> = s.lines().collect();
                let a = (rng.uniform() * lines.len() as f64) as usize;
                let b = (rng.uniform() * lines.len() as f64) as usize;
                lines.swap(a, b);
                text = lines.join("\n").chars().collect();
            }
        }
        let text: String = text.into_iter().collect();
        if model_dsl::load(Source::new("m", text.clone())).is_ok() {
            generated += 1;
        }
        if let Err(msg) = run(&text) {
            panic!("round {round} panicked: {msg}\n--- model ---\n{text}");
        }
    }
    assert!(
        generated > 10,
        "some mutants are still valid models ({generated})"
    );
}
