//! The pre-flight every command runs before it works, and `check` runs to say "valid".
//!
//! Loading validates each value on its own ([`crate::scenario`]). What a scenario implies as a
//! whole is checked here, once, for `check`, `optimize`, `simulate` and the explorer alike:
//!
//! - the evaluator can be built: P1 and P2 are reachable (inverse kinematics), the plant with
//!   its `[plant]` scales can be modelled, every catalog motor can be mounted on every
//!   actuator (69)-(72);
//! - the sizes a run implies fit in memory: the population (with the command line's
//!   `--population`), the history of `--generations`, and the time series that `simulate
//!   --csv` and the explorer's design view record (`task.final_time_s` /
//!   `simulation.output_interval_s` samples). The budget is the kernel's `MemAvailable`
//!   (`/proc/meminfo`), or [`FALLBACK_MEMORY`] where that cannot be read. The estimates are
//!   deliberately generous, so what they accept fits;
//! - `--threads` beyond [`THREADS_PER_CORE`] times the cores is capped, with a warning: more
//!   threads than cores only add hand-offs (5000 threads made a sub-second run take 79 s).
//!
//! Problems in a file are reported at its key and line, as loading reports them.

use crate::design::constraints::{limit_margin_count, Constraint};
use crate::design::decision::GAIN_FAMILIES;
use crate::design::evaluate::{DesignError, Evaluator};
use crate::design::problem::Overrides;
use crate::model::motor_inertial;
use crate::scenario::ranges::num;
use crate::scenario::{Checked, Issue, Scenario, ScenarioError, Segment, Task, Waypoint};
use crate::sim::motion::CycleError;

/// Memory budget where `/proc/meminfo` cannot be read (not Linux, or a sandbox).
pub const FALLBACK_MEMORY: u64 = 4 << 30;
/// `--threads` is capped at this many threads per core.
pub const THREADS_PER_CORE: usize = 4;

/// Bytes per f64 held in memory, plus its share of a `Vec`'s header and allocator overhead,
/// rounded up.
const BYTES_PER_VALUE: u64 = 8;
const BYTES_PER_VEC: u64 = 48;
/// Bytes one number takes in a JSON checkpoint or a CSV row ("-1.2345678901234567e-100,").
const BYTES_PER_TEXT_NUMBER: u64 = 25;
/// One history row (generation, evaluations, feasible, hypervolume, front size) in memory and
/// as a CSV line.
const BYTES_PER_HISTORY_ROW: u64 = 160;
/// Signals per joint in a time series (q, e, qdot, i_q, i_d, v_q, v_d, v_abc, i_abc, T_m, tau).
const TRACE_SIGNALS_PER_JOINT: u64 = 15;

/// What a command asks for beyond the scenario.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct Request {
    /// The command line's `--population`, `--generations`, `--threads`.
    pub overrides: Overrides,
}

/// What the pre-flight found acceptable, with its estimates.
#[derive(Debug, Clone, PartialEq)]
pub struct Cleared {
    /// Warnings to show the user (a capped thread count).
    pub warnings: Vec<String>,
    /// The thread count the run will use, after the cap (`None`: one per core).
    pub threads: Option<usize>,
    pub estimate: Estimate,
}

/// Sizes a run implies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Estimate {
    pub population: usize,
    pub generations: usize,
    /// population x (generations + 1), saturating.
    pub evaluations: u128,
    /// Bytes of the search: population, offspring, ranking, checkpoint text.
    pub search_bytes: u128,
    /// Samples of one time series, and the bytes of one per load case (in memory and as
    /// CSV): `simulate --csv` writes, and the explorer's design view holds, one per case.
    pub trace_samples: u128,
    pub trace_bytes: u128,
    /// The memory the estimates were held against, and where it came from.
    pub memory: u64,
    pub memory_source: &'static str,
}

/// Why a run cannot start.
#[derive(Debug, thiserror::Error)]
pub enum PreflightError {
    /// A problem in the scenario or catalog file, located.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A command-line value that cannot be honoured.
    #[error("{}", .0.join("; "))]
    Request(Vec<String>),
}

/// Runs the pre-flight of a command (`check` passes the default request).
pub fn preflight(checked: &Checked, request: &Request) -> Result<Cleared, PreflightError> {
    let mut issues = Vec::new();
    // the run's length: the resolved cycle's (moves timed by their limits included)
    let duration = match Evaluator::new(&checked.loaded.scenario, &checked.loaded.catalog) {
        Ok(evaluator) => evaluator.longest_duration(),
        Err(e) => {
            issues.push(evaluator_issue(checked, &e));
            checked.loaded.scenario.task.duration()
        }
    };
    issues.extend(mounting_issues(checked));
    let (memory, memory_source) = memory_budget();
    let estimate = estimate(checked, request, duration, memory, memory_source);
    let mut flags = Vec::new();
    size_problems(checked, request, &estimate, &mut issues, &mut flags);
    if !flags.is_empty() {
        return Err(PreflightError::Request(flags));
    }
    if !issues.is_empty() {
        return Err(ScenarioError::Invalid(issues).into());
    }
    let (threads, warnings) = threads(request.overrides.threads);
    Ok(Cleared {
        warnings,
        threads,
        estimate,
    })
}

/// The largest thread count a run uses: [`THREADS_PER_CORE`] per core.
pub fn thread_cap() -> usize {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    THREADS_PER_CORE * cores
}

fn threads(requested: Option<usize>) -> (Option<usize>, Vec<String>) {
    let cap = thread_cap();
    match requested {
        Some(t) if t > cap => {
            let warning = format!(
                "--threads {t}: using {cap} ({THREADS_PER_CORE} per core); more threads than that only slow the run down"
            );
            (Some(cap), vec![warning])
        }
        other => (other, Vec::new()),
    }
}

/// The evaluator's refusal, at the key that causes it.
fn evaluator_issue(checked: &Checked, e: &DesignError) -> Issue {
    let task = &checked.loaded.scenario.task;
    let (key, message) = match e {
        DesignError::Cycle(error) => cycle_issue(task, error),
        DesignError::Plant(error) => (
            "plant.payload_scale".to_string(),
            format!(
                "expected a payload scale the plant model can take, found {}: {error}",
                num(checked.loaded.scenario.plant.payload_scale)
            ),
        ),
        other => (
            "robot".to_string(),
            format!("expected a mechanism the model can build: {other}"),
        ),
    };
    checked.scenario_issue(&key, message)
}

/// A cycle's refusal at the key of its waypoint or move.
fn cycle_issue(task: &Task, e: &CycleError) -> (String, String) {
    match e {
        CycleError::Waypoint { waypoint, message } => {
            let (key, seed) = match (task.legacy, *waypoint) {
                (true, 0) => ("p1_m".to_string(), "task.ik_seed_p1_rad".to_string()),
                (true, _) => ("p2_m".to_string(), "task.ik_seed_p2_rad".to_string()),
                (false, 0) => ("start.tcp_m".to_string(), "its seed_rad".to_string()),
                (false, w) => (
                    format!("segments[{}].move.tcp_m", w - 1),
                    "its seed_rad or the previous waypoint".to_string(),
                ),
            };
            let key = format!("{}.{key}", task.key);
            let target = match waypoint_of(task, *waypoint) {
                Some(Waypoint::Pose { tcp, .. }) => format!("{tcp:?} m"),
                _ => "the waypoint".to_string(),
            };
            let message = format!(
                "expected a point the robot reaches (inverse kinematics from {seed}), found {target}: {message}"
            );
            (key, message)
        }
        CycleError::TooShort {
            segment,
            joint,
            needed,
            duration,
        } => (
            format!("{}.segments[{segment}].duration_s", task.key),
            format!(
                "expected a duration the move's limits can meet, found {} s: joint {} needs {} s within its v_max/a_max/j_max",
                num(*duration),
                joint + 1,
                num(*needed)
            ),
        ),
    }
}

fn waypoint_of(task: &Task, i: usize) -> Option<&Waypoint> {
    if i == 0 {
        return Some(&task.start);
    }
    match task.segments.get(i - 1)? {
        Segment::Move(m) => Some(&m.to),
        _ => None,
    }
}

/// Every catalog motor must mount on every actuator: the search may pick any of them.
fn mounting_issues(checked: &Checked) -> Vec<Issue> {
    let s = &checked.loaded.scenario;
    let mut out = Vec::new();
    for (i, m) in checked.loaded.catalog.motors.iter().enumerate() {
        for a in &s.actuators {
            if let Err(e) = motor_inertial(m, &a.mount, s.motor_body) {
                let message = format!("expected a motor body that mounts on {}: {e}", a.name);
                out.push(checked.catalog_issue(&format!("motors[{i}]"), message));
                break;
            }
        }
    }
    out
}

fn estimate(
    checked: &Checked,
    request: &Request,
    duration: f64,
    memory: u64,
    memory_source: &'static str,
) -> Estimate {
    let s = &checked.loaded.scenario;
    let o = &request.overrides;
    let population = o.population.unwrap_or(s.optimizer.population);
    let generations = o.generations.unwrap_or(s.optimizer.generations);
    let n_a = s.actuators.len() as u128;
    let samples = (duration / s.simulation.output_interval).floor();
    // +2: the sample at t = 0 and the one at t_f; a ratio past u128 saturates
    let trace_samples = if samples.is_finite() {
        samples as u128 + 2
    } else {
        u128::MAX
    };
    let per_sample = (1 + TRACE_SIGNALS_PER_JOINT as u128 * n_a)
        * u128::from(BYTES_PER_VALUE + BYTES_PER_TEXT_NUMBER);
    let cases = s.cases.len().max(1) as u128;
    Estimate {
        population,
        generations,
        evaluations: (population as u128).saturating_mul(generations as u128 + 1),
        search_bytes: (population as u128).saturating_mul(bytes_per_individual(s)),
        trace_samples,
        trace_bytes: trace_samples
            .saturating_mul(per_sample)
            .saturating_mul(cases),
        memory,
        memory_source,
    }
}

/// Memory of one member of the search. The engine holds the population and as many offspring
/// (genome, decision vector, objectives, constraints, each a `Vec`), ranks both together, and
/// writes the population as JSON text into each checkpoint. The decision vector holds a motor
/// gene and the gains per joint and a reducer gene per joint that chooses one; the constraint
/// vector the paper's margins per joint, the joint-limit margins and the completion.
fn bytes_per_individual(s: &Scenario) -> u128 {
    let n_a = s.actuators.len();
    let reducer_genes = s
        .actuators
        .iter()
        .filter(|a| !a.reducer_choices.is_empty())
        .count();
    let variables = (n_a * (1 + GAIN_FAMILIES.len()) + reducer_genes) as u64;
    let objectives = 3;
    let constraints = (n_a * Constraint::ALL.len() + limit_margin_count(s) + 1) as u64;
    let values = 2 * variables + objectives + constraints;
    let member = 4 * BYTES_PER_VEC + BYTES_PER_VALUE * (values + 1);
    let ranking = BYTES_PER_VALUE * (objectives + 4);
    let duplicate_key = BYTES_PER_VEC + BYTES_PER_VALUE * variables;
    let checkpoint = BYTES_PER_TEXT_NUMBER * values;
    u128::from(2 * (member + ranking) + duplicate_key + checkpoint)
}

/// Sizes that do not fit, as located issues (scenario values) or flag messages (overrides).
fn size_problems(
    checked: &Checked,
    request: &Request,
    e: &Estimate,
    issues: &mut Vec<Issue>,
    flags: &mut Vec<String>,
) {
    let memory = u128::from(e.memory);
    let budget = format!(
        "{} of memory available ({})",
        bytes(memory),
        e.memory_source
    );
    let o = &request.overrides;
    // a value from the command line is reported as its flag, one from the file at its key
    let mut report = |flag: Option<(&str, usize)>, key: &str, message: String| match flag {
        Some((name, v)) => flags.push(format!("{name} {v}: {message}")),
        None => issues.push(checked.scenario_issue(key, message)),
    };
    if e.search_bytes > memory {
        let per = bytes_per_individual(&checked.loaded.scenario);
        let message = format!(
            "expected a population that fits in memory, found {}, which needs about {}, more than the {budget}; at most {} fit",
            e.population,
            bytes(e.search_bytes),
            memory / per
        );
        let flag = o.population.map(|v| ("--population", v));
        report(flag, "optimizer.population", message);
    }
    let history = (e.generations as u128 + 1).saturating_mul(u128::from(BYTES_PER_HISTORY_ROW));
    if history > memory {
        let message = format!(
            "expected a number of generations whose history fits in memory, found {}, which needs about {}, more than the {budget}; at most {} fit",
            e.generations,
            bytes(history),
            memory / u128::from(BYTES_PER_HISTORY_ROW) - 1
        );
        let flag = o.generations.map(|v| ("--generations", v));
        report(flag, "optimizer.generations", message);
    }
    if e.trace_bytes > memory {
        let s = &checked.loaded.scenario;
        let fit = e.trace_bytes.div_ceil(memory).max(1) as f64;
        let message = format!(
            "expected a sample interval whose time series fits in memory, found {} s: {} samples over task.final_time_s = {} s need about {}, more than the {budget}; an interval of at least {} s fits",
            num(s.simulation.output_interval),
            e.trace_samples,
            num(s.task.duration()),
            bytes(e.trace_bytes),
            num(round_up(s.simulation.output_interval * fit))
        );
        report(None, "simulation.output_interval_s", message);
    }
}

/// Up to two significant digits, rounded away from zero: a suggestion that surely fits.
fn round_up(x: f64) -> f64 {
    let exponent = x.abs().log10().floor() as i32 - 1;
    // powers of ten are exact as integers: divide by them, never multiply by 10^-k
    if exponent >= 0 {
        let unit = 10f64.powi(exponent);
        (x / unit).ceil() * unit
    } else {
        let scale = 10f64.powi(-exponent);
        (x * scale).ceil() / scale
    }
}

/// "2.5 GB", "12 MB", "900 kB".
pub fn bytes(b: u128) -> String {
    let b = b as f64;
    match b {
        _ if b >= 1e15 => format!("{b:.1e} bytes"),
        _ if b >= 1e12 => format!("{:.1} TB", b / 1e12),
        _ if b >= 1e9 => format!("{:.1} GB", b / 1e9),
        _ if b >= 1e6 => format!("{:.1} MB", b / 1e6),
        _ => format!("{:.0} kB", (b / 1e3).ceil()),
    }
}

/// `MemAvailable` of /proc/meminfo, or the fallback.
fn memory_budget() -> (u64, &'static str) {
    let available = std::fs::read_to_string("/proc/meminfo")
        .ok()
        .and_then(|text| mem_available(&text));
    match available {
        Some(b) => (b, "MemAvailable in /proc/meminfo"),
        None => (FALLBACK_MEMORY, "fixed budget; /proc/meminfo unreadable"),
    }
}

/// Bytes of the `MemAvailable:  123456 kB` line.
fn mem_available(meminfo: &str) -> Option<u64> {
    let line = meminfo.lines().find(|l| l.starts_with("MemAvailable:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    kb.checked_mul(1024)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn reads_mem_available() {
        let text = "MemTotal:       32000000 kB\nMemFree: 1000 kB\nMemAvailable:   22615296 kB\n";
        assert_eq!(mem_available(text), Some(22_615_296 * 1024));
        assert_eq!(mem_available("MemTotal: 1 kB\n"), None);
    }

    fn ur10() -> Scenario {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ur10.toml");
        crate::scenario::load(Some(&path), None).unwrap().scenario
    }

    #[test]
    fn a_member_costs_kilobytes() {
        // 3 joints: 21 variables, 3 objectives, 3 x 10 + 1 constraints
        let paper = crate::scenario::load_default().unwrap().scenario;
        let b = bytes_per_individual(&paper);
        assert!((1_000..20_000).contains(&b), "{b}");
    }

    /// Each joint-limit margin is one more constraint per member: the six-axis example's
    /// URDF limits (position, speed, effort on six joints) cost exactly their values.
    #[test]
    fn the_estimate_counts_joint_limit_margins() {
        let with = ur10();
        let limits = limit_margin_count(&with) as u128;
        assert!(limits >= 12, "the example's URDF sets limits: {limits}");
        let mut without = with.clone();
        for link in &mut without.robot.links {
            link.joint.limits = None;
        }
        assert_eq!(limit_margin_count(&without), 0);
        let per_value = u128::from(2 * BYTES_PER_VALUE + BYTES_PER_TEXT_NUMBER);
        assert_eq!(
            bytes_per_individual(&with) - bytes_per_individual(&without),
            limits * per_value
        );
    }

    /// A scenario with load cases records one time series per case.
    #[test]
    fn the_trace_estimate_grows_with_the_cases() {
        let dir = tempfile::tempdir().unwrap();
        let path = dir.path().join("cases.toml");
        let cases_text = "\n[[cases]]\nname = \"nominal\"\nweight = 2.0\n\n[[cases]]\n\
                          name = \"heavy\"\nweight = 1.0\nfriction_scale = 1.5\n\n[[cases]]\n\
                          name = \"sagging bus\"\nweight = 1.0\nbus_voltage_scale = 0.8\n";
        let text = format!("{}{cases_text}", crate::scenario::DEFAULT_SCENARIO_TOML);
        std::fs::write(&path, text).unwrap();
        let checked = crate::scenario::load_checked(Some(&path), None).unwrap();
        let cases = checked.loaded.scenario.cases.len() as u128;
        assert_eq!(cases, 3);
        let request = Request::default();
        let e = estimate(&checked, &request, 8.0, 1 << 30, "test");
        let mut one = checked.clone();
        one.loaded.scenario.cases.truncate(1);
        let single = estimate(&one, &request, 8.0, 1 << 30, "test");
        assert_eq!(e.trace_bytes, single.trace_bytes * cases);
    }

    #[test]
    fn caps_threads_with_a_warning() {
        let cap = thread_cap();
        assert_eq!(threads(Some(cap)), (Some(cap), vec![]));
        let (t, w) = threads(Some(cap + 1));
        assert_eq!(t, Some(cap));
        assert!(w[0].contains(&format!("using {cap}")), "{w:?}");
        assert_eq!(threads(None), (None, vec![]));
    }

    #[test]
    fn formats_sizes() {
        assert_eq!(bytes(29_000_000_000), "29.0 GB");
        assert_eq!(bytes(1_500), "2 kB");
        assert_eq!(bytes(u128::MAX), "3.4e38 bytes");
        assert_eq!(round_up(6.000000000000001e-4), 6.1e-4);
        assert_eq!(round_up(0.0123), 0.013);
    }
}
