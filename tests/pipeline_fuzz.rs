//! Fuzzing that reaches the pipeline: the shipped scenario, catalog and design files and a
//! real checkpoint, mutated structurally (numbers set to extremes, keys dropped, renamed or
//! duplicated, arrays resized, tables removed, bytes flipped, files truncated), go through
//! the loaders, the pre-flight (`Evaluator::new`: inverse kinematics, plant scales), a
//! budgeted fast simulation, the design-file and checkpoint loaders, and the command line.
//!
//! The contract: every input is either refused with a located error (file and line) or runs
//! to a finite verdict (no NaN among the objectives and margins) within its budget, and
//! nothing panics.
//!
//! Cases per property: `SERVOPT_FUZZ_CASES` (default: a few dozen, so that CI stays within
//! a minute or two).

mod fuzz_common;

use std::panic::{catch_unwind, AssertUnwindSafe};
use std::path::{Path, PathBuf};
use std::sync::OnceLock;
use std::time::{Duration, Instant};

use fuzz_common::{apply, cases, mutation, servopt, Format, Mutation};
use proptest::prelude::*;
use servopt::design::file::load_design;
use servopt::design::problem::DesignProblem;
use servopt::design::{Evaluator, Outcome};
use servopt::moo::{Checkpoint, Nsga2, Problem};
use servopt::scenario::{self, ScenarioError, DEFAULT_SCENARIO_TOML, EMBEDDED_CATALOGS};
use servopt::sim::{Mode, RunEnd};

const CATALOG: &str = include_str!("../catalog/paper-pmsm.toml");
const XSTAR: &str = include_str!("../scenarios/paper-xstar.design.toml");
/// A feasible design that runs all 8 s (1,162 steps): what a budgeted run must get through.
const FEASIBLE: &str = include_str!("../benches/slowest-feasible.design.toml");

/// Steps a fuzzed fast run may take: enough for the feasible design to finish.
const STEP_BUDGET: usize = 3_000;
/// Wall time one library case may take on two busy cores, budgeted run included.
const CASE_TIME: Duration = Duration::from_secs(20);
/// Wall time one run of the binary may take before it is killed.
const RUN_TIME: Duration = Duration::from_secs(30);

/// One case's files in a fresh directory.
struct Case {
    dir: tempfile::TempDir,
}

impl Case {
    fn new() -> Case {
        Case {
            dir: tempfile::tempdir().expect("temp dir"),
        }
    }
    fn write(&self, name: &str, bytes: &[u8]) -> PathBuf {
        let path = self.dir.path().join(name);
        std::fs::write(&path, bytes).expect("writes the case file");
        path
    }
    fn path(&self) -> &Path {
        self.dir.path()
    }
}

fn lines(bytes: &[u8]) -> usize {
    bytes.iter().filter(|&&b| b == b'\n').count() + 1
}

/// The files a case read, with their line counts, for checking where errors point.
struct Sources(Vec<(String, usize)>);

impl Sources {
    fn new(files: &[(&Path, &[u8])]) -> Sources {
        let mut v: Vec<(String, usize)> = files
            .iter()
            .map(|(p, b)| (p.display().to_string(), lines(b)))
            .collect();
        for (name, text) in EMBEDDED_CATALOGS {
            v.push((
                format!("<embedded>/catalog/{name}.toml"),
                lines(text.as_bytes()),
            ));
        }
        Sources(v)
    }
}

/// A refusal must say where: every issue names one of the case's files and a line inside
/// it; a read error names the file it could not read.
fn assert_located(err: &ScenarioError, sources: &Sources) {
    if let ScenarioError::Read { path, .. } = err {
        let p = path.display().to_string();
        assert!(err.to_string().contains(&p), "unlocated read error: {err}");
        return;
    }
    assert!(
        !err.issues().is_empty(),
        "an invalid file with no issue: {err}"
    );
    for issue in err.issues() {
        let Some((_, n)) = sources.0.iter().find(|(f, _)| *f == issue.file) else {
            panic!("issue names a file the case did not read: {issue}");
        };
        assert!(
            issue.line >= 1 && issue.line <= *n && issue.column >= 1,
            "issue outside its file ({n} lines): {issue}"
        );
        assert!(
            !issue.key.is_empty() && !issue.message.is_empty(),
            "{issue}"
        );
    }
}

/// A finite verdict: objectives, margins and violation carry no NaN, the run kept its step
/// budget and its wall time.
fn assert_finite_verdict(o: &Outcome, elapsed: Duration) {
    let obj = o.objectives.as_array();
    assert!(obj.iter().all(|v| !v.is_nan()), "NaN objective: {obj:?}");
    for m in &o.margins {
        assert!(
            !(m.value.is_nan() || m.limit.is_nan() || m.margin.is_nan()),
            "NaN margin: {m:?}"
        );
    }
    assert!(!o.violation().is_nan() && !o.worst_margin().is_nan());
    assert!(
        o.steps <= STEP_BUDGET + 1,
        "{} steps over the budget",
        o.steps
    );
    assert!(elapsed < CASE_TIME, "one budgeted case took {elapsed:?}");
}

/// What one library case came to.
enum Verdict {
    Refused,
    /// The files loaded, but building the evaluator or the run refused them, with no file or
    /// line: an error `check` should have reported (#19 items 2-3; `check_valid_means_runs`).
    Unlocated(String),
    Ran(Outcome),
}

/// Load (scenario, catalog), pre-flight, then load `design` (written next to the scenario)
/// and run it, fast and budgeted. Panics (the property fails) on a broken contract.
fn pipeline(
    scenario_path: &Path,
    catalog: Option<&Path>,
    design: &[u8],
    sources: &Sources,
) -> Verdict {
    let start = Instant::now();
    let loaded = match scenario::load(Some(scenario_path), catalog) {
        Ok(l) => l,
        Err(e) => {
            assert_located(&e, sources);
            return Verdict::Refused;
        }
    };
    let mut s = loaded.scenario.clone();
    s.simulation.max_steps = s.simulation.max_steps.min(STEP_BUDGET);
    s.simulation.max_steps_infeasible = s.simulation.max_steps_infeasible.min(STEP_BUDGET);
    let mut ev = match Evaluator::new(&s, &loaded.catalog) {
        Ok(ev) => ev,
        Err(e) => return Verdict::Unlocated(format!("pre-flight: {e}")),
    };
    ev.budgeted = true;
    let design_path = scenario_path.with_file_name("design.toml");
    std::fs::write(&design_path, design).expect("writes the design");
    let design_sources = Sources::new(&[(&design_path, design)]);
    let (d, _) = match load_design(&design_path, &s, &loaded.catalog) {
        Ok(d) => d,
        Err(e) => {
            assert_located(&e, &design_sources);
            return Verdict::Refused;
        }
    };
    let outcome = match ev.evaluate(&d, Mode::Fast, None) {
        Ok(o) => o,
        Err(e) => return Verdict::Unlocated(format!("evaluation: {e}")),
    };
    assert_finite_verdict(&outcome, start.elapsed());
    Verdict::Ran(outcome)
}

/// Runs `f`, failing with the panic's message if it panics.
fn no_panic<T>(what: &str, f: impl FnOnce() -> T) -> T {
    match catch_unwind(AssertUnwindSafe(f)) {
        Ok(v) => v,
        Err(payload) => {
            let msg = payload
                .downcast_ref::<String>()
                .cloned()
                .or_else(|| payload.downcast_ref::<&str>().map(|s| s.to_string()))
                .unwrap_or_default();
            panic!("{what}: {msg}");
        }
    }
}

fn scenario_case(m: &Mutation) -> Option<(Case, PathBuf, Vec<u8>)> {
    let bytes = apply(DEFAULT_SCENARIO_TOML.as_bytes(), Format::Toml, m)?;
    let case = Case::new();
    let path = case.write("scenario.toml", &bytes);
    Some((case, path, bytes))
}

fn mutated_scenario(m: &Mutation) -> Option<Verdict> {
    let (_case, path, bytes) = scenario_case(m)?;
    let sources = Sources::new(&[(&path, &bytes)]);
    Some(no_panic("scenario pipeline", || {
        pipeline(&path, None, FEASIBLE.as_bytes(), &sources)
    }))
}

// ---------------------------------------------------------------------------------------------
// The loaders, the pre-flight and a budgeted run (the library)
// ---------------------------------------------------------------------------------------------

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(128)))]

    /// A mutated scenario is refused with a located error, or runs the feasible design to a
    /// finite verdict within its budget. (Files that load and then fail without a location are
    /// let through here; `check_valid_means_runs` forbids them.)
    #[test]
    fn scenario_mutations_reach_a_verdict(m in mutation()) {
        mutated_scenario(&m);
    }

    /// The same for a mutated catalog under the shipped scenario.
    #[test]
    fn catalog_mutations_reach_a_verdict(m in mutation()) {
        let Some(bytes) = apply(CATALOG.as_bytes(), Format::Toml, &m) else { return Ok(()) };
        let case = Case::new();
        let scen = case.write("scenario.toml", DEFAULT_SCENARIO_TOML.as_bytes());
        let cat = case.write("catalog.toml", &bytes);
        let sources = Sources::new(&[(&scen, DEFAULT_SCENARIO_TOML.as_bytes()), (&cat, &bytes)]);
        no_panic("catalog pipeline", || pipeline(&scen, Some(&cat), FEASIBLE.as_bytes(), &sources));
    }

    /// A mutated design file (X* or the feasible design with its provenance and records) is
    /// refused with the file and line, or runs to a finite verdict.
    #[test]
    fn design_file_mutations_reach_a_verdict(m in mutation(), feasible in any::<bool>()) {
        let original = if feasible { FEASIBLE } else { XSTAR };
        let Some(bytes) = apply(original.as_bytes(), Format::Toml, &m) else { return Ok(()) };
        let case = Case::new();
        let scen = case.write("scenario.toml", DEFAULT_SCENARIO_TOML.as_bytes());
        let sources = Sources::new(&[(&scen, DEFAULT_SCENARIO_TOML.as_bytes())]);
        let verdict = no_panic("design pipeline", || pipeline(&scen, None, &bytes, &sources));
        if let Verdict::Unlocated(e) = verdict {
            panic!("a design file the loader accepted fails: {e}");
        }
    }
}

/// The shipped files, parsed into trees and written back, still run: the harness's own
/// mutation machinery changes nothing by itself.
#[test]
fn unmutated_round_trip_runs() {
    for (name, text) in [("scenario", DEFAULT_SCENARIO_TOML), ("catalog", CATALOG)] {
        let tree = fuzz_common::parse_toml(text).expect("parses");
        let back = fuzz_common::write_toml(&tree).expect("writes back");
        let case = Case::new();
        let scen = case.write("scenario.toml", DEFAULT_SCENARIO_TOML.as_bytes());
        let path = case.write(&format!("{name}.toml"), back.as_bytes());
        let sources = Sources::new(&[(&path, back.as_bytes())]);
        let verdict = match name {
            "scenario" => pipeline(&path, None, FEASIBLE.as_bytes(), &sources),
            _ => pipeline(&scen, Some(&path), FEASIBLE.as_bytes(), &sources),
        };
        let Verdict::Ran(o) = verdict else {
            panic!("the round-tripped {name} does not run");
        };
        assert!(
            o.feasible() && o.end == RunEnd::Completed,
            "{name}: {:?}",
            o.end
        );
    }
}

/// The mutations reach every stage: over 80 fixed mutations of the scenario, some are
/// refused by the loader and some run to the end, so the properties above test the pipeline
/// and not only the parser.
#[test]
fn mutations_reach_every_stage() {
    use proptest::strategy::ValueTree;
    let mut runner = proptest::test_runner::TestRunner::deterministic();
    let (mut refused, mut preflight, mut ran, mut completed) = (0, 0, 0, 0);
    for _ in 0..80 {
        let m = mutation()
            .new_tree(&mut runner)
            .expect("a mutation")
            .current();
        match mutated_scenario(&m) {
            Some(Verdict::Refused) => refused += 1,
            Some(Verdict::Unlocated(_)) => preflight += 1,
            Some(Verdict::Ran(o)) => {
                ran += 1;
                completed += usize::from(o.end == RunEnd::Completed);
            }
            None => {}
        }
    }
    println!("refused {refused}, refused unlocated {preflight}, ran {ran} ({completed} to t_f)");
    assert!(
        refused >= 10 && ran >= 10 && completed >= 5,
        "{refused} {preflight} {ran} {completed}"
    );
}

/// The contract that `check`'s "valid" means "runs", and that a run reports only computed
/// numbers (#19 items 2 and 3), on the issue's own examples first, then on mutated scenarios
/// and catalogs: what `servopt check` calls valid passes the library's pre-flight and runs
/// (no unlocated refusal), and `servopt simulate` runs it within seconds to a verdict; what
/// `check` refuses it refuses at a file and line; and a run that ended early never reports an
/// energy or tracking of exactly 0.
#[test]
fn check_valid_means_runs() {
    // The issue's own examples first, then random mutations.
    let motor_17_flux = CATALOG.replacen(
        "flux_linkage_wb = 0.31\n",
        "flux_linkage_wb = 4294967296\n",
        1,
    );
    let known: [(&str, &str, Option<&str>); 5] = [
        ("p1_m = [0.0, -1.0, 0.5]", "p1_m = [10.0, -1.0, 0.5]", None),
        ("payload_scale = 1.0", "payload_scale = 1e308", None),
        ("final_time_s = 8.0 ", "final_time_s = 1e308 ", None),
        ("friction_scale = 1.0", "friction_scale = 1e15", None),
        (
            "catalog = \"paper-pmsm\"",
            "catalog = \"catalog.toml\"",
            Some(&motor_17_flux),
        ),
    ];
    for (from, to, catalog) in known {
        assert!(DEFAULT_SCENARIO_TOML.contains(from), "{from}");
        let scenario = DEFAULT_SCENARIO_TOML.replacen(from, to, 1);
        check_valid_means_runs_case(scenario.as_bytes(), catalog.map(str::as_bytes));
    }
    let own_catalog =
        DEFAULT_SCENARIO_TOML.replacen("catalog = \"paper-pmsm\"", "catalog = \"catalog.toml\"", 1);
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig::with_cases(cases(48)));
    runner
        .run(&(mutation(), any::<bool>()), |(m, in_catalog)| {
            if !in_catalog {
                if let Some(bytes) = apply(DEFAULT_SCENARIO_TOML.as_bytes(), Format::Toml, &m) {
                    check_valid_means_runs_case(&bytes, None);
                }
            } else if let Some(bytes) = apply(CATALOG.as_bytes(), Format::Toml, &m) {
                check_valid_means_runs_case(own_catalog.as_bytes(), Some(&bytes));
            }
            Ok(())
        })
        .unwrap();
}

fn check_valid_means_runs_case(bytes: &[u8], catalog: Option<&[u8]>) {
    let case = Case::new();
    let path = case.write("scenario.toml", bytes);
    let mut files: Vec<(PathBuf, &[u8])> = vec![(path.clone(), bytes)];
    if let Some(c) = catalog {
        files.push((case.write("catalog.toml", c), c));
    }
    let listed: Vec<(&Path, &[u8])> = files.iter().map(|(p, b)| (p.as_path(), *b)).collect();
    let sources = Sources::new(&listed);
    let verdict = no_panic("scenario pipeline", || {
        pipeline(&path, None, FEASIBLE.as_bytes(), &sources)
    });
    match &verdict {
        Verdict::Ran(o) if o.end != RunEnd::Completed => {
            let obj = o.objectives;
            assert!(
                obj.energy != 0.0 && obj.tracking != 0.0,
                "a run that ended early ({:?}) reports f1 = {}, f2 = {}",
                o.end,
                obj.energy,
                obj.tracking
            );
        }
        _ => {}
    }
    let design = case.write("xstar.design.toml", XSTAR.as_bytes());
    let arg = |p: &Path| p.display().to_string();
    let check = servopt(case.path(), &["check".into(), arg(&path)], RUN_TIME);
    assert!(
        check.status.is_some() && !check.panicked(),
        "check: {check:?}"
    );
    if check.code() == Some(0) {
        // "valid" means "runs": the pre-flight and the run accept what check accepted.
        if let Verdict::Unlocated(e) = &verdict {
            panic!("check calls the files valid, but they fail: {e}");
        }
        let sim = servopt(
            case.path(),
            &[
                "simulate".into(),
                arg(&path),
                "--design".into(),
                arg(&design),
            ],
            RUN_TIME,
        );
        assert!(
            sim.status.is_some(),
            "simulate of a valid scenario ran past {RUN_TIME:?}"
        );
        assert!(!sim.panicked(), "{sim:?}");
        // A mutated catalog may drop or rename a motor X* uses: the design, not the scenario,
        // is then refused, at its own file and line.
        let at_design = format!("{}:", arg(&design));
        let design_refused = sim.code() == Some(1)
            && sim.stderr.lines().any(|l| {
                l.strip_prefix(&at_design)
                    .is_some_and(|rest| rest.starts_with(|c: char| c.is_ascii_digit()))
            });
        assert!(
            matches!(sim.code(), Some(0 | 3)) || design_refused,
            "simulate of a scenario check calls valid: {sim:?}"
        );
        let nan = sim
            .stdout
            .split(|c: char| !c.is_ascii_alphanumeric())
            .any(|w| w.eq_ignore_ascii_case("nan"));
        assert!(!nan, "{}", sim.stdout);
    } else {
        let located = check.stderr.lines().any(|l| {
            files.iter().any(|(p, _)| {
                l.strip_prefix(&format!("{}:", arg(p)))
                    .is_some_and(|rest| rest.starts_with(|c: char| c.is_ascii_digit()))
            })
        });
        assert!(
            located,
            "check refused without a file and line: {}",
            check.stderr
        );
    }
}

// ---------------------------------------------------------------------------------------------
// Checkpoints
// ---------------------------------------------------------------------------------------------

/// A real checkpoint of the shipped scenario: `optimize` with a population of 8 for 2
/// generations, written once per test binary.
fn real_checkpoint() -> &'static [u8] {
    static BYTES: OnceLock<Vec<u8>> = OnceLock::new();
    BYTES.get_or_init(|| {
        let dir = tempfile::tempdir().expect("temp dir");
        let out = dir.path().join("run");
        let args: Vec<String> = [
            "optimize",
            "--population",
            "8",
            "--generations",
            "2",
            "--seed",
            "5",
            "--threads",
            "1",
            "--out",
        ]
        .iter()
        .map(|s| s.to_string())
        .chain([out.display().to_string()])
        .collect();
        let run = servopt(dir.path(), &args, Duration::from_secs(120));
        assert_eq!(run.code(), Some(0), "optimize: {run:?}");
        std::fs::read(out.join("checkpoint.json")).expect("optimize wrote a checkpoint")
    })
}

fn default_problem() -> &'static DesignProblem<'static> {
    static LOADED: OnceLock<scenario::Loaded> = OnceLock::new();
    static PROBLEM: OnceLock<DesignProblem<'static>> = OnceLock::new();
    let loaded = LOADED.get_or_init(|| scenario::load_default().expect("the default loads"));
    PROBLEM.get_or_init(|| {
        let ev = Evaluator::new(&loaded.scenario, &loaded.catalog).expect("pre-flight");
        DesignProblem::new(ev, Mode::Fast)
    })
}

/// What resuming from a (mutated) checkpoint came to.
enum Resumed {
    Refused,
    /// Accepted: each member's stored (objectives, constraints) and the re-evaluation of its
    /// decision vector.
    Accepted(Vec<(Vec<f64>, Vec<f64>, Vec<f64>, Vec<f64>)>),
}

/// Loads and resumes from `bytes`, then runs one generation. Panics on a broken contract.
fn resume(bytes: &[u8]) -> Resumed {
    let case = Case::new();
    let path = case.write("checkpoint.json", bytes);
    let cp = match Checkpoint::load(&path) {
        Ok(cp) => cp,
        Err(e) => {
            assert!(!e.to_string().is_empty());
            return Resumed::Refused;
        }
    };
    let problem = default_problem();
    let mut config = cp.config.clone();
    // Threads do not change the search; one keeps the harness's cost bounded.
    config.threads = 1;
    let mut engine = match Nsga2::resume(problem, config, cp) {
        Ok(e) => e,
        Err(e) => {
            assert!(!e.to_string().is_empty());
            return Resumed::Refused;
        }
    };
    let members = engine
        .population()
        .iter()
        .map(|ind| {
            let d = ind.design();
            let again = problem.evaluate(&d.x);
            (
                d.objectives.clone(),
                d.constraints.clone(),
                again.objectives,
                again.constraints,
            )
        })
        .collect();
    let start = Instant::now();
    match engine.step() {
        Ok(report) => assert!(
            !report.hypervolume.is_nan(),
            "a resumed generation reports a NaN hypervolume"
        ),
        Err(e) => assert!(!e.to_string().is_empty()),
    }
    assert!(
        start.elapsed() < CASE_TIME * 3,
        "one resumed generation took {:?}",
        start.elapsed()
    );
    Resumed::Accepted(members)
}

/// Stored and re-evaluated values agree, with non-finite values stored as the engine stores them.
fn same_evaluation(stored: &[f64], again: &[f64]) -> bool {
    stored.len() == again.len()
        && stored.iter().zip(again).all(|(s, a)| {
            s == a || (!a.is_finite() && s.abs() >= 1e300) || (!a.is_finite() && *s < 0.0)
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(64)))]

    /// A mutated checkpoint is refused, or resumes and runs a generation, without a panic.
    #[test]
    fn checkpoint_mutations_resume_or_refuse(m in mutation()) {
        let Some(bytes) = apply(real_checkpoint(), Format::Json, &m) else { return Ok(()) };
        no_panic("checkpoint resume", || resume(&bytes));
    }
}

/// The unmutated checkpoint resumes, and its members re-evaluate to what it stores (the
/// oracle of the tampering property below holds on honest input). The same content written
/// back by the harness (keys sorted) resumes alike, unless an integrity check over the
/// file's bytes refuses it.
#[test]
fn real_checkpoint_resumes_and_re_evaluates() {
    let tree = fuzz_common::parse_json(real_checkpoint()).expect("JSON");
    let rewritten = fuzz_common::write_json(&tree);
    for (bytes, must_resume) in [(real_checkpoint().to_vec(), true), (rewritten, false)] {
        let members = match resume(&bytes) {
            Resumed::Accepted(members) => members,
            Resumed::Refused if !must_resume => continue,
            Resumed::Refused => panic!("the real checkpoint is refused"),
        };
        assert_eq!(members.len(), 8);
        for (obj, con, obj2, con2) in &members {
            assert!(same_evaluation(obj, obj2) && same_evaluation(con, con2));
        }
    }
}

/// #19 item 6: a checkpoint that resumes carries the evaluations its members really have, so
/// an edit that fakes feasibility or objectives is refused (digest) or undone (re-evaluation).
#[test]
fn accepted_checkpoint_is_untampered() {
    let mut runner = proptest::test_runner::TestRunner::new(ProptestConfig::with_cases(cases(48)));
    runner
        .run(&mutation(), |m| {
            let Some(bytes) = apply(real_checkpoint(), Format::Json, &m) else {
                return Ok(());
            };
            if let Resumed::Accepted(members) = no_panic("checkpoint resume", || resume(&bytes)) {
                for (obj, con, obj2, con2) in &members {
                    prop_assert!(
                        same_evaluation(obj, obj2) && same_evaluation(con, con2),
                        "resumed member claims {obj:?} {con:?}, but evaluates to {obj2:?} {con2:?}"
                    );
                }
            }
            Ok(())
        })
        .unwrap();
}

// ---------------------------------------------------------------------------------------------
// The command line
// ---------------------------------------------------------------------------------------------

/// Files a command line may name, written into the case directory.
fn cli_files(case: &Case) -> Vec<String> {
    let scen = case.write("scenario.toml", DEFAULT_SCENARIO_TOML.as_bytes());
    let design = case.write("xstar.design.toml", XSTAR.as_bytes());
    let truncated = case.write("cut.design.toml", &XSTAR.as_bytes()[..XSTAR.len() / 2]);
    let binary = case.write("binary.toml", &[0xff, 0xfe, 0x00, b'=', 0x80]);
    [
        scen.display().to_string(),
        design.display().to_string(),
        truncated.display().to_string(),
        binary.display().to_string(),
        case.path().display().to_string(),
        case.path().join("missing.toml").display().to_string(),
        String::new(),
    ]
    .into()
}

/// A command line from pieces: a command, then flags with values that are odd, extreme or
/// plain wrong. Every `optimize` is kept to a few generations of a small population unless the
/// flag itself is the mutation.
fn command_line() -> impl Strategy<Value = (usize, Vec<(usize, usize)>)> {
    (
        0usize..6,
        prop::collection::vec((any::<usize>(), any::<usize>()), 0..4),
    )
}

const ODD_NUMBERS: &[&str] = &[
    "0",
    "1",
    "2",
    "-1",
    "abc",
    "",
    "1e3",
    "18446744073709551616",
    "4",
    "+3",
    "0x10",
    "3.5",
];

fn build_args(cmd: usize, flags: &[(usize, usize)], files: &[String]) -> Vec<String> {
    let file = |i: usize| files[i % files.len()].clone();
    let num = |i: usize| ODD_NUMBERS[i % ODD_NUMBERS.len()].to_string();
    let mut args: Vec<String> = Vec::new();
    match cmd {
        0 => {
            args.push("check".into());
            for &(a, b) in flags {
                match a % 3 {
                    0 => args.push(file(b)),
                    1 => args.extend(["--catalog".into(), file(b)]),
                    _ => args.push("--bogus".into()),
                }
            }
        }
        1 => {
            args.extend([
                "simulate".into(),
                "--design".into(),
                file(flags.first().map_or(1, |f| f.1)),
            ]);
            for &(a, b) in flags.iter().skip(1) {
                match a % 4 {
                    0 => args.extend(["--integrator".into(), ["fast", "bogus", ""][b % 3].into()]),
                    1 => args.push("--json".into()),
                    2 => args.extend(["--csv".into(), file(b)]),
                    _ => args.push(file(b)),
                }
            }
        }
        2 => {
            // Small by default; a mutated flag replaces its default.
            let mut population = "4".to_string();
            let mut generations = "1".to_string();
            let mut extra = Vec::new();
            for &(a, b) in flags {
                match a % 5 {
                    0 => population = num(b),
                    1 => generations = ["0", "1", "-1", "x", ""][b % 5].into(),
                    2 => extra.extend(["--seed".into(), num(b)]),
                    3 => {
                        extra.extend(["--threads".into(), ["0", "1", "2", "-3", "x"][b % 5].into()])
                    }
                    _ => extra.extend(["--resume".into(), file(b)]),
                }
            }
            args.extend(["optimize".into(), "--population".into(), population]);
            args.extend([
                "--generations".into(),
                generations,
                "--out".into(),
                "run".into(),
            ]);
            args.extend(extra);
        }
        3 => {
            args.push("robot".into());
            let qa = [
                "0,0,0",
                "1,2",
                "a,b,c",
                "1e308,0,0",
                "",
                "0,0,0,0",
                "-1e308,1e308,0",
                "0,,0",
            ];
            let motors = ["1,2,3", "0,0,0", "99,1,1", "x", "17,28,26"];
            for &(a, b) in flags {
                match a % 4 {
                    0 => args.extend(["--qa".into(), qa[b % qa.len()].into()]),
                    1 => args.extend(["--dqa".into(), qa[b % qa.len()].into()]),
                    2 => args.extend(["--motors".into(), motors[b % motors.len()].into()]),
                    _ => args.push("--json".into()),
                }
            }
        }
        4 => {
            args.extend([
                "report".into(),
                "--front".into(),
                file(flags.first().map_or(4, |f| f.1)),
            ]);
            args.extend(["--out".into(), "report".into()]);
        }
        _ => {
            let odd = [
                "frobnicate",
                "--version",
                "--help",
                "check --help",
                "-x",
                "simulate",
            ];
            for &(_, b) in flags.iter().take(1) {
                args.extend(odd[b % odd.len()].split(' ').map(String::from));
            }
            args.push("--no-such-flag".into());
        }
    }
    args
}

/// A run of the binary ends in time, without a panic; a refusal says something on stderr.
fn assert_cli_contract(args: &[String], run: &fuzz_common::Run) {
    assert!(
        run.status.is_some(),
        "servopt {args:?} ran past {RUN_TIME:?}"
    );
    assert!(!run.panicked(), "servopt {args:?} panicked: {}", run.stderr);
    if run.code() != Some(0) && run.code() != Some(3) {
        assert!(
            !run.stderr.trim().is_empty(),
            "servopt {args:?} failed silently"
        );
    }
    assert!(
        !run.stdout.contains("NaN"),
        "servopt {args:?} printed NaN:\n{}",
        run.stdout
    );
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(cases(32)))]

    /// Odd command lines end in time, without a panic, and a refusal says why.
    #[test]
    fn command_line_mutations_end_cleanly((cmd, flags) in command_line()) {
        let case = Case::new();
        let files = cli_files(&case);
        let args = build_args(cmd, &flags, &files);
        let run = servopt(case.path(), &args, RUN_TIME);
        assert_cli_contract(&args, &run);
    }
}

/// #19 item 1: sizes a request implies are estimated before anything is allocated, and what
/// cannot fit is refused with a message; threads are capped. Each line must end within seconds
/// without a panic or an abort.
#[test]
fn extreme_sizes_are_refused_in_time() {
    let case = Case::new();
    let mut tiny_interval =
        DEFAULT_SCENARIO_TOML.replace("output_interval_s = 0.002", "output_interval_s = 1e-7");
    tiny_interval.push('\n');
    let scen = case.write("tiny-interval.toml", tiny_interval.as_bytes());
    let design = case.write("xstar.design.toml", XSTAR.as_bytes());
    let lines: Vec<Vec<String>> = vec![
        "optimize --population 9223372036854775807 --generations 1 --out a"
            .split(' ')
            .map(String::from)
            .collect(),
        "optimize --population 100000000 --generations 1 --out b"
            .split(' ')
            .map(String::from)
            .collect(),
        "optimize --population 8 --generations 1 --threads 5000 --out c"
            .split(' ')
            .map(String::from)
            .collect(),
        vec![
            "simulate".into(),
            scen.display().to_string(),
            "--design".into(),
            design.display().to_string(),
            "--csv".into(),
            "out.csv".into(),
        ],
    ];
    for args in &lines {
        let run = servopt(case.path(), args, RUN_TIME);
        assert_cli_contract(args, &run);
        // An abort (SIGABRT on a failed allocation) has no exit code.
        assert!(run.code().is_some(), "servopt {args:?} was killed: {run:?}");
    }
}

/// #19 item 8: non-finite coordinates are refused, not printed as NaN tables.
#[test]
fn non_finite_input_is_refused() {
    let case = Case::new();
    for qa in ["nan,0,0", "inf,0,0", "0,-inf,0", "0,0,NaN"] {
        let args: Vec<String> = vec!["robot".into(), "--qa".into(), qa.into()];
        let run = servopt(case.path(), &args, RUN_TIME);
        assert_cli_contract(&args, &run);
        assert_ne!(
            run.code(),
            Some(0),
            "robot --qa {qa} was accepted:\n{}",
            run.stdout
        );
    }
}
