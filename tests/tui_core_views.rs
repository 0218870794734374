//! Snapshots of the pins list and the filter dialog, at 120x40 and 80x24.

mod tui_common;

use ratatui::crossterm::event::KeyCode;
use tui_common::*;

fn pinned_app(width: u16, height: u16) -> servopt::tui::App {
    let mut app = app_with_report(width, height, synthetic_report(57, 24, false));
    for key in ['n', 'b', 's', 'b', 't', 'b'] {
        app.handle(ch(key));
    }
    // The knee leaves the front: the list says so.
    let mut next = synthetic_report(58, 24, false);
    let knee = app.pins[0].number();
    next.front.retain(|d| d.id != knee);
    app.handle(servopt::tui::Event::Report {
        run: 0,
        report: Box::new(next),
    });
    app.handle(ch('B'));
    app.handle(press(KeyCode::Down));
    app
}

fn filter_app(width: u16, height: u16) -> servopt::tui::App {
    let mut app = app_with_report(width, height, synthetic_report(57, 24, false));
    app.handle(ch('f'));
    for c in "2e6".chars() {
        app.handle(ch(c));
    }
    app.handle(press(KeyCode::Tab));
    app.handle(press(KeyCode::Tab));
    for c in "90".chars() {
        app.handle(ch(c));
    }
    app
}

#[test]
fn pins_list_120x40() {
    insta::assert_snapshot!(render(&pinned_app(120, 40)));
}

#[test]
fn pins_list_80x24() {
    insta::assert_snapshot!(render(&pinned_app(80, 24)));
}

#[test]
fn filter_dialog_120x40() {
    insta::assert_snapshot!(render(&filter_app(120, 40)));
}

#[test]
fn filter_dialog_80x24() {
    insta::assert_snapshot!(render(&filter_app(80, 24)));
}

#[test]
fn filtered_front_80x24() {
    let mut app = filter_app(80, 24);
    app.handle(press(KeyCode::Enter));
    insta::assert_snapshot!(render(&app));
}
