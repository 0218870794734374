//! Snapshots of every view, rendered from an app driven by events alone (no threads, no
//! terminal), at the smallest supported size and a common larger one.

mod tui_common;

use ratatui::crossterm::event::KeyCode;
use ratatui::symbols::Marker;
use servopt::tui::app::View;
use servopt::tui::worker;
use servopt::tui::{Effect, Event};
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

/// On a short terminal the keys scroll: the last line comes into view, and a key other than
/// the scroll keys closes the overlay.
#[test]
fn help_overlay_scrolls_at_80x24() {
    let mut app = front_app(80, 24);
    app.handle(ch('?'));
    assert!(!render(&app).contains("infeasible"));
    for _ in 0..3 {
        app.handle(press(KeyCode::PageDown));
    }
    let screen = render(&app);
    assert!(screen.contains("infeasible"), "{screen}");
    assert!(screen.contains("Esc  Backspace"), "{screen}");
    insta::assert_snapshot!(screen);
    app.handle(ch('x'));
    assert!(!app.help);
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

fn keys(app: &mut servopt::tui::App, keys: &str) {
    for c in keys.chars() {
        app.handle(ch(c));
    }
}

#[test]
fn zoomed_signals_120x40() {
    let mut app = design_app(120, 40);
    keys(&mut app, "+++");
    let screen = render(&app);
    assert!(screen.contains("0–1.0 s"), "the window is the first second");
    insta::assert_snapshot!(screen);
}

#[test]
fn zoomed_signals_80x24() {
    let mut app = design_app(80, 24);
    // A signal key brings the signals pane into view in the compact layout.
    keys(&mut app, "++++]");
    let screen = render(&app);
    assert!(
        screen.contains("0.25–0.75 s"),
        "zoomed to 0.5 s, panned by half of it"
    );
    insta::assert_snapshot!(screen);
}

#[test]
fn full_height_current_plot_120x40() {
    let mut app = design_app(120, 40);
    keys(&mut app, "j+z");
    let screen = render(&app);
    assert!(
        screen.contains("q:i_q d:i_d"),
        "the current plot, with its legend"
    );
    assert!(screen.contains("I_max"), "its limit, named");
    insta::assert_snapshot!(screen);
    app.handle(press(KeyCode::Esc));
    assert_eq!(
        app.view,
        View::Design,
        "Esc leaves the full-height plot first"
    );
    assert!(!app.signals.full);
}

/// Without colour and with the dot marker the phases still differ: by their letters.
#[test]
fn full_height_phases_80x24_no_color_dot_marker() {
    let mut app = design_app(80, 24);
    app.theme = servopt::tui::Theme { color: false };
    app.marker = Marker::Dot;
    keys(&mut app, "jjz");
    let screen = render(&app);
    for tag in ["a:v_a", "b:v_b", "c:v_c"] {
        assert!(screen.contains(tag), "legend {tag}");
    }
    insta::assert_snapshot!(screen);
}

#[test]
fn torque_speed_120x40() {
    let mut app = design_app(120, 40);
    keys(&mut app, "v");
    let screen = render(&app);
    assert!(screen.contains("T_rms") && screen.contains("corner"));
    insta::assert_snapshot!(screen);
}

#[test]
fn torque_speed_80x24() {
    let mut app = design_app(80, 24);
    keys(&mut app, "v");
    insta::assert_snapshot!(render(&app));
}

/// The front of the compare fixtures' designs, `c` pressed, and each re-simulation it asked
/// for run for real and delivered.
fn compare_app(width: u16, height: u16) -> servopt::tui::App {
    let loaded = loaded();
    let designs: Vec<_> = COMPARE_MOTORS
        .iter()
        .map(|m| example_with_motor(&loaded, m))
        .collect();
    let report = real_report(&loaded, &designs, 12);
    let mut app = app_with(loaded.clone(), width, height, true);
    app.handle(Event::Report {
        run: 0,
        report: Box::new(report),
    });
    let effects = app.handle(ch('c'));
    assert_eq!(app.view, View::Compare);
    let n = app.compare.as_ref().map_or(0, |c| c.entries.len());
    assert!(n >= 2, "the selection beside S1, S2 and the knee: {n}");
    assert_eq!(effects.len(), n, "one re-simulation per design");
    for effect in effects {
        let Effect::Simulate { request, design } = effect else {
            panic!("unexpected {effect:?}");
        };
        let result = worker::simulate(&loaded, &design).map(Box::new);
        app.handle(Event::Simulated { request, result });
    }
    app
}

#[test]
fn compare_sheet_and_overlay_120x40() {
    let mut app = compare_app(120, 40);
    let sheet = render(&app);
    assert!(!sheet.contains("simulating"), "every design re-simulated");
    app.handle(press(KeyCode::Tab));
    let overlay = render(&app);
    insta::assert_snapshot!("compare_sheet_120x40", sheet);
    insta::assert_snapshot!("compare_overlay_120x40", overlay);
}

#[test]
fn compare_sheet_and_overlay_80x24() {
    let mut app = compare_app(80, 24);
    let sheet = render(&app);
    keys(&mut app, "jjjjj");
    let scrolled = render(&app);
    // A zoom key shows the overlaid signals.
    keys(&mut app, "++");
    let overlay = render(&app);
    insta::assert_snapshot!("compare_sheet_80x24", sheet);
    insta::assert_snapshot!("compare_sheet_80x24_scrolled", scrolled);
    insta::assert_snapshot!("compare_overlay_80x24_zoomed", overlay);
}
