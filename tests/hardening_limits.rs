//! Issue 19, items 1-3 and 8 (part): what `check` accepts runs in bounded time and memory,
//! and what cannot run is refused, by `check` and by the commands alike, at its key and line.
//! Every test runs the real binary.

use std::path::{Path, PathBuf};
use std::process::{Command, Output, Stdio};
use std::time::{Duration, Instant};

use servopt::scenario::{DEFAULT_SCENARIO_TOML, EMBEDDED_CATALOGS};

const DESIGN: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/scenarios/paper-xstar.design.toml"
);

fn servopt(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_servopt"))
        .args(args)
        .output()
        .expect("the binary runs")
}

fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// The shipped scenario with its first `from` replaced by `to`.
fn edited(from: &str, to: &str) -> String {
    assert!(
        DEFAULT_SCENARIO_TOML.contains(from),
        "{from:?} not in the scenario"
    );
    DEFAULT_SCENARIO_TOML.replacen(from, to, 1)
}

/// 1-based line of the first line that contains `needle`.
fn line_of(text: &str, needle: &str) -> usize {
    let at = text.find(needle).expect("needle present");
    text[..at].matches('\n').count() + 1
}

fn write(dir: &Path, name: &str, text: &str) -> PathBuf {
    let path = dir.join(name);
    std::fs::write(&path, text).expect("temp file written");
    path
}

/// `check` on an edited scenario fails once, at `key` on the edited line, saying `says`.
fn check_refuses(from: &str, to: &str, key: &str, says: &str) -> String {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = edited(from, to);
    let path = write(dir.path(), "s.toml", &text);
    let out = servopt(&["check", path.to_str().expect("utf-8 path")]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let line = line_of(&text, to);
    let located = format!("s.toml:{line}:");
    let hit = err
        .lines()
        .find(|l| l.contains(&located) && l.contains(&format!(": {key}: ")));
    let hit = hit.unwrap_or_else(|| panic!("no {key} at line {line} in:\n{err}"));
    assert!(hit.contains(says), "{hit} does not say {says:?}");
    assert_eq!(
        err.matches(says).count(),
        1,
        "reported more than once:\n{err}"
    );
    err
}

// --- item 1: sizes without bounds ---

#[test]
fn a_population_past_any_memory_is_refused_not_a_panic() {
    for population in [usize::MAX.to_string(), "1000000000".to_string()] {
        let dir = tempfile::tempdir().expect("temp dir");
        let out_dir = dir.path().join("run");
        let out = servopt(&[
            "optimize",
            "--population",
            &population,
            "--generations",
            "1",
            "--out",
            out_dir.to_str().expect("utf-8"),
        ]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(!err.contains("panicked"), "{err}");
        assert!(
            err.contains(&format!("--population {population}: ")),
            "{err}"
        );
        let fit: usize = err
            .split("at most ")
            .nth(1)
            .and_then(|s| s.split_whitespace().next())
            .and_then(|n| n.parse().ok())
            .unwrap_or_else(|| panic!("no value that fits in {err}"));
        assert!(fit >= 100, "the paper's population must fit: {err}");
        assert!(!out_dir.join("checkpoint.json").exists());
    }
}

#[test]
fn generations_whose_history_cannot_fit_are_refused() {
    let dir = tempfile::tempdir().expect("temp dir");
    let out = servopt(&[
        "optimize",
        "--generations",
        &usize::MAX.to_string(),
        "--out",
        dir.path().join("run").to_str().expect("utf-8"),
    ]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("--generations 18446744073709551615: "),
        "{err}"
    );
    assert!(err.contains("at most "), "{err}");
}

#[test]
fn thousands_of_threads_are_capped_with_a_warning() {
    let dir = tempfile::tempdir().expect("temp dir");
    let started = Instant::now();
    let out = servopt(&[
        "optimize",
        "--population",
        "8",
        "--generations",
        "2",
        "--threads",
        "5000",
        "--out",
        dir.path().join("run").to_str().expect("utf-8"),
    ]);
    let err = stderr(&out);
    assert!(out.status.success(), "{err}");
    assert!(err.contains("warning: --threads 5000: using "), "{err}");
    assert!(started.elapsed() < Duration::from_secs(60), "{err}");
}

#[test]
fn a_sample_interval_below_its_range_is_refused_by_check() {
    check_refuses(
        "output_interval_s = 0.002",
        "output_interval_s = 1e-7",
        "simulation.output_interval_s",
        "expected a value in [1e-5, 10000] s",
    );
}

#[test]
fn a_time_series_that_cannot_fit_is_refused_with_an_interval_that_fits() {
    let text = edited("final_time_s = 8.0", "final_time_s = 9000.0")
        .replacen("settling_time_s = 7.0", "settling_time_s = 8000.0", 1)
        .replacen("output_interval_s = 0.002", "output_interval_s = 1e-5", 1);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = write(dir.path(), "s.toml", &text);
    let line = line_of(&text, "output_interval_s = 1e-5");
    for command in ["check", "simulate"] {
        let mut args = vec![command, path.to_str().expect("utf-8")];
        if command == "simulate" {
            args.extend(["--design", DESIGN, "--csv", "never.csv"]);
        }
        let out = servopt(&args);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{command}: {err}");
        assert!(
            err.contains(&format!("s.toml:{line}:"))
                && err.contains("simulation.output_interval_s: "),
            "{command}: {err}"
        );
        assert!(
            err.contains("samples over task.final_time_s = 9000 s"),
            "{err}"
        );
        assert!(err.contains("an interval of at least "), "{err}");
    }
}

// --- item 2: "valid" means "runs" ---

#[test]
fn an_unreachable_p1_is_refused_by_check_at_its_line_once() {
    let err = check_refuses(
        "p1_m = [0.0, -1.0, 0.5]",
        "p1_m = [10.0, -1.0, 0.5]",
        "task.p1_m",
        "inverse kinematics did not reach",
    );
    assert!(err.contains("expected a point the robot reaches"), "{err}");
}

#[test]
fn simulate_and_optimize_refuse_an_unreachable_p1_like_check() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = edited("p1_m = [0.0, -1.0, 0.5]", "p1_m = [10.0, -1.0, 0.5]");
    let path = write(dir.path(), "s.toml", &text);
    let scenario = path.to_str().expect("utf-8");
    let out_dir = dir.path().join("run");
    let runs = [
        servopt(&["simulate", scenario, "--design", DESIGN]),
        servopt(&[
            "optimize",
            scenario,
            "--out",
            out_dir.to_str().expect("utf-8"),
        ]),
    ];
    let line = line_of(&text, "p1_m = [10.0");
    for out in runs {
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{err}");
        assert!(err.starts_with(&format!("{scenario}:{line}:")), "{err}");
        assert_eq!(
            err.matches("inverse kinematics did not reach").count(),
            1,
            "{err}"
        );
    }
}

#[test]
fn an_absurd_payload_scale_is_refused_by_check() {
    check_refuses(
        "payload_scale = 1.0",
        "payload_scale = 1e308",
        "plant.payload_scale",
        "expected a value in [0, 100] (a plant mismatch factor), found 1e308",
    );
}

// --- item 3: extreme finite values ---

#[test]
fn an_endless_task_is_refused_by_check() {
    check_refuses(
        "final_time_s = 8.0",
        "final_time_s = 1e308",
        "task.final_time_s",
        "expected a value in [0.001, 10000] s (a task time), found 1e308",
    );
}

#[test]
fn an_absurd_friction_is_refused_by_check() {
    check_refuses(
        "viscous_friction_nm_s_per_rad = 1.0e-3",
        "viscous_friction_nm_s_per_rad = 1e15",
        "actuators[0].reducer.viscous_friction_nm_s_per_rad",
        "expected a value in [0, 10] N m s/rad",
    );
}

#[test]
fn an_absurd_flux_linkage_is_refused_by_check() {
    let (_, catalog) = EMBEDDED_CATALOGS[0];
    let from = "flux_linkage_wb = 0.051";
    assert!(catalog.contains(from));
    let text = catalog.replacen(from, "flux_linkage_wb = 4294967296", 1);
    let dir = tempfile::tempdir().expect("temp dir");
    let path = write(dir.path(), "c.toml", &text);
    let out = servopt(&["check", "--catalog", path.to_str().expect("utf-8")]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let line = line_of(&text, "flux_linkage_wb = 4294967296");
    assert!(
        err.contains(&format!("c.toml:{line}:19: motors[0].flux_linkage_wb: expected a value in [1e-4, 10] Wb (a flux linkage), found 4.294967296e9")),
        "{err}"
    );
}

#[test]
fn a_value_near_the_edge_of_its_range_is_a_warning() {
    let dir = tempfile::tempdir().expect("temp dir");
    let text = edited("payload_scale = 1.0", "payload_scale = 50.0");
    let path = write(dir.path(), "s.toml", &text);
    let out = servopt(&["check", path.to_str().expect("utf-8")]);
    let text_out = stdout(&out);
    assert!(out.status.success(), "{}", stderr(&out));
    let line = line_of(&text, "payload_scale = 50.0");
    assert!(
        text_out.contains(&format!(
            "warning: {}:{line}:17: plant.payload_scale: 50 is outside the usual 0..10",
            path.display()
        )),
        "{text_out}"
    );
}

#[test]
fn the_shipped_files_have_no_range_warning() {
    let out = servopt(&["check"]);
    assert!(out.status.success(), "{}", stderr(&out));
    assert!(
        stdout(&out).contains("ranges: 0 warnings"),
        "{}",
        stdout(&out)
    );
}

/// A scenario of 9000 s whose motors have the smallest plausible rotor inertia: the X* design
/// rings for the whole task, some 2000 steps per simulated second.
#[test]
fn a_run_that_needs_millions_of_steps_ends_as_did_not_finish() {
    let dir = tempfile::tempdir().expect("temp dir");
    let scenario = edited(
        "catalog = \"paper-pmsm\"",
        "catalog = \"light-rotors.toml\"",
    )
    .replacen("final_time_s = 8.0", "final_time_s = 9000.0", 1)
    .replacen("settling_time_s = 7.0", "settling_time_s = 8990.0", 1);
    let (_, catalog) = EMBEDDED_CATALOGS[0];
    let catalog: String = catalog
        .lines()
        .map(|l| {
            if l.starts_with("rotor_inertia_kg_m2 =") {
                "rotor_inertia_kg_m2 = 1e-9".to_string()
            } else {
                l.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join("\n");
    write(dir.path(), "light-rotors.toml", &catalog);
    let path = write(dir.path(), "s.toml", &scenario);
    let started = Instant::now();
    let out = servopt(&[
        "simulate",
        path.to_str().expect("utf-8"),
        "--design",
        DESIGN,
        "--json",
    ]);
    let elapsed = started.elapsed();
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(3), "{text}{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    let end = json["run"]["end"].as_str().expect("run end");
    assert!(
        end.starts_with("did not finish: out of steps at t = "),
        "{end}"
    );
    assert!(json["objectives"]["energy_w2_s"].is_null(), "{text}");
    assert!(json["objectives"]["tracking_rad2_s"].is_null(), "{text}");
    // 10^6 steps at 5-20 us, on a busy machine
    assert!(elapsed < Duration::from_secs(90), "{elapsed:?}");
}

#[test]
fn a_design_that_diverges_at_the_start_reports_no_energy() {
    let dir = tempfile::tempdir().expect("temp dir");
    let design = std::fs::read_to_string(DESIGN)
        .expect("design")
        .replacen("k1_per_s2 = [760.09", "k1_per_s2 = [1e300", 1)
        .replacen("k2_per_s = [785.81", "k2_per_s = [1e300", 1);
    let path = write(dir.path(), "d.toml", &design);
    let out = servopt(&[
        "simulate",
        "--design",
        path.to_str().expect("utf-8"),
        "--json",
    ]);
    let text = stdout(&out);
    assert_eq!(out.status.code(), Some(3), "{text}{}", stderr(&out));
    let json: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    assert!(
        json["run"]["end"]
            .as_str()
            .expect("end")
            .starts_with("diverged at t = 0"),
        "{text}"
    );
    assert!(json["objectives"]["energy_w2_s"].is_null(), "{text}");
    assert!(json["objectives"]["tracking_rad2_s"].is_null(), "{text}");
}

// --- item 8: robot input, catalog provenance ---

#[test]
fn robot_refuses_non_finite_coordinates() {
    for qa in ["nan,0,0", "0,inf,0", "0,0,-inf"] {
        let out = servopt(&["robot", "--qa", qa]);
        let err = stderr(&out);
        assert_eq!(out.status.code(), Some(1), "{qa}: {err}{}", stdout(&out));
        assert!(err.contains("--qa: expected finite numbers"), "{err}");
        assert!(stdout(&out).is_empty());
    }
    let out = servopt(&["robot", "--qa", "0,1.6,2.2", "--dqa", "0,NaN,0"]);
    assert!(stderr(&out).contains("--dqa: expected finite numbers"));
}

/// A scenario in `dir/scenarios` that names `reference` as its catalog.
fn scenario_naming(dir: &Path, reference: &str) -> PathBuf {
    std::fs::create_dir_all(dir.join("scenarios")).expect("dir");
    let text = edited(
        "catalog = \"paper-pmsm\"",
        &format!("catalog = \"{reference}\""),
    );
    write(&dir.join("scenarios"), "s.toml", &text)
}

#[test]
fn check_says_where_the_catalog_came_from() {
    let dir = tempfile::tempdir().expect("temp dir");
    let (_, catalog) = EMBEDDED_CATALOGS[0];
    std::fs::create_dir_all(dir.path().join("catalogs")).expect("dir");
    let sibling = write(&dir.path().join("catalogs"), "c.toml", catalog);
    let cases = [
        ("c.toml", "scenarios/c.toml (scenario.catalog)"),
        ("../catalogs/c.toml", "outside the scenario's directory"),
        (
            sibling.to_str().expect("utf-8"),
            "outside the scenario's directory",
        ),
    ];
    for (reference, says) in cases {
        let path = scenario_naming(dir.path(), reference);
        write(&dir.path().join("scenarios"), "c.toml", catalog);
        let out = servopt(&["check", path.to_str().expect("utf-8")]);
        let text = stdout(&out);
        assert!(out.status.success(), "{reference}: {}", stderr(&out));
        let from = text
            .lines()
            .find(|l| l.trim_start().starts_with("from "))
            .unwrap_or_else(|| panic!("no origin line in\n{text}"));
        assert!(from.contains(says), "{reference}: {from}");
    }
    let out = servopt(&["check"]);
    assert!(stdout(&out).contains("from embedded catalog \"paper-pmsm\""));
}

#[cfg(unix)]
#[test]
fn a_named_pipe_as_catalog_is_refused_not_waited_on() {
    let dir = tempfile::tempdir().expect("temp dir");
    let fifo = dir.path().join("scenarios").join("pipe.toml");
    let path = scenario_naming(dir.path(), "pipe.toml");
    let made = Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .expect("mkfifo runs");
    assert!(made.success());
    let checks = [
        vec!["check".to_string(), path.display().to_string()],
        vec![
            "check".to_string(),
            "--catalog".to_string(),
            fifo.display().to_string(),
        ],
        vec!["check".to_string(), fifo.display().to_string()],
    ];
    for args in checks {
        let mut child = Command::new(env!("CARGO_BIN_EXE_servopt"))
            .args(&args)
            .stdout(Stdio::null())
            .stderr(Stdio::piped())
            .spawn()
            .expect("spawn");
        let started = Instant::now();
        let status = loop {
            if let Some(status) = child.try_wait().expect("wait") {
                break status;
            }
            if started.elapsed() > Duration::from_secs(20) {
                let _ = child.kill();
                panic!("{args:?} blocked on the pipe");
            }
            std::thread::sleep(Duration::from_millis(20));
        };
        let out = child.wait_with_output().expect("output");
        let err = stderr(&out);
        assert_eq!(status.code(), Some(1), "{args:?}: {err}");
        assert!(err.contains("not a regular file"), "{args:?}: {err}");
    }
}

#[test]
fn a_directory_as_catalog_is_refused_at_the_key() {
    let dir = tempfile::tempdir().expect("temp dir");
    std::fs::create_dir_all(dir.path().join("scenarios").join("cat")).expect("dir");
    let path = scenario_naming(dir.path(), "cat");
    let out = servopt(&["check", path.to_str().expect("utf-8")]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    assert!(
        err.contains("scenario.catalog: ") && err.contains("a directory"),
        "{err}"
    );
}

// --- the engine's own guard (src/moo/engine.rs) ---

#[test]
fn the_engine_refuses_a_population_it_cannot_allocate() {
    use servopt::moo::testproblems::{Zdt, ZdtShape};
    use servopt::moo::{Config, MooError, Nsga2};
    let problem = Zdt::new(ZdtShape::Zdt1, 5);
    let config = Config {
        population: usize::MAX,
        generations: 1,
        threads: 1,
        ..Config::default()
    };
    let result = Nsga2::new(&problem, config);
    match result {
        Err(MooError::Config(message)) => assert!(message.contains("too large"), "{message}"),
        Err(other) => panic!("unexpected error {other}"),
        Ok(_) => panic!("a population of usize::MAX was allocated"),
    }
}

#[test]
fn errors_of_a_foreign_catalog_name_the_key_that_pulled_it_in() {
    let dir = tempfile::tempdir().expect("temp dir");
    let foreign = write(
        dir.path(),
        "os-release",
        "NAME=\"Debian\"\nVERSION_CODENAME=bookworm\n",
    );
    let path = scenario_naming(dir.path(), foreign.to_str().expect("utf-8"));
    let out = servopt(&["check", path.to_str().expect("utf-8")]);
    let err = stderr(&out);
    assert_eq!(out.status.code(), Some(1), "{err}");
    let lines: Vec<&str> = err.lines().collect();
    assert!(
        lines[0].starts_with(&format!("{}:", foreign.display())),
        "{err}"
    );
    let text = std::fs::read_to_string(&path).expect("scenario");
    let line = line_of(&text, "catalog = \"/");
    assert!(
        lines[1].starts_with(&format!("{}:{line}:11: scenario.catalog: ", path.display()))
            && lines[1].contains("outside the scenario's directory"),
        "{err}"
    );
}

/// A byte that is not UTF-8 (a flipped byte, a Latin-1 comment) is refused at its line and
/// column, in the scenario, in the catalog it names and in a design file alike.
#[test]
fn text_that_is_not_utf8_is_refused_at_its_line() {
    let dir = tempfile::tempdir().expect("temp dir");
    let line = line_of(DEFAULT_SCENARIO_TOML, "[task]");
    let mut bytes = DEFAULT_SCENARIO_TOML.as_bytes().to_vec();
    let at = DEFAULT_SCENARIO_TOML.find("[task]").expect("a task table");
    bytes.splice(at..at, *b"# caf\xe9\n");
    let path = dir.path().join("latin1.toml");
    std::fs::write(&path, &bytes).expect("writes");
    let o = servopt(&["check", path.to_str().expect("utf-8 path")]);
    assert_eq!(o.status.code(), Some(1));
    let expected = format!(
        "{}:{line}:6: <document>: expected UTF-8 text",
        path.display()
    );
    assert!(stderr(&o).contains(&expected), "{}", stderr(&o));

    let design = dir.path().join("x.design.toml");
    let mut text = std::fs::read(DESIGN).expect("the X* design");
    text.splice(0..0, *b"\xff\n");
    std::fs::write(&design, &text).expect("writes");
    let o = servopt(&["simulate", "--design", design.to_str().expect("utf-8 path")]);
    assert_eq!(o.status.code(), Some(1));
    let expected = format!("{}:1:1: <document>: expected UTF-8 text", design.display());
    assert!(stderr(&o).contains(&expected), "{}", stderr(&o));
}
