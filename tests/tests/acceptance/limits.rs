//! Inputs past a limit get a clear error, never a crash (issue 12): expressions
//! nested or chained past the parser's bound in the model, in a drive expression
//! and in a scenario file, and TOML nested past any sane depth. An expression at
//! the bound goes through the whole pipeline on a test thread's small stack.

use bentaxis::Error;
use bentaxis::model::drive::Drive;
use bentaxis::study::scenario::Settings;
use model_dsl::Source;
use model_dsl::parser::MAX_DEPTH;
use std::path::Path;

/// A model whose one output is `expr`.
fn model_with(expr: &str) -> String {
    format!(
        "param a: m = 1 \"a length\"\ncoord phi: rad periodic 2*pi \"shaft angle\"\noutput e: m = {expr}\n"
    )
}

/// The diagnostics of generating `text`, rendered, or `None` if it generates.
fn generate(text: String) -> Option<String> {
    let source = Source::new("deep.bax", text);
    match codegen::generate(source, Source::new("empty.toml", "")) {
        Ok(_) => None,
        Err(e) => Some(e.to_string()),
    }
}

fn nested(depth: usize, inner: &str) -> String {
    format!("{}{inner}{}", "(".repeat(depth), ")".repeat(depth))
}

fn sum(terms: usize) -> String {
    vec!["a"; terms].join(" + ")
}

#[track_caller]
fn assert_limit(rendered: &str) {
    assert!(
        rendered.contains("E0016") && rendered.contains("levels deep"),
        "not the limit's diagnostic:\n{rendered}"
    );
}

#[test]
fn ten_thousand_parentheses_in_the_model_are_a_diagnostic() {
    assert_limit(&generate(model_with(&nested(10_000, "a"))).expect("refused"));
}

#[test]
fn a_sum_of_twenty_thousand_terms_in_the_model_is_a_diagnostic() {
    assert_limit(&generate(model_with(&sum(20_000))).expect("refused"));
}

#[test]
fn signs_powers_calls_and_vectors_past_the_bound_are_diagnostics() {
    for expr in [
        format!("{}a", "-".repeat(10_000)),
        vec!["a"; 10_000].join("^"),
        format!("{}a{}", "abs(".repeat(10_000), ")".repeat(10_000)),
        format!("{}a{}", "[".repeat(10_000), "]".repeat(10_000)),
        format!("{}a", "if a < a then a else ".repeat(10_000)),
    ] {
        assert_limit(&generate(model_with(&expr)).expect("refused"));
    }
}

#[test]
fn an_expression_at_the_bound_goes_through_the_whole_pipeline() {
    // A sum of MAX_DEPTH + 1 terms is MAX_DEPTH levels deep: the deepest tree the
    // parser lets through, lowered and emitted on this test thread's stack.
    let at = sum(MAX_DEPTH as usize + 1);
    assert_eq!(generate(model_with(&at)), None);
    let past = sum(MAX_DEPTH as usize + 2);
    assert_limit(&generate(model_with(&past)).expect("refused"));
    // Parentheses add no level to the tree, but are held to the same bound.
    assert_eq!(
        generate(model_with(&nested(MAX_DEPTH as usize - 1, "a"))),
        None
    );
}

#[test]
fn drive_expressions_past_the_bound_are_errors() {
    for text in [nested(10_000, "t"), vec!["t"; 20_000].join("+")] {
        match Drive::parse(&text, "--speed-rpm", 1.0) {
            Err(Error::Drive { rendered, .. }) => assert_limit(&rendered),
            Err(other) => panic!("not a drive error: {other}"),
            Ok(_) => panic!("accepted an expression {} characters long", text.len()),
        }
    }
}

/// The rendered errors of a scenario file's text.
fn scenario(text: String) -> String {
    match Settings::parse(&Source::new("deep.toml", text), Path::new(".")) {
        Err(e) => e.to_string(),
        Ok(_) => panic!("accepted"),
    }
}

#[test]
fn a_scenario_with_a_deep_drive_expression_is_an_error_at_its_key() {
    let text = format!(
        "[drive]\nspeed_rpm = \"{}\"\nyoke_deg = 30\n",
        nested(10_000, "1500")
    );
    let rendered = scenario(text);
    assert_limit(&rendered);
    assert!(rendered.contains("deep.toml:2"), "{rendered}");
}

#[test]
fn toml_nested_ten_thousand_deep_is_an_error() {
    let deep = format!("{}1{}", "[".repeat(10_000), "]".repeat(10_000));
    let rendered = scenario(format!("[drive]\nspeed_rpm = {deep}\n"));
    assert!(rendered.contains("deep.toml"), "{rendered}");
    let inline = format!("{}{}", "{a = ".repeat(10_000), "}".repeat(10_000));
    let rendered = scenario(format!("x = {inline}\n"));
    assert!(rendered.contains("deep.toml"), "{rendered}");
    let params = format!("Mp = {deep}\n");
    assert!(model_dsl::params::ParamFile::parse(Source::new("deep.toml", params)).is_err());
}

#[test]
fn a_text_past_the_size_limit_is_a_diagnostic() {
    let big = format!("{}\n", "# padding\n".repeat(500_000));
    let rendered = generate(big).expect("refused");
    assert!(
        rendered.contains("E0016") && rendered.contains("may be at most 4 MiB"),
        "{rendered}"
    );
}

#[test]
fn thousands_of_errors_render_the_first_hundred_and_count_the_rest() {
    let text: String = (0..16_000).map(|i| format!("unknown_{i} = 1\n")).collect();
    let path = std::env::temp_dir().join(format!("bentaxis-many-{}.toml", std::process::id()));
    std::fs::write(&path, &text).unwrap();
    let result = bentaxis::model::params::load(Some(&path));
    let _ = std::fs::remove_file(&path);
    let rendered = result.expect_err("unknown keys are errors").to_string();
    let tail: String = rendered
        .lines()
        .rev()
        .take(3)
        .collect::<Vec<_>>()
        .join("\n");
    assert_eq!(rendered.matches("error[E").count(), 100, "{tail}");
    // The 16,000 unknown keys and the parameters they leave without a value.
    assert!(rendered.contains("and 15901 more error(s)"), "{tail}");
}
