//! The optimizer worker: reports every generation into the channel, ends with `RunEnded`,
//! and a cancelled run stops after its generation without a word.

mod tui_common;

use std::sync::mpsc;
use std::time::Duration;

use servopt::moo::Config;
use servopt::tui::worker::{thin, Optimizer, Persist};
use servopt::tui::Event;

fn small_config(generations: usize) -> Config {
    Config {
        population: 8,
        generations,
        seed: 3,
        threads: 1,
        ..Config::default()
    }
}

const PATIENCE: Duration = Duration::from_secs(60);

#[test]
fn a_run_reports_each_generation_then_ends() {
    let (tx, rx) = mpsc::channel();
    let optimizer = Optimizer::spawn(tui_common::loaded(), small_config(2), 5, tx).expect("spawns");
    let mut generations = Vec::new();
    loop {
        match rx.recv_timeout(PATIENCE).expect("the worker reports") {
            Event::Report { run, report } => {
                assert_eq!(run, 5);
                generations.push(report.generation);
            }
            Event::RunEnded { run, error } => {
                assert_eq!((run, error), (5, None));
                break;
            }
            other => panic!("unexpected {other:?}"),
        }
    }
    assert_eq!(generations, vec![0, 1, 2]);
    optimizer.stop();
}

#[test]
fn a_paused_run_waits_and_a_stopped_one_says_nothing_more() {
    let (tx, rx) = mpsc::channel();
    let optimizer =
        Optimizer::spawn(tui_common::loaded(), small_config(1000), 0, tx).expect("spawns");
    optimizer.pause();
    assert!(
        matches!(rx.recv_timeout(PATIENCE), Ok(Event::Report { .. })),
        "generation 0"
    );
    // At most the generation that was under way when the pause came follows.
    let mut more = 0;
    while let Ok(Event::Report { .. }) = rx.recv_timeout(Duration::from_millis(500)) {
        more += 1;
    }
    assert!(more <= 1, "{more} more reports while paused");
    optimizer.resume();
    assert!(matches!(
        rx.recv_timeout(PATIENCE),
        Ok(Event::Report { .. })
    ));
    optimizer.stop();
    while let Ok(event) = rx.try_recv() {
        assert!(
            matches!(event, Event::Report { .. }),
            "no RunEnded after a stop"
        );
    }
}

#[test]
fn thinning_keeps_the_ends_and_at_most_about_max_samples() {
    let loaded = tui_common::loaded();
    let design = tui_common::example_design(&loaded);
    let sim = servopt::tui::worker::simulate(&loaded, &design).expect("simulates");
    let t = &sim.trace.t;
    assert!(t.len() <= servopt::tui::worker::PLOT_SAMPLES + 1);
    assert_eq!(t.first(), Some(&0.0));
    let again = thin(&sim.trace, 10);
    assert_eq!(again.t.last(), t.last());
    assert!(again.t.len() <= 11);
    assert_eq!(again.joints[0].e.len(), again.t.len());
}

/// Reports until one of generation `at` or later; the last report and whether it was saved.
fn until_generation(rx: &mpsc::Receiver<Event>, at: usize) -> servopt::moo::GenerationReport {
    loop {
        match rx.recv_timeout(PATIENCE).expect("the worker reports") {
            Event::Report { report, .. } if report.generation >= at => return *report,
            Event::RunEnded { error, .. } => panic!("the run ended: {error:?}"),
            _ => {}
        }
    }
}

/// Explore, pin, quit; then resume: the same front, the same pins, the whole history.
#[test]
fn a_quit_run_resumes_with_its_front_and_pins() {
    use servopt::design::run_dir::{self, Intent, RunDir};
    use servopt::tui::pins;
    use std::sync::Arc;

    let loaded = tui_common::loaded();
    let tmp = tempfile::tempdir().expect("temp dir");
    let path = tmp.path().join("run");
    let dir = Arc::new(RunDir::open(&path, Intent::New).expect("a run directory"));
    let (tx, rx) = mpsc::channel();
    let persist = Persist {
        resume: None,
        dir: Some(dir.clone()),
    };
    let optimizer =
        Optimizer::spawn_with(loaded.clone(), small_config(1000), 0, tx, persist).expect("spawns");
    let mut app = tui_common::app(120, 40);
    app.run_dir = Some(path.clone());
    let report = until_generation(&rx, 3);
    app.handle(Event::Report {
        run: 0,
        report: Box::new(report.clone()),
    });
    // Pin S1 and the row below it, as a user would, and save the pins as the shell does
    // (not S1 and the knee: early in a run they can be the same design, and a second `b`
    // on it unpins it).
    let mut saved_pins = None;
    for key in ['s', 'b', 'j', 'b'] {
        for effect in app.handle(tui_common::ch(key)) {
            if let servopt::tui::Effect::SavePins(text) = effect {
                saved_pins = Some(text);
            }
        }
    }
    let text = saved_pins.expect("pinning saves the pins");
    dir.write(run_dir::PINS, text.as_bytes())
        .expect("writes pins");
    optimizer.stop();
    let (mut last, mut saved) = (Some(report), None);
    while let Ok(event) = rx.try_recv() {
        match event {
            Event::Report { report, .. } => last = Some(*report),
            Event::Saved {
                generation, result, ..
            } => {
                assert_eq!(result, Ok(()));
                saved = Some(generation);
            }
            other => panic!("unexpected {other:?}"),
        }
    }
    let last = last.expect("a last report");
    assert_eq!(
        saved,
        Some(last.generation),
        "saved as last shown, on the way out"
    );
    drop(dir);
    assert!(
        !path.join(run_dir::LOCK).exists(),
        "the lock goes with the run"
    );

    // --resume: the directory, its checkpoint and its pins.
    let dir = Arc::new(RunDir::open(&path, Intent::Resume).expect("resumable"));
    let cp = run_dir::load_checkpoint(&path).expect("a checkpoint");
    assert_eq!(
        cp.history.len(),
        last.generation + 1,
        "every generation from 0"
    );
    let text = std::fs::read_to_string(path.join(run_dir::PINS)).expect("pins.toml");
    let pins = pins::from_toml(&text, "pins.toml", &loaded).expect("pins load");
    assert_eq!(pins, app.pins, "the same pins, with their data");
    assert_eq!(pins.len(), 2);
    let (tx, rx) = mpsc::channel();
    let persist = Persist {
        resume: Some(Box::new(cp)),
        dir: Some(dir),
    };
    let resumed =
        Optimizer::spawn_with(loaded, small_config(1000), 1, tx, persist).expect("spawns");
    resumed.pause();
    let mut history = None;
    let first = loop {
        match rx.recv_timeout(PATIENCE).expect("reports") {
            Event::History { hypervolume, .. } => history = Some(hypervolume),
            Event::Report { report, .. } => break *report,
            other => panic!("unexpected {other:?}"),
        }
    };
    resumed.stop();
    assert_eq!(first.generation, last.generation);
    assert_eq!(first.front, last.front, "the same front, ids included");
    assert_eq!(history.map(|h| h.len()), Some(last.generation + 1));
    let front = std::fs::read_to_string(path.join(run_dir::FRONT_TOML)).expect("front.toml");
    for d in &last.front {
        assert!(
            front.contains(&format!("id = \"e{}\"", d.id)),
            "e{} in front.toml",
            d.id
        );
    }
}

/// `q` at population 3000: the run stops between two evaluations, whether it is drawing its
/// initial population or in the middle of a generation.
#[test]
fn a_large_run_stops_within_a_fraction_of_a_second() {
    let config = Config {
        population: 3000,
        generations: 1000,
        seed: 3,
        threads: 2,
        ..Config::default()
    };
    let (tx, rx) = mpsc::channel();
    let optimizer = Optimizer::spawn(tui_common::loaded(), config.clone(), 0, tx).expect("spawns");
    std::thread::sleep(Duration::from_millis(300));
    let t = std::time::Instant::now();
    optimizer.stop();
    let initial = t.elapsed();
    assert!(
        rx.try_recv().is_err(),
        "stopped before generation 0 was complete"
    );
    let (tx, rx) = mpsc::channel();
    let optimizer = Optimizer::spawn(tui_common::loaded(), config, 0, tx).expect("spawns");
    until_generation(&rx, 0);
    std::thread::sleep(Duration::from_millis(300));
    let t = std::time::Instant::now();
    optimizer.stop();
    let during = t.elapsed();
    eprintln!("stop took {initial:?} in the initial population, {during:?} in generation 1");
    // 200 ms is the aim on an idle machine; a shared one may be several times slower.
    assert!(initial < Duration::from_secs(1), "{initial:?}");
    assert!(during < Duration::from_secs(1), "{during:?}");
}

/// `explore --front DIR --follow`: a run saved by `optimize` is shown, then shown again as
/// its writer saves later generations.
#[test]
fn a_followed_run_is_reloaded_as_it_is_written() {
    use std::process::Command;
    use std::sync::atomic::AtomicBool;
    use std::sync::Arc;

    let tmp = tempfile::tempdir().expect("temp dir");
    let dir = tmp.path().join("run");
    let optimize = |extra: &[&str]| {
        let o = Command::new(env!("CARGO_BIN_EXE_servopt"))
            .args(["optimize", "--seed", "5", "--population", "12", "--out"])
            .arg(&dir)
            .args(extra)
            .output()
            .expect("runs");
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    };
    optimize(&["--generations", "2"]);
    let stop = Arc::new(AtomicBool::new(false));
    let (tx, rx) = mpsc::channel();
    let watcher =
        servopt::tui::worker::watch(tui_common::loaded(), dir.clone(), true, tx, stop.clone())
            .expect("watches");
    let first = until_generation(&rx, 2);
    assert_eq!(first.generation, 2);
    optimize(&[
        "--generations",
        "4",
        "--resume",
        dir.to_str().expect("utf-8"),
    ]);
    // Each load of a finished run also says it has ended; the watcher goes on regardless.
    let later = loop {
        match rx.recv_timeout(PATIENCE).expect("reloads") {
            Event::Report { report, .. } if report.generation >= 4 => break *report,
            Event::RunEnded { error: Some(e), .. } => panic!("{e}"),
            _ => {}
        }
    };
    assert_eq!(later.generation, 4);
    stop.store(true, std::sync::atomic::Ordering::SeqCst);
    watcher.join().expect("the watcher ends");
    // The browsed front is the one optimize wrote: the same ids as its front.csv.
    let csv = std::fs::read_to_string(dir.join("front.csv")).expect("front.csv");
    for d in &later.front {
        assert!(
            csv.contains(&format!("\ne{},", d.id)),
            "e{} in front.csv",
            d.id
        );
    }
}
