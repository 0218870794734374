//! Snapshots of the explorer on the shipped six-axis example (scenarios/ur10.toml with its
//! design file), re-simulated for real: the joint pages of the per-joint tables, the URDF's
//! joint-limit rows among the margins, and the compare sheet paging over joints. Like the
//! paper case's snapshots, these are golden outputs of the whole pipeline: review a diff in
//! their numbers as a physics change.

mod tui_common;

use std::path::Path;
use std::sync::Arc;

use ratatui::crossterm::event::KeyCode;
use servopt::design::file::parse_design;
use servopt::design::Design;
use servopt::scenario::Loaded;
use servopt::tui::app::View;
use servopt::tui::{worker, App, Effect, Event};
use tui_common::*;

fn ur10() -> Arc<Loaded> {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ur10.toml");
    Arc::new(servopt::scenario::load(Some(&path), None).expect("the six-axis example loads"))
}

fn shipped_design(loaded: &Loaded) -> Design {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("scenarios/ur10.design.toml");
    let text = std::fs::read_to_string(path).expect("the shipped design");
    parse_design(&text, "ur10.design.toml", &loaded.scenario, &loaded.catalog)
        .expect("the shipped design parses")
        .0
}

/// The shipped design, then the same with the next heavier motor on the wrist joints
/// (J4-J6) and with the base motor on J2, so the compare sheet has differing columns.
fn designs(loaded: &Loaded) -> Vec<Design> {
    let shipped = shipped_design(loaded);
    let mut wrist = shipped.clone();
    let heavier = loaded
        .catalog
        .motors
        .iter()
        .position(|m| m.id == "kollmorgen-tbm2g-07608c")
        .expect("a catalog motor");
    wrist.motors[3..].iter_mut().for_each(|m| *m = heavier);
    let mut base = shipped.clone();
    base.motors[1] = shipped.motors[0];
    vec![shipped, wrist, base]
}

fn front_app(width: u16, height: u16) -> (Arc<Loaded>, App) {
    let loaded = ur10();
    let report = real_report(&loaded, &designs(&loaded), 20);
    let mut app = app_with(loaded.clone(), width, height, true);
    app.handle(Event::Report {
        run: 0,
        report: Box::new(report),
    });
    (loaded, app)
}

/// Runs every re-simulation the effects ask for and delivers it.
fn deliver(app: &mut App, loaded: &Loaded, effects: Vec<Effect>) {
    for effect in effects {
        if let Effect::Simulate { request, design } = effect {
            let result = worker::simulate(loaded, &design).map(Box::new);
            app.handle(Event::Simulated { request, result });
        }
    }
}

/// The design view of the front's first row (the shipped design, re-simulated).
fn design_app(width: u16, height: u16) -> App {
    let (loaded, mut app) = front_app(width, height);
    app.handle(press(KeyCode::Home));
    let effects = app.handle(press(KeyCode::Enter));
    assert_eq!(app.view, View::Design);
    deliver(&mut app, &loaded, effects);
    app
}

fn keys(app: &mut App, keys: &str) {
    for c in keys.chars() {
        app.handle(ch(c));
    }
}

#[test]
fn six_axis_front_view() {
    let (_, app) = front_app(120, 40);
    let wide = render(&app);
    assert!(
        wide.contains("09413c"),
        "short motor ids where full ones do not fit: {wide}"
    );
    insta::assert_snapshot!("six_axis_front_120x40", wide);
    let (_, app) = front_app(80, 24);
    insta::assert_snapshot!("six_axis_front_80x24", render(&app));
}

#[test]
fn six_axis_design_view_120x40() {
    let mut app = design_app(120, 40);
    let first = render(&app);
    for row in [
        "joint_position limit",
        "joint_speed limit",
        "joint_effort limit",
    ] {
        assert!(first.contains(row), "margin row {row}:\n{first}");
    }
    assert!(first.contains("J6"), "{first}");
    // The wrist: the tables page to the joints that hold J4.
    keys(&mut app, "lll");
    let wrist = render(&app);
    assert!(wrist.contains("joint J4 of 6"), "{wrist}");
    insta::assert_snapshot!("six_axis_design_120x40", first);
    insta::assert_snapshot!("six_axis_design_120x40_j4", wrist);
}

#[test]
fn six_axis_design_view_80x24_panes() {
    let mut app = design_app(80, 24);
    let summary = render(&app);
    app.handle(press(KeyCode::Tab));
    keys(&mut app, "lllll");
    let signals = render(&app);
    assert!(signals.contains("joint J6 of 6"), "{signals}");
    keys(&mut app, "v");
    let torque_speed = render(&app);
    app.handle(press(KeyCode::Tab));
    let margins = render(&app);
    assert!(
        margins.contains("J5-J6 of 6"),
        "the margins page: {margins}"
    );
    assert!(margins.contains("joint_effort limit"), "{margins}");
    keys(&mut app, "hhhh");
    let first_page = render(&app);
    assert!(first_page.contains("J1-J4 of 6"), "{first_page}");
    insta::assert_snapshot!("six_axis_design_80x24_summary", summary);
    insta::assert_snapshot!("six_axis_design_80x24_signals_j6", signals);
    insta::assert_snapshot!("six_axis_design_80x24_torque_speed_j6", torque_speed);
    insta::assert_snapshot!("six_axis_design_80x24_margins_j5_j6", margins);
    insta::assert_snapshot!("six_axis_design_80x24_margins_j1_j4", first_page);
}

fn compare_app(width: u16, height: u16) -> App {
    let (loaded, mut app) = front_app(width, height);
    // from the top row (the selection starts at the knee), pin all three
    keys(&mut app, "kkbjbjb");
    let effects = app.handle(ch('c'));
    assert_eq!(app.view, View::Compare);
    assert_eq!(app.compare.as_ref().map(|c| c.entries.len()), Some(3));
    deliver(&mut app, &loaded, effects);
    app
}

#[test]
fn six_axis_compare_pages_over_joints() {
    let mut app = compare_app(120, 40);
    let first = render(&app);
    assert!(first.contains("J1-J3 of 6"), "{first}");
    assert!(first.contains("joint_position limit"), "{first}");
    assert!(
        !first.contains("Kp,q J4"),
        "the gains of the first page only"
    );
    app.handle(press(KeyCode::Right));
    app.handle(press(KeyCode::Right));
    app.handle(press(KeyCode::Right));
    let second = render(&app);
    assert!(second.contains("J4-J6 of 6"), "{second}");
    assert!(second.contains("J4 "), "{second}");
    insta::assert_snapshot!("six_axis_compare_120x40_j1_j3", first);
    insta::assert_snapshot!("six_axis_compare_120x40_j4_j6", second);
    let mut app = compare_app(80, 24);
    keys(&mut app, "lll");
    // Down to the paged motor rows.
    keys(&mut app, &"j".repeat(16));
    insta::assert_snapshot!("six_axis_compare_80x24_j4_j6", render(&app));
}
