//! The command line as the example tests drive it: the binary with arguments, and a short
//! search whose front they read.

use std::process::{Command, Output};

pub fn servopt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args(args)
        .output()
        .expect("runs the binary")
}

/// `optimize` of `scenario` at population 8 for 2 generations (seed 5), into a temporary
/// directory; its `front.csv`.
pub fn short_search_front(scenario: &str) -> String {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("run");
    let o = servopt(&[
        "optimize",
        scenario,
        "--population",
        "8",
        "--generations",
        "2",
        "--seed",
        "5",
        "--out",
        out.to_str().expect("utf-8"),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    std::fs::read_to_string(out.join("front.csv")).expect("front.csv")
}
