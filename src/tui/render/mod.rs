//! Drawing, as free functions over `&App`: nothing here changes state, so any frame can be
//! redrawn from the app alone (and tests render it into a `TestBackend`).
//!
//! Front view (wide; below 110x32 one plot, the focused projection, sits left of the table):
//!
//! ```text
//! ┌─────────────────────────────────────────────────────────────────────────────┐
//! │ gen 57/1300 · 812 eval/s · feasible 64/100 · HV 0.8123   ▂▃▅▆▇   running    │ status
//! │ nachi-major-axes · seed 1 · message or key hints                            │
//! ├─ f2 tracking ─────────┬─ f3 drive train ──────┬─ f3 drive train ────────────┤
//! │ 1.2e-3┤ ⠂ ⠁ ◆         │ 21.4┤  ⠂  K           │ 21.4┤ ⠐ 1                  │ plots
//! │ 3.4e-5┤  2  ⠄ ⠂       │ 12.0┤ ⠄ ⠂  ⠁         │ 12.0┤  ⠄  ⠂ ◆              │
//! │       1e5   1e6  1e7  │     1e5   1e6   1e7   │     3e-5  1e-4  1e-3        │
//! ├───────── f1 energy ───┴───────── f1 energy ───┴────────── f2 tracking ──────┤
//! │ #   mark  f1 W²s ▲   f2 rad²s   f3 kg   worst   motors                      │ table
//! │ 12  S1    5.612e6    1.234e-4   21.40   +0.031  abb-… abb-… abb-…           │
//! └─────────────────────────────────────────────────────────────────────────────┘
//! ```
//!
//! Design view (wide; below 110x32 a tab line picks one pane at a time):
//!
//! ```text
//! ┌ status (2 rows) ───────────────────────────────────────────────────────────┐
//! ├ motors per joint ─────────────┬ gains per joint ────────┬ objectives ──────┤ summary
//! ├ signals of joint J (←/→): e │ i_q,i_d │ v_abc │ T_m, a 2x2 grid of plots    ┤ signals
//! │   over one time window; or one plot full height (z), or the torque-speed plane (v) │
//! ├ margins: one gauge per constraint (rows) and joint (columns) ──────────────┤ margins
//! └────────────────────────────────────────────────────────────────────────────┘
//! ```
//!
//! Compare view: the status, a tab line, then the sheet (one column per design) or their
//! signals overlaid in the design view's plots.
//!
//! The help overlay and the export prompt draw over any view.

mod compare;
mod design;
mod filter;
mod front;
mod help;
pub(crate) mod joint_page;
mod pins;
mod plot;
mod status;
mod torque_speed;

use ratatui::style::Style;
use ratatui::text::Line;
use ratatui::widgets::Block;
use ratatui::Frame;

use super::app::{App, View};
use super::theme::Role;

/// Draws the whole screen.
pub fn draw(frame: &mut Frame, app: &App) {
    let area = frame.area();
    match app.view {
        View::Front => front::draw(frame, app, area),
        View::Design => design::draw(frame, app, area),
        View::Compare => compare::draw(frame, app, area),
    }
    if app.pin_list.is_some() {
        pins::draw(frame, app, area);
    }
    if app.filter_dialog.is_some() {
        filter::draw(frame, app, area);
    }
    if app.help {
        help::draw(frame, app, area);
    }
}

/// A bordered pane, its border emphasised when it has the focus.
fn pane<'a>(app: &App, title: impl Into<Line<'a>>, focused: bool) -> Block<'a> {
    let border = if focused {
        app.theme.style(Role::Focus)
    } else {
        app.theme.style(Role::Dim)
    };
    Block::bordered()
        .border_style(border)
        .title(title)
        .title_style(app.theme.style(Role::Title))
}

fn style(app: &App, role: Role) -> Style {
    app.theme.style(role)
}

/// Four significant digits, in scientific notation outside 0.001..100000.
pub fn num(v: f64) -> String {
    significant(v, 4, 1e-3..1e5)
}

/// [`num`] with fewer digits where it would not fit `width` characters, so that a table
/// column never cuts a number (`1.000e30` would read `1.000e3` in seven).
pub fn num_within(v: f64, width: usize) -> String {
    (1..=4)
        .rev()
        .map(|digits| significant(v, digits, 1e-3..1e5))
        .find(|s| s.chars().count() <= width)
        .unwrap_or_else(|| significant(v, 1, 1e-3..1e5))
}

/// A short axis label: two significant digits, scientific outside 0.01..10000.
pub fn tick(v: f64) -> String {
    significant(v, 2, 1e-2..1e4)
}

/// A margin with its sign, four significant digits at most and never wider than 7.
pub fn signed(v: f64) -> String {
    let decimals = match v.abs() {
        a if a < 10.0 => 3,
        a if a < 100.0 => 2,
        a if a < 1000.0 => 1,
        _ => 0,
    };
    if v.abs() >= 1e6 {
        format!("{v:.0e}")
    } else {
        format!("{v:+.decimals$}")
    }
}

/// `v` to `digits` significant digits, in plain notation when its magnitude is in `plain`.
fn significant(v: f64, digits: i32, plain: std::ops::Range<f64>) -> String {
    let a = v.abs();
    if v == 0.0 {
        "0".into()
    } else if !plain.contains(&a) {
        let mantissa = (digits - 1) as usize;
        format!("{v:.mantissa$e}")
    } else {
        let decimals = (digits - 1 - a.log10().floor() as i32).max(0) as usize;
        format!("{v:.decimals$}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_shed_digits_to_fit_their_column() {
        assert_eq!(num_within(1e30, 7), "1.00e30");
        assert_eq!(num_within(1e30, 5), "1e30");
        assert_eq!(num_within(3.659e6, 7), "3.659e6");
        assert_eq!(num_within(5.306, 5), "5.306");
        assert_eq!(num_within(-1.25e-12, 6), "-1e-12");
    }

    #[test]
    fn numbers_keep_four_significant_digits() {
        assert_eq!(num(5_612_345.0), "5.612e6");
        assert_eq!(num(12.3456), "12.35");
        assert_eq!(num(0.012345), "0.01235");
        assert_eq!(num(1.2345e-4), "1.234e-4");
        assert_eq!(signed(0.0312), "+0.031");
        assert_eq!(signed(-11.8921), "-11.89");
        assert_eq!(signed(-1831.86), "-1832");
        assert_eq!(tick(0.5), "0.50");
        assert_eq!(tick(1234.0), "1234");
        assert_eq!(tick(2.5e6), "2.5e6");
    }
}
