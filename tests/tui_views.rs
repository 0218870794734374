//! Snapshots of every view, rendered from an app driven by events alone (no threads, no
//! terminal), at the smallest supported size and a common larger one.

mod tui_common;

use ratatui::crossterm::event::KeyCode;
use servopt::tui::worker;
use servopt::tui::Event;
use tui_common::*;

fn front_app(width: u16, height: u16) -> servopt::tui::App {
    app_with_report(width, height, synthetic_report(57, 24, false))
}

#[test]
fn front_view_80x24() {
    insta::assert_snapshot!(render(&front_app(80, 24)));
}

#[test]
fn front_view_120x40() {
    insta::assert_snapshot!(render(&front_app(120, 40)));
}

#[test]
fn front_table_sorted_by_weight_descending() {
    let mut app = front_app(120, 40);
    app.handle(ch('3'));
    app.handle(ch('3'));
    insta::assert_snapshot!(render(&app));
}

#[test]
fn front_view_80x24_shows_the_focused_projection() {
    let mut app = front_app(80, 24);
    for _ in 0..3 {
        app.handle(press(KeyCode::Tab));
    }
    app.handle(ch('l'));
    insta::assert_snapshot!(render(&app));
}

#[test]
fn no_feasible_design_yet_80x24() {
    insta::assert_snapshot!(render(&app_with_report(
        80,
        24,
        synthetic_report(3, 10, true)
    )));
}

#[test]
fn no_feasible_design_yet_120x40() {
    insta::assert_snapshot!(render(&app_with_report(
        120,
        40,
        synthetic_report(3, 10, true)
    )));
}

#[test]
fn waiting_for_the_first_generation() {
    insta::assert_snapshot!(render(&app(80, 24)));
}

#[test]
fn help_overlay_80x24() {
    let mut app = front_app(80, 24);
    app.handle(ch('?'));
    insta::assert_snapshot!(render(&app));
}

#[test]
fn help_overlay_120x40() {
    let mut app = front_app(120, 40);
    app.handle(ch('?'));
    insta::assert_snapshot!(render(&app));
}

#[test]
fn export_prompt() {
    let mut app = front_app(80, 24);
    app.handle(ch('e'));
    insta::assert_snapshot!(render(&app));
}

/// The app with the example design opened and its real re-simulation delivered.
/// The design view after a real re-simulation: these snapshots are golden outputs of the
/// whole pipeline, so a change to the model or the integrator changes their numbers and
/// plots. Review such a diff as a physics change, then accept it.
fn design_app(width: u16, height: u16) -> servopt::tui::App {
    let loaded = loaded();
    let design = example_design(&loaded);
    let report = real_report(&loaded, std::slice::from_ref(&design), 12);
    let mut app = app_with(loaded.clone(), width, height, true);
    app.handle(Event::Report {
        run: 0,
        report: Box::new(report),
    });
    app.handle(press(KeyCode::Enter));
    let result = worker::simulate(&loaded, &design).map(Box::new);
    app.handle(Event::Simulated { request: 0, result });
    app
}

#[test]
fn design_view_120x40() {
    insta::assert_snapshot!(render(&design_app(120, 40)));
}

#[test]
fn design_view_80x24_summary_signals_margins() {
    let mut app = design_app(80, 24);
    let summary = render(&app);
    app.handle(press(KeyCode::Tab));
    app.handle(ch('l'));
    let signals = render(&app);
    app.handle(press(KeyCode::Tab));
    let margins = render(&app);
    insta::assert_snapshot!("design_view_80x24_summary", summary);
    insta::assert_snapshot!("design_view_80x24_signals_j2", signals);
    insta::assert_snapshot!("design_view_80x24_margins", margins);
}

#[test]
fn design_view_while_simulating() {
    let mut app = front_app(120, 40);
    app.handle(press(KeyCode::Enter));
    for _ in 0..3 {
        app.handle(Event::Tick);
    }
    insta::assert_snapshot!(render(&app));
}
