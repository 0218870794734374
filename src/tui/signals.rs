//! What the signal panes show: one time window shared by every signal plot (the design view's
//! four plots, the torque-speed trajectory and the compare view's overlays), which plot the keys
//! act on, whether it fills the screen, and whether the pane shows time plots or the
//! torque-speed plane.

use ratatui::crossterm::event::KeyCode;

/// The time plots of a joint, in the order of the 2x2 grid (left to right, top to bottom).
pub const PLOTS: [&str; 4] = ["e", "i_q i_d", "v_abc", "T_m"];
/// The narrowest window spans t_f / 2^MAX_ZOOM (8 ms of an 8 s run).
pub const MAX_ZOOM: u32 = 10;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Content {
    /// e, i_q/i_d, v_abc and T_m against time.
    Time,
    /// |T_m| against |omega_m| over the motor's envelope.
    TorqueSpeed,
}

#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SignalView {
    /// The window spans t_f / 2^zoom.
    pub zoom: u32,
    /// Start of the window as a fraction of t_f.
    pub start: f64,
    /// Index into [`PLOTS`] of the plot `z` shows full height.
    pub plot: usize,
    /// One plot (or the torque-speed plane) fills the view below the status bar.
    pub full: bool,
    pub content: Content,
    /// The torque-speed plane at the reducer's output (|tau_a| against |qdot_a|, over the
    /// reducer's ratings) instead of at the motor shaft; `o` toggles it.
    pub output: bool,
}

impl Default for SignalView {
    fn default() -> Self {
        SignalView {
            zoom: 0,
            start: 0.0,
            plot: 0,
            full: false,
            content: Content::Time,
            output: false,
        }
    }
}

impl SignalView {
    /// The window [start, end] in seconds of a run of `t_f` seconds.
    pub fn window(&self, t_f: f64) -> (f64, f64) {
        let start = self.start * t_f;
        (start, start + self.span() * t_f)
    }

    /// True while the window is narrower than the run.
    pub fn zoomed(&self) -> bool {
        self.zoom > 0
    }

    /// The window's width as a fraction of the run.
    fn span(&self) -> f64 {
        0.5f64.powi(self.zoom as i32)
    }

    /// `+` halves the window keeping its start (a step response happens at the start of its
    /// window, so zooming there keeps it in view), `-` doubles it, `[` and `]` move it by half
    /// its width, `0` shows the whole run again; `z` toggles the full-height plot, `v` the
    /// content, `o` the torque-speed side (motor or reducer output), `↑↓`/`jk` pick the plot. True when the key was one of these: the signals
    /// should then be in view.
    pub fn on_key(&mut self, code: KeyCode) -> bool {
        match code {
            KeyCode::Char('+' | '=') => self.zoom = (self.zoom + 1).min(MAX_ZOOM),
            KeyCode::Char('-') => self.zoom = self.zoom.saturating_sub(1),
            KeyCode::Char('[') => self.start -= 0.5 * self.span(),
            KeyCode::Char(']') => self.start += 0.5 * self.span(),
            KeyCode::Char('0') => {
                self.zoom = 0;
                self.start = 0.0;
            }
            KeyCode::Char('z') => self.full = !self.full,
            KeyCode::Char('v') => {
                self.content = match self.content {
                    Content::Time => Content::TorqueSpeed,
                    Content::TorqueSpeed => Content::Time,
                }
            }
            KeyCode::Char('o') => {
                self.output = !self.output;
                self.content = Content::TorqueSpeed;
            }
            KeyCode::Down | KeyCode::Char('j') => self.plot = (self.plot + 1) % PLOTS.len(),
            KeyCode::Up | KeyCode::Char('k') => {
                self.plot = (self.plot + PLOTS.len() - 1) % PLOTS.len()
            }
            _ => return false,
        }
        self.start = self.start.clamp(0.0, 1.0 - self.span());
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn keys(view: &mut SignalView, keys: &str) {
        for c in keys.chars() {
            view.on_key(KeyCode::Char(c));
        }
    }

    #[test]
    fn zoom_keeps_the_start_and_pan_stays_inside_the_run() {
        let mut v = SignalView::default();
        assert_eq!(v.window(8.0), (0.0, 8.0));
        keys(&mut v, "+++");
        assert_eq!(v.window(8.0), (0.0, 1.0));
        keys(&mut v, "]]");
        assert_eq!(v.window(8.0), (1.0, 2.0));
        keys(&mut v, "[[[[[");
        assert_eq!(v.window(8.0), (0.0, 1.0));
        keys(&mut v, &"]".repeat(40));
        assert_eq!(v.window(8.0), (7.0, 8.0));
        // Zooming out at the end of the run keeps the window inside it.
        keys(&mut v, "-");
        assert_eq!(v.window(8.0), (6.0, 8.0));
        keys(&mut v, "0");
        assert_eq!(v.window(8.0), (0.0, 8.0));
        keys(&mut v, "-");
        assert_eq!(v.window(8.0), (0.0, 8.0));
        keys(&mut v, &"+".repeat(20));
        assert_eq!(v.zoom, MAX_ZOOM);
    }

    #[test]
    fn plot_selection_cycles_and_other_keys_pass() {
        let mut v = SignalView::default();
        assert!(v.on_key(KeyCode::Up));
        assert_eq!(v.plot, 3);
        assert!(v.on_key(KeyCode::Char('j')));
        assert_eq!(v.plot, 0);
        assert!(!v.on_key(KeyCode::Char('x')));
        assert!(v.on_key(KeyCode::Char('v')));
        assert_eq!(v.content, Content::TorqueSpeed);
    }
}
