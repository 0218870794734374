//! The optimizer worker: reports every generation into the channel, ends with `RunEnded`,
//! and a cancelled run stops after its generation without a word.

mod tui_common;

use std::sync::mpsc;
use std::time::Duration;

use servopt::moo::Config;
use servopt::tui::worker::{thin, Optimizer};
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
