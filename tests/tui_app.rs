//! The explorer's state machine: events in, effects out, no threads.

mod tui_common;

use std::path::PathBuf;

use ratatui::crossterm::event::{
    KeyCode, KeyEvent, KeyEventKind, KeyModifiers, MouseButton, MouseEvent, MouseEventKind,
};
use ratatui::style::Color;
use servopt::tui::app::{RunState, View};
use servopt::tui::event::ExportError;
use servopt::tui::layout::{self, PROJECTIONS};
use servopt::tui::{Effect, Event};
use tui_common::*;

fn front_app() -> servopt::tui::App {
    app_with_report(120, 40, synthetic_report(5, 24, false))
}

fn selected_objectives(app: &servopt::tui::App) -> [f64; 3] {
    app.selected_entry().expect("a selection").objectives
}

#[test]
fn start_asks_for_run_zero_with_the_seed() {
    let app = app(80, 24);
    assert_eq!(app.start(), vec![Effect::StartRun { run: 0, seed: 7 }]);
}

#[test]
fn key_releases_do_nothing() {
    let mut app = front_app();
    let release = KeyEvent::new_with_kind(
        KeyCode::Char('q'),
        KeyModifiers::NONE,
        KeyEventKind::Release,
    );
    assert!(app.handle(Event::Key(release)).is_empty());
}

#[test]
fn q_ctrl_c_and_sigterm_quit() {
    let mut app = front_app();
    assert_eq!(app.handle(ch('q')), vec![Effect::Quit]);
    let ctrl_c = Event::Key(KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL));
    assert_eq!(app.handle(ctrl_c), vec![Effect::Quit]);
    assert_eq!(app.handle(Event::Terminate), vec![Effect::Quit]);
}

#[test]
fn space_pauses_and_resumes() {
    let mut app = front_app();
    assert_eq!(app.handle(ch(' ')), vec![Effect::Pause]);
    assert_eq!(app.run.state, RunState::Paused);
    assert_eq!(app.handle(ch(' ')), vec![Effect::Resume]);
    assert_eq!(app.run.state, RunState::Running);
}

#[test]
fn restart_takes_the_next_seed_and_ignores_the_old_run() {
    let mut app = front_app();
    assert_eq!(
        app.handle(ch('r')),
        vec![Effect::StartRun { run: 1, seed: 8 }]
    );
    assert!(app.front.is_none());
    app.handle(Event::Report {
        run: 0,
        report: Box::new(synthetic_report(6, 24, false)),
    });
    assert!(
        app.front.is_none(),
        "a report of the cancelled run is stale"
    );
    app.handle(Event::RunEnded {
        run: 1,
        error: None,
    });
    assert_eq!(app.run.state, RunState::Finished);
}

#[test]
fn status_counts_evaluations_per_second_and_keeps_the_hypervolume_trend() {
    let mut app = front_app();
    app.handle(Event::Report {
        run: 0,
        report: Box::new(synthetic_report(6, 24, false)),
    });
    // 100 new evaluations in 0.125 s.
    assert_eq!(app.run.rate, Some(800.0));
    assert_eq!(app.run.hypervolume, vec![0.8125, 0.8125]);
}

#[test]
fn picks_select_least_energy_least_tracking_and_the_knee() {
    let mut app = front_app();
    let front = app.front.clone().expect("a front");
    let min = |k: usize| {
        front
            .entries
            .iter()
            .map(|e| e.objectives[k])
            .fold(f64::INFINITY, f64::min)
    };
    app.handle(ch('s'));
    assert_eq!(selected_objectives(&app)[0], min(0));
    app.handle(ch('t'));
    assert_eq!(selected_objectives(&app)[1], min(1));
    app.handle(ch('n'));
    assert_eq!(app.selected(), front.picks.knee);
}

#[test]
fn sorting_and_moving_through_the_table() {
    let mut app = front_app();
    app.handle(ch('2'));
    app.handle(press(KeyCode::Home));
    let first = selected_objectives(&app)[1];
    app.handle(ch('j'));
    assert!(selected_objectives(&app)[1] >= first);
    app.handle(ch('2'));
    app.handle(press(KeyCode::Home));
    let front = app.front.as_ref().expect("a front");
    let largest = front
        .entries
        .iter()
        .map(|e| e.objectives[1])
        .fold(0.0, f64::max);
    assert_eq!(selected_objectives(&app)[1], largest);
}

#[test]
fn arrows_in_a_plot_move_along_its_axes() {
    let mut app = front_app();
    app.handle(press(KeyCode::Tab)); // f1-f2
    app.handle(ch('s'));
    let before = selected_objectives(&app)[0];
    app.handle(press(KeyCode::Right));
    assert!(selected_objectives(&app)[0] > before);
    app.handle(press(KeyCode::Left));
    assert_eq!(selected_objectives(&app)[0], before);
}

#[test]
fn the_selection_follows_its_design_into_the_next_generation() {
    let mut app = front_app();
    app.handle(ch('t'));
    let x = app.selected_entry().expect("selection").x.clone();
    let mut next = synthetic_report(6, 24, false);
    next.front.reverse();
    app.handle(Event::Report {
        run: 0,
        report: Box::new(next),
    });
    assert_eq!(app.selected_entry().expect("selection").x, x);
}

#[test]
fn a_click_on_a_plot_selects_the_nearest_design() {
    let mut app = front_app();
    let front = app.front.clone().expect("a front");
    let l = layout::front(app.size, 0);
    let (projection, rect) = l.plots[0];
    let canvas = layout::plot(layout::inner(rect)).canvas;
    let (a, b) = PROJECTIONS[projection];
    let target = front.picks.s2.expect("S2");
    let ([x0, x1], [y0, y1]) = (front.scales[a].bounds(), front.scales[b].bounds());
    let col = (front.plot_value(target, a) - x0) / (x1 - x0) * f64::from(canvas.width);
    let row = (y1 - front.plot_value(target, b)) / (y1 - y0) * f64::from(canvas.height);
    let click = MouseEvent {
        kind: MouseEventKind::Down(MouseButton::Left),
        column: canvas.x + col as u16,
        row: canvas.y + row as u16,
        modifiers: KeyModifiers::NONE,
    };
    app.handle(Event::Mouse(click));
    assert_eq!(app.selected(), Some(target));
    assert_eq!(app.front_focus, 1);
}

#[test]
fn enter_opens_the_design_and_asks_for_a_simulation_then_esc_returns() {
    let mut app = front_app();
    let effects = app.handle(press(KeyCode::Enter));
    assert!(matches!(
        effects.as_slice(),
        [Effect::Simulate { request: 0, .. }]
    ));
    assert_eq!(app.view, View::Design);
    assert!(app.animating());
    app.handle(Event::Simulated {
        request: 0,
        result: Err("boom".into()),
    });
    assert!(!app.animating());
    app.handle(press(KeyCode::Esc));
    assert_eq!(app.view, View::Front);
}

#[test]
fn export_prompt_defaults_to_the_design_id_and_is_editable() {
    let mut app = front_app();
    app.handle(ch('e'));
    let prompt = app.prompt.clone().expect("a prompt");
    let id = app.selected_entry().expect("selection").id;
    assert_eq!(prompt.path, format!("design-e{id}.toml"));
    for _ in 0..5 {
        app.handle(press(KeyCode::Backspace));
    }
    for c in "-q.toml".chars() {
        app.handle(ch(c)); // 'q' types, it does not quit
    }
    let effects = app.handle(press(KeyCode::Enter));
    let [Effect::Export {
        path,
        seed,
        target,
        overwrite: false,
    }] = effects.as_slice()
    else {
        panic!("expected one export, got {effects:?}");
    };
    assert_eq!(path, &PathBuf::from(format!("design-e{id}-q.toml")));
    assert_eq!((*seed, target.generation, target.id), (7, 5, id));
    app.handle(Event::Exported {
        path: path.clone(),
        result: Err(ExportError::Failed("disk full".into())),
    });
    assert!(app
        .message
        .as_ref()
        .is_some_and(|m| m.error && m.text.contains("disk full")));
}

#[test]
fn mouse_capture_toggles() {
    let mut app = front_app();
    assert_eq!(app.handle(ch('m')), vec![Effect::MouseCapture(false)]);
    assert_eq!(app.handle(ch('m')), vec![Effect::MouseCapture(true)]);
}

#[test]
fn resize_changes_the_layout() {
    let mut app = front_app();
    app.handle(Event::Resize {
        width: 80,
        height: 24,
    });
    assert_eq!(render(&app).lines().count(), 24);
}

#[test]
fn no_color_draws_without_colours() {
    use ratatui::backend::TestBackend;
    use ratatui::Terminal;
    let mut app = app_with(loaded(), 120, 40, false);
    app.handle(Event::Report {
        run: 0,
        report: Box::new(synthetic_report(5, 24, false)),
    });
    let mut terminal = Terminal::new(TestBackend::new(120, 40)).expect("terminal");
    terminal
        .draw(|f| servopt::tui::render::draw(f, &app))
        .expect("draws");
    let buffer = terminal.backend().buffer();
    assert!(buffer
        .content()
        .iter()
        .all(|c| c.fg == Color::Reset && c.bg == Color::Reset));
}

/// Generation `generation` of the synthetic front without the designs `dropped` (by id).
fn report_without(generation: usize, dropped: &[u64]) -> Event {
    let mut report = synthetic_report(generation, 24, false);
    report.front.retain(|d| !dropped.contains(&d.id));
    Event::Report {
        run: 0,
        report: Box::new(report),
    }
}

#[test]
fn a_dropped_design_stays_selected_and_exported_until_the_user_moves() {
    let mut app = front_app();
    app.handle(ch('n'));
    let knee = app.selected_entry().expect("the knee").clone();
    app.handle(report_without(6, &[knee.id]));
    app.handle(report_without(7, &[knee.id]));
    let selection = app.selection.clone().expect("still selected");
    assert_eq!(selection.entry, knee, "its last data are kept");
    assert_eq!((selection.generation, selection.off_since), (5, Some(6)));
    assert_eq!(app.selected(), None, "it is on no row of the new front");
    assert!(render(&app).contains("off the front since gen 6"));
    app.handle(ch('e'));
    let prompt = app.prompt.clone().expect("a prompt");
    assert_eq!(prompt.path, format!("design-e{}.toml", knee.id));
    assert_eq!(prompt.target.id, knee.id);
    let x = servopt::design::Design::from_vector(&knee.x, app.n_joints());
    assert_eq!(prompt.target.design, x);
    app.handle(press(KeyCode::Esc));
    // Back on the front, it is followed again.
    app.handle(report_without(8, &[]));
    let selection = app.selection.clone().expect("selected");
    assert_eq!((selection.entry.id, selection.off_since), (knee.id, None));
    // Dropped again, then the user moves: the selection becomes a design of the front.
    app.handle(report_without(9, &[knee.id]));
    app.handle(ch('j'));
    let moved = app.selected_entry().expect("a selection");
    assert_ne!(moved.id, knee.id);
    assert!(app.selected().is_some());
    assert!(app
        .selection
        .as_ref()
        .is_some_and(|s| s.off_since.is_none()));
}

#[test]
fn a_step_down_from_a_dropped_design_lands_next_to_where_it_sorted() {
    let mut app = front_app();
    app.handle(ch('2'));
    app.handle(press(KeyCode::Home));
    app.handle(ch('j'));
    app.handle(ch('j'));
    let dropped = app.selected_entry().expect("row 3").clone();
    app.handle(report_without(6, &[dropped.id]));
    app.handle(ch('j'));
    let front = app.front.as_ref().expect("a front");
    assert_eq!(app.selected_row(), Some(2));
    assert!(app.selected_entry().expect("a selection").objectives[1] >= dropped.objectives[1]);
    assert!(front.entries[front.order[1]].objectives[1] <= dropped.objectives[1]);
}

#[test]
fn an_existing_export_file_is_replaced_only_after_a_yes() {
    let mut app = front_app();
    app.handle(ch('e'));
    let effects = app.handle(press(KeyCode::Enter));
    let [Effect::Export { path, target, .. }] = effects.as_slice() else {
        panic!("expected one export, got {effects:?}");
    };
    app.handle(Event::Exported {
        path: path.clone(),
        result: Err(ExportError::Exists(target.clone())),
    });
    assert!(app.prompt.as_ref().is_some_and(|p| p.confirm_overwrite));
    assert!(render(&app).contains("exists"));
    assert!(app.handle(ch('x')).is_empty(), "only y or n answer");
    let effects = app.handle(ch('y'));
    assert!(matches!(
        effects.as_slice(),
        [Effect::Export {
            overwrite: true,
            ..
        }]
    ));
}

#[test]
fn the_export_prompt_expands_the_home_directory() {
    let mut app = front_app();
    app.home = Some(PathBuf::from("/home/designer"));
    app.handle(ch('e'));
    app.handle(Event::Key(KeyEvent::new(
        KeyCode::Char('u'),
        KeyModifiers::CONTROL,
    )));
    for c in "~/x.toml".chars() {
        app.handle(ch(c));
    }
    let effects = app.handle(press(KeyCode::Enter));
    let [Effect::Export { path, .. }] = effects.as_slice() else {
        panic!("expected one export, got {effects:?}");
    };
    assert_eq!(path, &PathBuf::from("/home/designer/x.toml"));
}

#[test]
fn pins_outlive_the_front_and_are_listed_selected_and_unpinned() {
    let mut app = front_app();
    app.run_dir = Some(PathBuf::from("runs/x"));
    app.handle(ch('n'));
    let knee = app.selected_entry().expect("the knee").clone();
    let effects = app.handle(ch('b'));
    assert!(matches!(effects.as_slice(), [Effect::SavePins(_)]));
    assert!(app.is_pinned(knee.id));
    app.handle(ch('s'));
    app.handle(ch('b'));
    assert_eq!(app.pins.len(), 2);
    app.handle(report_without(6, &[knee.id]));
    let pin = &app.pins[0];
    assert_eq!(
        (pin.id.clone(), pin.objectives),
        (format!("e{}", knee.id), knee.objectives)
    );
    assert_eq!(pin.margins.len(), servopt::design::Constraint::ALL.len());
    assert_eq!(pin.motors.len(), app.n_joints());
    assert!(render(&app).contains(" P"), "pins are marked");
    app.handle(ch('B'));
    assert_eq!(app.pin_list, Some(0));
    app.handle(press(KeyCode::Enter));
    assert_eq!(app.pin_list, None);
    let selection = app.selection.clone().expect("the pin is selected");
    assert_eq!(
        (selection.entry.id, selection.off_since),
        (knee.id, Some(6))
    );
    app.handle(ch('B'));
    app.handle(ch('j'));
    let effects = app.handle(ch('b'));
    assert!(matches!(effects.as_slice(), [Effect::SavePins(_)]));
    assert_eq!(app.pins.len(), 1);
    assert_eq!(app.pins[0].entry.id, knee.id);
}

#[test]
fn quit_and_restart_ask_when_generations_are_unsaved() {
    let mut app = front_app();
    assert_eq!(
        app.handle(ch('q')),
        vec![Effect::Quit],
        "nothing saves: no question"
    );
    app.run_dir = Some(PathBuf::from("runs/x"));
    app.run_dir_base = app.run_dir.clone();
    assert!(app.handle(ch('q')).is_empty(), "asks first");
    assert!(render(&app).contains("unsaved generations"));
    assert!(app.handle(press(KeyCode::Esc)).is_empty(), "stays");
    app.handle(ch('q'));
    assert_eq!(app.handle(ch('n')), vec![Effect::Discard, Effect::Quit]);
    app.handle(ch('q'));
    assert_eq!(app.handle(ch('y')), vec![Effect::Quit]);
    let ctrl_c = || Event::Key(KeyEvent::new(KeyCode::Char('c'), KeyModifiers::CONTROL));
    assert!(app.handle(ctrl_c()).is_empty());
    assert_eq!(app.handle(ctrl_c()), vec![Effect::Quit], "twice forces");
    app.handle(Event::Saved {
        run: 0,
        generation: 5,
        result: Ok(()),
    });
    assert_eq!(app.handle(ch('q')), vec![Effect::Quit], "all saved");
    app.handle(report_without(6, &[]));
    assert!(app.handle(ch('r')).is_empty());
    assert_eq!(
        app.handle(ch('y')),
        vec![Effect::StartRun { run: 1, seed: 8 }]
    );
    assert_eq!(app.run_dir, Some(PathBuf::from("runs/x-r1")));
}

#[test]
fn the_filter_caps_objectives_and_margins_and_one_key_clears_it() {
    let mut app = front_app();
    app.handle(ch('f'));
    for c in "1e6".chars() {
        app.handle(ch(c));
    }
    app.handle(press(KeyCode::Tab));
    app.handle(press(KeyCode::Tab));
    for c in "100".chars() {
        app.handle(ch(c));
    }
    app.handle(press(KeyCode::Tab));
    for c in "0.105".chars() {
        app.handle(ch(c));
    }
    app.handle(press(KeyCode::Enter));
    assert!(app.filter_dialog.is_none());
    let front = app.front.as_ref().expect("a front");
    assert!(!front.order.is_empty());
    for (i, e) in front.entries.iter().enumerate() {
        let passes = e.objectives[0] <= 1e6 && e.objectives[2] <= 100.0 && e.worst_margin >= 0.105;
        assert_eq!(front.order.contains(&i), passes, "entry {i}");
    }
    assert!(render(&app).contains("designs pass the filter"));
    app.handle(ch('s'));
    let screen = render(&app);
    assert!(
        screen.contains("filter f1≤1.000e6 f3≤100.0 margin≥0.1050 (x clears)"),
        "{screen}"
    );
    let s1 = app.selected_entry().expect("S1 among the shown");
    assert!(s1.objectives[2] <= 100.0 && s1.worst_margin >= 0.105);
    app.handle(ch('x'));
    assert_eq!(app.front.as_ref().expect("a front").order.len(), 24);
    // A bad number is refused in the dialog, which stays open.
    app.handle(ch('f'));
    app.handle(ch('z'));
    app.handle(press(KeyCode::Enter));
    let dialog = app.filter_dialog.as_ref().expect("still open");
    assert!(dialog
        .error
        .as_ref()
        .is_some_and(|e| e.contains("not a number")));
}

#[test]
fn the_table_sorts_by_id_and_worst_margin() {
    let mut app = front_app();
    app.handle(ch('i'));
    app.handle(ch('i'));
    let front = app.front.as_ref().expect("a front");
    let ids: Vec<u64> = front.order.iter().map(|&i| front.entries[i].id).collect();
    assert!(
        ids.windows(2).all(|w| w[0] > w[1]),
        "descending ids: {ids:?}"
    );
    app.handle(ch('4'));
    let front = app.front.as_ref().expect("a front");
    let m: Vec<f64> = front
        .order
        .iter()
        .map(|&i| front.entries[i].worst_margin)
        .collect();
    assert!(
        m.windows(2).all(|w| w[0] <= w[1]),
        "ascending margins: {m:?}"
    );
}

/// `c` compares the pins once two are pinned, even after they left the front, and asks for
/// one re-simulation each; with fewer pins it compares the selection with the picks.
#[test]
fn c_compares_the_pins_and_otherwise_the_picks() {
    let mut app = front_app();
    app.handle(ch('n'));
    app.handle(ch('b'));
    let knee = app.selected_entry().expect("the knee").id;
    app.handle(ch('s'));
    app.handle(ch('b'));
    let s1 = app.selected_entry().expect("S1").id;
    app.handle(report_without(6, &[knee, s1]));
    let effects = app.handle(ch('c'));
    assert_eq!(app.view, View::Compare);
    let compare = app.compare.as_ref().expect("the compare view");
    let ids: Vec<String> = compare.entries.iter().map(|e| e.id.clone()).collect();
    assert_eq!(ids, [format!("e{knee}"), format!("e{s1}")]);
    assert!(compare.entries.iter().all(|e| e.label == "pinned"));
    let simulations = effects
        .iter()
        .filter(|e| matches!(e, Effect::Simulate { .. }))
        .count();
    assert_eq!(simulations, 2, "one re-simulation per pin");

    let mut app = front_app();
    app.handle(ch('n'));
    app.handle(ch('c'));
    let compare = app.compare.as_ref().expect("the compare view");
    assert!(compare.entries.len() >= 2);
    assert!(compare.entries[0].label.contains("selected"));
    assert!(compare.entries[0].label.contains("knee"));
}

/// Before the user picks anything the selection is the explorer's own, the current knee: it
/// moves on when that design leaves the front instead of staying behind as "off the front".
#[test]
fn the_automatic_selection_follows_the_knee_until_the_user_picks() {
    let mut app = front_app();
    let first = app.selected_entry().expect("the knee").id;
    app.handle(report_without(6, &[first]));
    let selection = app.selection.clone().expect("a selection");
    assert_ne!(selection.entry.id, first);
    assert_eq!(selection.off_since, None);
    assert!(!selection.chosen);
    app.handle(ch('n'));
    let chosen = app.selected_entry().expect("the knee").id;
    app.handle(report_without(7, &[chosen]));
    let selection = app.selection.clone().expect("a selection");
    assert_eq!((selection.entry.id, selection.off_since), (chosen, Some(7)));
}
