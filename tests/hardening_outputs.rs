//! Outputs and provenance (issue 19, items 4, 7 and 8): no command replaces an existing file
//! without --force, write errors name the file, a closed pipe ends a command quietly, a
//! design made under other files is flagged, and a front file's members can be simulated.

use std::path::Path;
use std::process::{Command, Output, Stdio};

use servopt::design::file::{DesignFile, Provenance};
use servopt::scenario::{self, DEFAULT_SCENARIO_TOML};

const XSTAR: &str = include_str!("../scenarios/paper-xstar.design.toml");

fn servopt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args(args)
        .output()
        .expect("runs the binary")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn utf8(p: &Path) -> &str {
    p.to_str().expect("utf-8 path")
}

/// Writes `text` to `dir/name` and returns the path.
fn write(dir: &Path, name: &str, text: &str) -> std::path::PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("writes");
    path
}

/// A two-generation run of 12 with `seed`, written to `dir/run`; returns that directory.
fn small_run(dir: &Path, seed: &str) -> std::path::PathBuf {
    let run = dir.join("run");
    let o = servopt(&[
        "optimize",
        "--seed",
        seed,
        "--population",
        "12",
        "--generations",
        "2",
        "--out",
        utf8(&run),
    ]);
    assert!(o.status.success(), "{}", stderr(&o));
    run
}

#[test]
fn simulate_csv_never_replaces_the_design_it_reads() {
    let dir = tempfile::tempdir().expect("temp dir");
    let design = write(dir.path(), "paper-xstar.design.toml", XSTAR);
    for extra in [&[][..], &["--force"][..]] {
        let mut args = vec![
            "simulate",
            "--design",
            utf8(&design),
            "--csv",
            utf8(&design),
        ];
        args.extend_from_slice(extra);
        let o = servopt(&args);
        assert!(!o.status.success(), "{extra:?}");
        assert!(stderr(&o).contains("is an input"), "{}", stderr(&o));
        assert_eq!(std::fs::read_to_string(&design).expect("reads"), XSTAR);
    }
}

#[test]
fn simulate_csv_replaces_an_existing_file_only_with_force() {
    let dir = tempfile::tempdir().expect("temp dir");
    let design = write(dir.path(), "x.design.toml", XSTAR);
    let csv = write(dir.path(), "series.csv", "precious");
    let args = ["simulate", "--design", utf8(&design), "--csv", utf8(&csv)];
    let o = servopt(&args);
    let err = stderr(&o);
    assert!(!o.status.success());
    assert!(
        err.contains("series.csv") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(std::fs::read_to_string(&csv).expect("reads"), "precious");

    let o = servopt(&[&args[..], &["--force"]].concat());
    // X* is infeasible under this model: exit 3, but the series is written.
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    let series = std::fs::read_to_string(&csv).expect("reads");
    assert!(series.starts_with("t_s,j1_q_rad"), "{}", &series[..40]);
    let names: Vec<_> = std::fs::read_dir(dir.path())
        .expect("lists")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert_eq!(names.len(), 2, "no temporary left behind: {names:?}");
}

#[test]
#[cfg(unix)]
fn a_full_disk_names_the_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let design = write(dir.path(), "x.design.toml", XSTAR);
    let o = servopt(&["simulate", "--design", utf8(&design), "--csv", "/dev/full"]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(err.contains("writing /dev/full: "), "{err}");
    assert!(err.contains("No space left"), "{err}");
}

#[test]
#[cfg(unix)]
fn a_closed_pipe_ends_a_command_quietly() {
    use std::os::unix::process::ExitStatusExt;
    for args in [&["check"][..], &["robot", "--qa", "0,0,0"][..]] {
        let mut child = Command::new(env!("CARGO_BIN_EXE_servopt"))
            .args(args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawns");
        // Close the reading end before the command has printed anything.
        drop(child.stdout.take());
        let o = child.wait_with_output().expect("waits");
        let err = stderr(&o);
        assert!(
            !err.contains("panicked") && !err.contains("Broken pipe"),
            "{args:?}: {err}"
        );
        assert!(
            o.status.success() || o.status.signal() == Some(SIGPIPE),
            "{args:?}: {:?}",
            o.status
        );
    }
}

/// The signal number of SIGPIPE on Linux and the BSDs.
const SIGPIPE: i32 = 13;

#[test]
fn check_prints_huge_numbers_in_scientific_notation() {
    let mut loaded = scenario::load_default().expect("default scenario");
    loaded.scenario.robot.links[1].inertial.mass = 1e308;
    loaded.scenario.actuators[0].reducer.ratio = 1e300;
    let text = servopt::cli::check::summary(&loaded);
    assert!(
        text.contains("1.0000e308") && text.contains("1e300"),
        "{text}"
    );
    assert!(text.lines().all(|l| l.len() < 200), "{text}");
}

/// The default scenario with J1's reducer ratio halved.
fn j1_ratio_halved() -> String {
    let edited = DEFAULT_SCENARIO_TOML.replacen("ratio = 100.0 ", "ratio = 50.0 ", 1);
    assert_ne!(edited, DEFAULT_SCENARIO_TOML, "the edit must apply");
    edited
}

/// X* exported (as the explorer and `optimize` do) under the scenario `text`.
fn exported_under(text: &str) -> String {
    let s = scenario::parse_scenario(text, "edited.toml").expect("valid scenario");
    let catalog = scenario::load_default().expect("default").catalog;
    let (design, _) =
        servopt::design::file::parse_design(XSTAR, "x", &s, &catalog).expect("X* parses");
    DesignFile::new(&design, &s, &catalog, None, &Provenance::default()).to_toml()
}

#[test]
fn a_design_exported_under_an_edited_scenario_warns_and_strict_refuses() {
    let dir = tempfile::tempdir().expect("temp dir");
    let stale = write(
        dir.path(),
        "stale.toml",
        &exported_under(&j1_ratio_halved()),
    );
    let o = servopt(&["simulate", "--design", utf8(&stale)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(3), "it still runs: {err}");
    assert!(
        err.contains("warning: ") && err.contains("design.scenario_hash"),
        "{err}"
    );
    assert!(!err.contains("design.catalog_hash"), "same catalog: {err}");

    let o = servopt(&["simulate", "--strict", "--design", utf8(&stale)]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("stale.toml:") && err.contains("design.scenario_hash"),
        "{err}"
    );
    assert!(o.stdout.is_empty(), "nothing simulated");

    // Exported under the scenario in use: silent, even under --strict.
    let fresh = write(
        dir.path(),
        "fresh.toml",
        &exported_under(DEFAULT_SCENARIO_TOML),
    );
    let o = servopt(&["simulate", "--strict", "--design", utf8(&fresh)]);
    assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));

    // The same design under an edited copy of its catalog: the catalog hash is flagged.
    let edited = format!(
        "{}\n# edited\n",
        scenario::embedded_catalog("paper-pmsm").expect("embedded")
    );
    let catalog = write(dir.path(), "catalog.toml", &edited);
    let o = servopt(&[
        "simulate",
        "--catalog",
        utf8(&catalog),
        "--design",
        utf8(&fresh),
    ]);
    let err = stderr(&o);
    assert!(
        err.contains("design.catalog_hash") && !err.contains("design.scenario_hash"),
        "{err}"
    );

    // A hand-written file without hashes runs, but not under --strict.
    let bare = write(dir.path(), "bare.toml", XSTAR);
    assert_eq!(
        servopt(&["simulate", "--design", utf8(&bare)])
            .status
            .code(),
        Some(3)
    );
    let o = servopt(&["simulate", "--strict", "--design", utf8(&bare)]);
    assert!(stderr(&o).contains("not recorded"), "{}", stderr(&o));
    assert_eq!(o.status.code(), Some(1));
}

#[test]
fn report_warns_about_a_stale_design_and_strict_refuses() {
    let dir = tempfile::tempdir().expect("temp dir");
    let run = small_run(dir.path(), "2");
    let stale = write(
        dir.path(),
        "stale.toml",
        &exported_under(&j1_ratio_halved()),
    );
    let out = dir.path().join("report");
    let report = |extra: &[&str]| {
        let args = ["report", "--front", utf8(&run), "--out", utf8(&out)];
        servopt(&[&args[..], extra].concat())
    };
    let o = report(&["--design", utf8(&stale), "--strict"]);
    assert!(
        !o.status.success() && stderr(&o).contains("design.scenario_hash"),
        "{}",
        stderr(&o)
    );
    assert!(!out.exists(), "nothing written");

    let o = report(&["--design", utf8(&stale)]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("warning: "), "{}", stderr(&o));

    // A second report into the same directory: refused, then replaced with --force.
    let before = std::fs::read_to_string(out.join("report.md")).expect("report");
    let o = report(&["--member", "1"]);
    let err = stderr(&o);
    assert!(!o.status.success(), "{err}");
    assert!(
        err.contains("already exist") && err.contains("--force"),
        "{err}"
    );
    assert_eq!(
        std::fs::read_to_string(out.join("report.md")).expect("kept"),
        before
    );
    let o = report(&["--member", "1", "--force"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let after = std::fs::read_to_string(out.join("report.md")).expect("report");
    assert!(after.contains("member 1 of the front"), "{after}");
}

/// X* as a `[[designs]]` member with `id`.
fn member(id: &str, text: &str) -> String {
    let body = text
        .replace("[design]", "[designs.design]")
        .replace("[gains]", "[designs.gains]");
    format!("[[designs]]\nid = \"{id}\"\n{body}\n")
}

#[test]
fn simulate_picks_a_front_member_by_id() {
    let dir = tempfile::tempdir().expect("temp dir");
    let faster = XSTAR.replace("k1_per_s2 = [760.09,", "k1_per_s2 = [900.0,");
    let front = format!(
        "[run]\nscenario = \"nachi-major-axes\"\n\n{}{}",
        member("e3", XSTAR),
        member("e9", &faster)
    );
    let path = write(dir.path(), "front.toml", &front);
    let p = utf8(&path);

    let o = servopt(&["simulate", "--design", p]);
    let err = stderr(&o);
    assert_eq!(o.status.code(), Some(1), "{err}");
    assert!(
        err.contains("front.toml:") && err.contains("--member"),
        "{err}"
    );
    assert!(err.contains("e3, e9"), "{err}");

    let json = |m: &str| {
        let o = servopt(&["simulate", "--design", p, "--member", m, "--json"]);
        assert_eq!(o.status.code(), Some(3), "{}", stderr(&o));
        String::from_utf8_lossy(&o.stdout).into_owned()
    };
    let single = write(dir.path(), "single.toml", XSTAR);
    let alone = servopt(&["simulate", "--design", utf8(&single), "--json"]);
    assert_eq!(json("e3"), String::from_utf8_lossy(&alone.stdout));
    assert_eq!(json("2"), json("e9"), "a position names the same member");
    assert_ne!(json("e3"), json("e9"));

    let o = servopt(&["simulate", "--design", p, "--member", "e5"]);
    assert!(
        stderr(&o).contains("'e5'") && stderr(&o).contains("e3, e9"),
        "{}",
        stderr(&o)
    );
    let o = servopt(&["simulate", "--design", utf8(&single), "--member", "e3"]);
    assert!(stderr(&o).contains("single design"), "{}", stderr(&o));

    // A broken member is located in the front file.
    let broken = front.replacen("abb-bsm100c-5250", "abb-nope", 2);
    let path = write(dir.path(), "broken.toml", &broken);
    let o = servopt(&["simulate", "--design", utf8(&path), "--member", "e9"]);
    let line = broken
        .match_indices("abb-nope")
        .nth(1)
        .map(|(i, _)| i)
        .expect("edit");
    let line = broken[..line].matches('\n').count() + 1;
    assert!(
        stderr(&o).contains(&format!("broken.toml:{line}:"))
            && stderr(&o).contains("designs[1].design.motors[1]"),
        "{}",
        stderr(&o)
    );
}

#[test]
fn simulate_reads_a_real_front_file() {
    let dir = tempfile::tempdir().expect("temp dir");
    let run = small_run(dir.path(), "4");
    let front = run.join("front.toml");
    let o = servopt(&[
        "simulate",
        "--strict",
        "--design",
        utf8(&front),
        "--member",
        "1",
    ]);
    assert!(
        matches!(o.status.code(), Some(0 | 3)),
        "it simulates, with matching hashes: {}",
        stderr(&o)
    );
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
}
