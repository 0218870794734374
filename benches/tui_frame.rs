//! Frame time of the explorer: rendering the front view of a 100-design front into a
//! 120x40 `TestBackend`. Goal: well under 5 ms, so that redrawing on every report or key
//! never lags.

#[path = "../tests/tui_common/mod.rs"]
mod tui_common;

use criterion::{criterion_group, criterion_main, Criterion};
use ratatui::backend::TestBackend;
use ratatui::Terminal;

fn front_view(c: &mut Criterion) {
    let app = tui_common::app_with_report(120, 40, tui_common::synthetic_report(57, 100, false));
    let Ok(mut terminal) = Terminal::new(TestBackend::new(120, 40));
    c.bench_function("front_view_120x40_100_designs", |b| {
        b.iter(|| {
            // A full redraw each time: clear, so that the diff against the last frame does not
            // shrink the work.
            let _ = terminal.clear();
            let _ = terminal.draw(|frame| servopt::tui::render::draw(frame, &app));
        })
    });
}

criterion_group!(benches, front_view);
criterion_main!(benches);
