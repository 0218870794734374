//! Styles by role. Only the 16 named ANSI colours are used, so the terminal's own palette
//! decides how they look; with `NO_COLOR` set every role falls back to modifiers alone.

use ratatui::style::{Color, Modifier, Style};

/// What a piece of text or a point means, whatever it looks like.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    Plain,
    Dim,
    Title,
    /// The pane that keys act on.
    Focus,
    Feasible,
    Infeasible,
    Selected,
    /// S1, S2 and the knee.
    Pick,
    Good,
    Bad,
    Warn,
    /// The curves of a plot, in order: the two currents, the three phases, or the designs
    /// compared.
    Series(u8),
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Theme {
    pub color: bool,
}

impl Theme {
    /// Colours unless the `NO_COLOR` convention (no-color.org) asks for none: any non-empty value.
    pub fn from_env() -> Self {
        let no_color = std::env::var_os("NO_COLOR").is_some_and(|v| !v.is_empty());
        Theme { color: !no_color }
    }

    pub fn style(self, role: Role) -> Style {
        if self.color {
            colored(role)
        } else {
            monochrome(role)
        }
    }

    /// The colour of canvas points, which take a colour but no modifiers.
    pub fn color(self, role: Role) -> Color {
        if self.color {
            colored(role).fg.unwrap_or(Color::Reset)
        } else {
            Color::Reset
        }
    }
}

/// The series of a plot in order: the currents, the phases, or the compared designs.
const SERIES: [Color; 4] = [
    Color::Cyan,
    Color::Yellow,
    Color::Magenta,
    Color::LightGreen,
];

fn colored(role: Role) -> Style {
    let s = Style::new();
    match role {
        Role::Plain => s,
        Role::Dim => s.fg(Color::DarkGray),
        Role::Title => s.fg(Color::Cyan).add_modifier(Modifier::BOLD),
        Role::Focus => s.fg(Color::Yellow).add_modifier(Modifier::BOLD),
        Role::Feasible => s.fg(Color::Cyan),
        Role::Infeasible => s.fg(Color::Red),
        Role::Selected => s.fg(Color::LightYellow).add_modifier(Modifier::BOLD),
        Role::Pick => s.fg(Color::LightMagenta).add_modifier(Modifier::BOLD),
        Role::Good => s.fg(Color::Green),
        Role::Bad => s.fg(Color::LightRed).add_modifier(Modifier::BOLD),
        Role::Warn => s.fg(Color::Yellow),
        Role::Series(i) => s.fg(SERIES[usize::from(i) % SERIES.len()]),
    }
}

fn monochrome(role: Role) -> Style {
    let s = Style::new();
    match role {
        Role::Title | Role::Focus | Role::Pick | Role::Bad => s.add_modifier(Modifier::BOLD),
        Role::Selected => s.add_modifier(Modifier::BOLD | Modifier::REVERSED),
        Role::Dim => s.add_modifier(Modifier::DIM),
        _ => s,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every role keeps to the 16 named colours (crossterm sends them as indices 0-15, which
    /// 16-colour terminals and the Linux console show exactly).
    #[test]
    fn only_the_sixteen_named_colours() {
        let roles = [
            Role::Plain,
            Role::Dim,
            Role::Title,
            Role::Focus,
            Role::Feasible,
            Role::Infeasible,
            Role::Selected,
            Role::Pick,
            Role::Good,
            Role::Bad,
            Role::Warn,
            Role::Series(0),
            Role::Series(1),
            Role::Series(2),
            Role::Series(3),
        ];
        for role in roles {
            let s = colored(role);
            for c in [s.fg, s.bg].into_iter().flatten() {
                assert!(
                    !matches!(c, Color::Rgb(..) | Color::Indexed(_)),
                    "{role:?} uses {c:?}"
                );
            }
        }
        let mono = Theme { color: false };
        assert!(roles.iter().all(|&r| mono.style(r).fg.is_none()));
    }
}
