//! No input makes the loader panic: random text, and the shipped files mutated at random.

use proptest::prelude::*;
use servopt::scenario::{self, DEFAULT_SCENARIO_TOML, EMBEDDED_CATALOGS};

/// Values that stress number handling once spliced over a number.
const NASTY: &[&str] = &[
    "nan",
    "-inf",
    "inf",
    "1e400",
    "-0.0",
    "0",
    "-1",
    "\"x\"",
    "[]",
    "{}",
    "[[1.0]]",
    "9223372036854775807",
];

/// Apply a mutation at a relative position of `text`.
fn mutate(text: &str, at: f64, len: usize, insert: &str, kind: u8) -> String {
    let mut start = ((text.len() as f64) * at) as usize;
    while !text.is_char_boundary(start) {
        start -= 1;
    }
    let mut end = (start + len).min(text.len());
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    match kind % 3 {
        0 => format!("{}{insert}{}", &text[..start], &text[end..]),
        1 => format!("{}{}", &text[..start], &text[end..]),
        _ => format!("{}{insert}{}", &text[..start], &text[start..]),
    }
}

/// Replace the n-th number-looking token with a nasty value.
fn splice_number(text: &str, n: usize, value: &str) -> String {
    let starts: Vec<usize> = text.match_indices(" = ").map(|(i, _)| i + 3).collect();
    let Some(&start) = starts.get(n % starts.len().max(1)) else {
        return text.to_string();
    };
    let end = text[start..]
        .find(['\n', ',', ']', ' '])
        .map_or(text.len(), |e| start + e);
    format!("{}{value}{}", &text[..start], &text[end..])
}

/// Loading either returns a value or located issues with sane positions; it never panics.
fn loads_without_panic(text: &str) {
    let lines = text.lines().count() + 1;
    for result in [
        scenario::parse_scenario(text, "fuzz.toml").err(),
        scenario::parse_catalog(text, "fuzz.toml").err(),
    ] {
        for issue in result.iter().flat_map(|e| e.issues()) {
            assert!(
                issue.line >= 1 && issue.line <= lines && issue.column >= 1,
                "{issue}"
            );
            assert!(
                !issue.key.is_empty() && !issue.message.is_empty(),
                "{issue}"
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn random_text(text in "\\PC{0,200}") {
        loads_without_panic(&text);
    }

    #[test]
    fn mutated_scenario(at in 0.0..1.0f64, len in 0usize..40, insert in "[\\[\\]{}=,.\"#a-z0-9 \n-]{0,12}", kind in any::<u8>()) {
        loads_without_panic(&mutate(DEFAULT_SCENARIO_TOML, at, len, &insert, kind));
    }

    #[test]
    fn mutated_catalog(at in 0.0..1.0f64, len in 0usize..40, insert in "[\\[\\]{}=,.\"#a-z0-9 \n-]{0,12}", kind in any::<u8>()) {
        loads_without_panic(&mutate(EMBEDDED_CATALOGS[0].1, at, len, &insert, kind));
    }

    #[test]
    fn nasty_numbers(n in any::<usize>(), which in 0usize..NASTY.len()) {
        loads_without_panic(&splice_number(DEFAULT_SCENARIO_TOML, n, NASTY[which]));
        loads_without_panic(&splice_number(EMBEDDED_CATALOGS[0].1, n, NASTY[which]));
    }
}
