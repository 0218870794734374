//! Frame time of the explorer, each frame a full redraw into a 120x40 `TestBackend` with a
//! 100-design front: the front view, the compare view of 4 re-simulated designs (sheet and
//! overlaid signals) and the torque-speed view. Goal: each well under 5 ms, so that redrawing
//! on every report or key never lags.

#[path = "../tests/tui_common/mod.rs"]
mod tui_common;

use criterion::{criterion_group, criterion_main, Criterion};
use ratatui::backend::TestBackend;
use ratatui::Terminal;
use servopt::tui::app::{Inspect, View};
use servopt::tui::compare::Compare;
use servopt::tui::signals::Content;
use servopt::tui::App;

fn front_app() -> App {
    tui_common::app_with_report(120, 40, tui_common::synthetic_report(57, 100, false))
}

fn bench_frame(c: &mut Criterion, name: &str, app: &App) {
    let Ok(mut terminal) = Terminal::new(TestBackend::new(120, 40));
    c.bench_function(name, |b| {
        b.iter(|| {
            // A full redraw each time: clear, so that the diff against the last frame does not
            // shrink the work.
            let _ = terminal.clear();
            let _ = terminal.draw(|frame| servopt::tui::render::draw(frame, app));
        })
    });
}

fn front_view(c: &mut Criterion) {
    bench_frame(c, "front_view_120x40_100_designs", &front_app());
}

/// The 100-design front with 4 designs compared, `focus` the sheet (0) or the signals (1).
fn compare_app(focus: usize) -> App {
    let mut app = front_app();
    let entries = tui_common::compare_entries(&app.loaded, 4);
    let mut compare = Compare::new(entries);
    compare.focus = focus;
    app.compare = Some(compare);
    app.view = View::Compare;
    app
}

fn compare_view(c: &mut Criterion) {
    bench_frame(c, "compare_sheet_120x40_4_designs", &compare_app(0));
    bench_frame(c, "compare_signals_120x40_4_designs", &compare_app(1));
    let mut app = compare_app(1);
    app.signals.content = Content::TorqueSpeed;
    bench_frame(c, "compare_torque_speed_120x40_4_designs", &app);
}

fn torque_speed_view(c: &mut Criterion) {
    let mut app = front_app();
    let mut entries = tui_common::compare_entries(&app.loaded, 1);
    let e = entries.remove(0);
    let Some(entry) = app.selected_entry().cloned() else {
        return;
    };
    app.inspect = Some(Inspect {
        request: 0,
        entry,
        design: e.design,
        generation: 57,
        id: 1,
        sim: e.sim,
    });
    app.view = View::Design;
    bench_frame(c, "design_signals_120x40", &app);
    app.signals.content = Content::TorqueSpeed;
    bench_frame(c, "torque_speed_view_120x40", &app);
}

criterion_group!(benches, front_view, compare_view, torque_speed_view);
criterion_main!(benches);
