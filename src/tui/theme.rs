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
    /// The three phases or the two currents of a time plot, in order.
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
        Role::Series(i) => s.fg([Color::Cyan, Color::Yellow, Color::Magenta][usize::from(i) % 3]),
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
