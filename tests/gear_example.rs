//! The shipped reducer example, `scenarios/nachi-reducers.toml`: the Nachi case with a reducer
//! chosen per joint from the embedded `robot-reducers` catalog (issue #18 item 7). It loads,
//! every joint resolves at least 4 Nabtesco RV candidates that carry the fixed case's start/stop
//! rating, and a short `optimize` writes the reducer columns.

use servopt::design::decision::Genes;
use servopt::scenario;
use std::path::{Path, PathBuf};
use std::process::Command;

fn example() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/nachi-reducers.toml")
}

#[test]
fn the_example_loads_with_at_least_4_rv_candidates_per_joint() {
    let loaded = scenario::load(Some(&example()), None).expect("loads");
    let s = &loaded.scenario;
    let cat = s.reducer_catalog.as_ref().expect("a reducer catalog");
    assert_eq!(cat.name, "robot-reducers");
    assert_eq!(s.actuators.len(), 3);
    for (k, a) in s.actuators.iter().enumerate() {
        let ids: Vec<&str> = a
            .reducer_choices
            .iter()
            .map(|&i| cat.reducers[i].id.as_str())
            .collect();
        assert!(ids.len() >= 4, "joint {}: {ids:?}", k + 1);
        for &i in &a.reducer_choices {
            let r = &cat.reducers[i];
            assert!(
                r.id.starts_with("nabtesco-rv-"),
                "joint {}: {}",
                k + 1,
                r.id
            );
            // at least the 7840 N m start/stop limit the fixed-ratio scenario assumes
            assert!(r.peak_output_torque >= 7840.0, "{}", r.id);
        }
    }
    let counts: Vec<usize> = s
        .actuators
        .iter()
        .map(|a| a.reducer_choices.len())
        .collect();
    assert_eq!(counts, [8, 6, 10]);
    // one reducer gene per joint, after the motor genes
    let genes = Genes::new(s, &loaded.catalog);
    let joints: Vec<usize> = genes.reducer_genes().iter().map(|(k, _)| *k).collect();
    assert_eq!(joints, [0, 1, 2]);
}

#[test]
fn a_short_optimize_of_the_example_writes_reducer_columns() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = dir.path().join("run");
    let o = Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args(["optimize", example().to_str().expect("utf-8")])
        .args(["--seed", "1", "--population", "12", "--generations", "3"])
        .args(["--threads", "1", "--out", out.to_str().expect("utf-8")])
        .output()
        .expect("runs");
    let stderr = String::from_utf8_lossy(&o.stderr);
    assert!(o.status.success(), "{stderr}");
    // the catalog's warnings cite the file it was embedded from
    for (at, _) in stderr.match_indices("<embedded>/catalog/reducers") {
        assert!(
            stderr[at..].starts_with("<embedded>/catalog/reducers-robot.toml:"),
            "{stderr}"
        );
    }
    let csv = std::fs::read_to_string(out.join("front.csv")).expect("front.csv");
    let mut lines = csv.lines();
    let header: Vec<&str> = lines.next().expect("header").split(',').collect();
    let cols: Vec<usize> = ["reducer_1", "reducer_2", "reducer_3"]
        .iter()
        .map(|c| {
            header
                .iter()
                .position(|h| h == c)
                .unwrap_or_else(|| panic!("{c} in {header:?}"))
        })
        .collect();
    let mut rows = 0;
    for line in lines {
        let row: Vec<&str> = line.split(',').collect();
        for &c in &cols {
            assert!(row[c].starts_with("nabtesco-rv-"), "{line}");
        }
        rows += 1;
    }
    assert!(rows > 0, "{csv}");
    let front = std::fs::read_to_string(out.join("front.toml")).expect("front.toml");
    assert!(front.contains("reducers = [\"nabtesco-rv-"), "{front}");
}
