//! The explorer's state as a pure state machine: [`App::handle`] takes one [`Event`] and
//! returns the [`Effect`]s the shell must carry out. No threads, clocks or terminal here, so
//! tests drive it with events alone.

use std::path::PathBuf;
use std::sync::Arc;

use ratatui::crossterm::event::{
    KeyCode, KeyEvent, KeyEventKind, KeyModifiers, MouseButton, MouseEvent, MouseEventKind,
};
use ratatui::layout::{Position, Rect};
use ratatui::symbols::Marker;

use crate::design::Design;
use crate::scenario::Loaded;

use super::compare::{Compare, COMPARE_PANES};
use super::event::{Effect, Event, Simulation};
use super::front::{Entry, Front, Sort};
use super::layout::{self, PROJECTIONS};
use super::signals::SignalView;
use super::theme::Theme;

/// Interval of [`Event::Tick`] while something is in progress, seconds.
pub const TICK_SECONDS: f64 = 0.1;
/// Rows a page key moves in the table.
const PAGE: usize = 10;

/// The panes of the front view, in Tab order: the table, then the three projections.
pub const FRONT_PANES: [&str; 4] = ["table", "f1-f2", "f1-f3", "f2-f3"];
/// The panes of the design view, in Tab order.
pub const DESIGN_PANES: [&str; 3] = ["summary", "signals", "margins"];

#[derive(Debug, Clone)]
pub struct Options {
    pub marker: Marker,
    pub theme: Theme,
    pub seed: u64,
    pub generations: usize,
    pub population: usize,
    /// Terminal size at start, columns x rows.
    pub size: (u16, u16),
    pub mouse: bool,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunState {
    /// Evaluating the initial population.
    Starting,
    Running,
    Paused,
    Finished,
    Failed,
}

/// The optimizer run as the status bar reports it.
#[derive(Debug, Clone, PartialEq)]
pub struct Run {
    pub id: u64,
    pub seed: u64,
    pub state: RunState,
    pub generation: Option<usize>,
    pub evaluations: usize,
    pub feasible: usize,
    /// Evaluations per second over the last generation.
    pub rate: Option<f64>,
    /// Hypervolume after each generation.
    pub hypervolume: Vec<f64>,
    pub error: Option<String>,
}

impl Run {
    fn new(id: u64, seed: u64) -> Self {
        Run {
            id,
            seed,
            state: RunState::Starting,
            generation: None,
            evaluations: 0,
            feasible: 0,
            rate: None,
            hypervolume: Vec::new(),
            error: None,
        }
    }
}

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum View {
    Front,
    Design,
    /// Designs side by side: a sheet of numbers and their signals overlaid.
    Compare,
}

#[derive(Debug, Clone, PartialEq)]
pub enum SimState {
    Running { ticks: u32 },
    Done(Box<Simulation>),
    Failed(String),
}

/// The design opened in the design view: a snapshot, unaffected by later generations.
#[derive(Debug, Clone, PartialEq)]
pub struct Inspect {
    pub request: u64,
    pub entry: Entry,
    pub design: Design,
    pub generation: usize,
    /// 1-based position in its generation's front, as the table numbers it.
    pub number: usize,
    pub sim: SimState,
}

/// The export path being edited, and what it will export.
#[derive(Debug, Clone, PartialEq)]
pub struct Prompt {
    pub path: String,
    pub design: Design,
    pub generation: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    pub error: bool,
    pub text: String,
}

pub struct App {
    pub loaded: Arc<Loaded>,
    pub marker: Marker,
    pub theme: Theme,
    pub generations: usize,
    pub population: usize,
    pub size: Rect,
    pub mouse: bool,
    pub run: Run,
    pub front: Option<Front>,
    /// Entry index into `front`.
    pub selected: Option<usize>,
    pub sort: Sort,
    pub view: View,
    /// Focused pane of each view: indexes into [`FRONT_PANES`] and [`DESIGN_PANES`].
    pub front_focus: usize,
    pub design_focus: usize,
    /// The projection a compact front view shows (the last plot focused).
    pub shown_plot: usize,
    /// Joint whose signals the design view plots, 0-based.
    pub joint: usize,
    /// The time window, plot and content of the signal panes.
    pub signals: SignalView,
    pub inspect: Option<Inspect>,
    pub compare: Option<Compare>,
    pub prompt: Option<Prompt>,
    pub help: bool,
    pub message: Option<Message>,
    pub(crate) next_request: u64,
}

impl App {
    pub fn new(loaded: Arc<Loaded>, opts: Options) -> Self {
        App {
            loaded,
            marker: opts.marker,
            theme: opts.theme,
            generations: opts.generations,
            population: opts.population,
            size: Rect::new(0, 0, opts.size.0, opts.size.1),
            mouse: opts.mouse,
            run: Run::new(0, opts.seed),
            front: None,
            selected: None,
            sort: Sort {
                objective: 0,
                descending: false,
            },
            view: View::Front,
            front_focus: 0,
            design_focus: 0,
            shown_plot: 0,
            joint: 0,
            signals: SignalView::default(),
            inspect: None,
            compare: None,
            prompt: None,
            help: false,
            message: None,
            next_request: 0,
        }
    }

    /// The effects that open the explorer: the first run.
    pub fn start(&self) -> Vec<Effect> {
        vec![Effect::StartRun {
            run: self.run.id,
            seed: self.run.seed,
        }]
    }

    pub fn n_joints(&self) -> usize {
        self.loaded.scenario.actuators.len()
    }

    /// Something is under way that the screen animates, so the shell should send ticks.
    pub fn animating(&self) -> bool {
        matches!(
            self.inspect.as_ref().map(|i| &i.sim),
            Some(SimState::Running { .. })
        )
    }

    pub fn selected_entry(&self) -> Option<&Entry> {
        self.front.as_ref()?.entries.get(self.selected?)
    }

    pub fn handle(&mut self, event: Event) -> Vec<Effect> {
        match event {
            Event::Key(key) if key.kind == KeyEventKind::Press => self.on_key(key),
            Event::Key(_) => Vec::new(),
            Event::Mouse(mouse) => {
                self.on_mouse(mouse);
                Vec::new()
            }
            Event::Resize { width, height } => {
                self.size = Rect::new(0, 0, width, height);
                Vec::new()
            }
            Event::Report { run, report } => {
                if run == self.run.id {
                    self.on_report(&report);
                }
                Vec::new()
            }
            Event::RunEnded { run, error } => {
                if run == self.run.id {
                    self.run.state = match error {
                        None => RunState::Finished,
                        Some(_) => RunState::Failed,
                    };
                    self.run.error = error;
                }
                Vec::new()
            }
            Event::Simulated { request, result } => {
                self.on_simulated(request, result);
                Vec::new()
            }
            Event::Exported { path, result } => {
                self.message = Some(match result {
                    Ok(()) => info(format!("exported {}", path.display())),
                    Err(e) => error(format!("export to {} failed: {e}", path.display())),
                });
                Vec::new()
            }
            Event::Tick => {
                if let Some(Inspect {
                    sim: SimState::Running { ticks },
                    ..
                }) = &mut self.inspect
                {
                    *ticks += 1;
                }
                Vec::new()
            }
            Event::Terminate => vec![Effect::Quit],
        }
    }

    fn on_report(&mut self, report: &crate::moo::GenerationReport) {
        let r = &mut self.run;
        let previous = if report.generation == 0 {
            0
        } else {
            r.evaluations
        };
        let seconds = report.eval_seconds + report.engine_seconds;
        let done = report.evaluations.saturating_sub(previous);
        r.rate = (seconds > 0.0).then(|| done as f64 / seconds);
        r.generation = Some(report.generation);
        r.evaluations = report.evaluations;
        r.feasible = report.feasible;
        r.hypervolume.push(report.hypervolume);
        if r.state == RunState::Starting {
            r.state = RunState::Running;
        }
        let kept = self.selected_entry().map(|e| e.x.clone());
        let old_row = self.selected_row();
        let front = Front::new(report, self.sort);
        self.selected = kept.and_then(|x| front.find(&x)).or_else(|| match old_row {
            Some(row) => front
                .order
                .get(row.min(front.order.len().saturating_sub(1)))
                .copied(),
            None => front.picks.knee,
        });
        self.front = Some(front);
    }

    fn on_simulated(&mut self, request: u64, result: Result<Box<Simulation>, String>) {
        if let Some(compare) = &mut self.compare {
            compare.simulated(request, &result);
        }
        if let Some(inspect) = &mut self.inspect {
            if inspect.request == request {
                inspect.sim = match result {
                    Ok(sim) => SimState::Done(sim),
                    Err(e) => SimState::Failed(e),
                };
            }
        }
    }

    fn on_key(&mut self, key: KeyEvent) -> Vec<Effect> {
        let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
        if ctrl && key.code == KeyCode::Char('c') {
            return vec![Effect::Quit];
        }
        // A message stays until the user does something else.
        self.message = None;
        if self.help {
            self.help = false;
            return Vec::new();
        }
        if self.prompt.is_some() {
            return self.on_prompt_key(key);
        }
        match key.code {
            KeyCode::Char('?') => self.help = true,
            KeyCode::Char('q') => return vec![Effect::Quit],
            KeyCode::Char(' ') => return self.toggle_pause(),
            KeyCode::Char('r') => return self.restart(),
            KeyCode::Char('m') => {
                self.mouse = !self.mouse;
                return vec![Effect::MouseCapture(self.mouse)];
            }
            KeyCode::Char('e') => self.open_prompt(),
            KeyCode::Tab => self.cycle_focus(true),
            KeyCode::BackTab => self.cycle_focus(false),
            _ => match self.view {
                View::Front => return self.on_front_key(key.code),
                View::Design => self.on_design_key(key.code),
                View::Compare => self.on_compare_key(key.code),
            },
        }
        Vec::new()
    }

    fn on_front_key(&mut self, code: KeyCode) -> Vec<Effect> {
        let plot = self.front_focus.checked_sub(1).map(|p| PROJECTIONS[p]);
        match (code, plot) {
            (KeyCode::Up | KeyCode::Char('k'), None) => self.move_row(-1),
            (KeyCode::Down | KeyCode::Char('j'), None) => self.move_row(1),
            (KeyCode::PageUp, _) => self.move_row(-(PAGE as isize)),
            (KeyCode::PageDown, _) => self.move_row(PAGE as isize),
            (KeyCode::Home | KeyCode::Char('g'), _) => self.move_row(isize::MIN),
            (KeyCode::End | KeyCode::Char('G'), _) => self.move_row(isize::MAX),
            (KeyCode::Up | KeyCode::Char('k'), Some((_, y))) => self.step_along(y, true),
            (KeyCode::Down | KeyCode::Char('j'), Some((_, y))) => self.step_along(y, false),
            (KeyCode::Right | KeyCode::Char('l'), Some((x, _))) => self.step_along(x, true),
            (KeyCode::Left | KeyCode::Char('h'), Some((x, _))) => self.step_along(x, false),
            (KeyCode::Char(c @ '1'..='3'), _) => self.sort_by(c as usize - '1' as usize),
            (KeyCode::Char('s'), _) => self.pick(|f| f.picks.s1),
            (KeyCode::Char('t'), _) => self.pick(|f| f.picks.s2),
            (KeyCode::Char('n'), _) => self.pick(|f| f.picks.knee),
            (KeyCode::Enter, _) => return self.open_design(),
            (KeyCode::Char('c'), _) => return self.open_compare(),
            _ => {}
        }
        Vec::new()
    }

    fn on_design_key(&mut self, code: KeyCode) {
        let n = self.n_joints().max(1);
        match code {
            // A full-height plot goes back into the view first, as a zoomed pane does.
            KeyCode::Esc | KeyCode::Backspace if self.signals.full => self.signals.full = false,
            KeyCode::Esc | KeyCode::Backspace => self.view = View::Front,
            KeyCode::Right | KeyCode::Char('l') => self.joint = (self.joint + 1) % n,
            KeyCode::Left | KeyCode::Char('h') => self.joint = (self.joint + n - 1) % n,
            _ => {
                // A signal key brings the signals pane into view (index 1 of DESIGN_PANES).
                if self.signals.on_key(code) {
                    self.design_focus = 1;
                }
            }
        }
    }

    fn on_prompt_key(&mut self, key: KeyEvent) -> Vec<Effect> {
        let Some(prompt) = &mut self.prompt else {
            return Vec::new();
        };
        let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
        match key.code {
            KeyCode::Esc => self.prompt = None,
            KeyCode::Enter => return self.confirm_export(),
            KeyCode::Backspace => {
                prompt.path.pop();
            }
            KeyCode::Char('u') if ctrl => prompt.path.clear(),
            KeyCode::Char(c) if !ctrl => prompt.path.push(c),
            _ => {}
        }
        Vec::new()
    }

    fn confirm_export(&mut self) -> Vec<Effect> {
        let Some(prompt) = self.prompt.take() else {
            return Vec::new();
        };
        let path = prompt.path.trim();
        if path.is_empty() {
            self.message = Some(error("export cancelled: no path".into()));
            return Vec::new();
        }
        self.message = Some(info(format!("exporting {path}...")));
        vec![Effect::Export {
            path: PathBuf::from(path),
            design: prompt.design,
            seed: self.run.seed,
            generation: prompt.generation,
        }]
    }

    fn open_prompt(&mut self) {
        let target = match self.view {
            View::Design => self
                .inspect
                .as_ref()
                .map(|i| (i.design.clone(), i.generation, i.number)),
            View::Front | View::Compare => self.selected_target(),
        };
        match target {
            Some((design, generation, number)) => {
                self.prompt = Some(Prompt {
                    path: format!("design-g{generation}-{number}.toml"),
                    design,
                    generation,
                });
            }
            None => self.message = Some(error("no design to export yet".into())),
        }
    }

    /// The selected design, its generation and its number.
    fn selected_target(&self) -> Option<(Design, usize, usize)> {
        let front = self.front.as_ref()?;
        let i = self.selected?;
        let e = front.entries.get(i)?;
        Some((
            Design::from_vector(&e.x, self.n_joints()),
            front.generation,
            i + 1,
        ))
    }

    fn open_design(&mut self) -> Vec<Effect> {
        let (Some((design, generation, number)), Some(entry)) =
            (self.selected_target(), self.selected_entry().cloned())
        else {
            return Vec::new();
        };
        let request = self.next_request;
        self.next_request += 1;
        self.inspect = Some(Inspect {
            request,
            entry,
            design: design.clone(),
            generation,
            number,
            sim: SimState::Running { ticks: 0 },
        });
        self.view = View::Design;
        self.joint = 0;
        vec![Effect::Simulate { request, design }]
    }

    fn toggle_pause(&mut self) -> Vec<Effect> {
        match self.run.state {
            RunState::Starting | RunState::Running => {
                self.run.state = RunState::Paused;
                vec![Effect::Pause]
            }
            RunState::Paused => {
                self.run.state = if self.run.generation.is_some() {
                    RunState::Running
                } else {
                    RunState::Starting
                };
                vec![Effect::Resume]
            }
            RunState::Finished | RunState::Failed => {
                self.message = Some(info("the run has ended; r starts a new one".into()));
                Vec::new()
            }
        }
    }

    /// A new run with the next seed; the front view starts over, an open design stays.
    fn restart(&mut self) -> Vec<Effect> {
        self.run = Run::new(self.run.id + 1, self.run.seed.wrapping_add(1));
        self.front = None;
        self.selected = None;
        self.message = Some(info(format!("restarted with seed {}", self.run.seed)));
        self.start()
    }

    fn cycle_focus(&mut self, forward: bool) {
        let (focus, n) = match (self.view, &mut self.compare) {
            (View::Front, _) => (&mut self.front_focus, FRONT_PANES.len()),
            (View::Design, _) => (&mut self.design_focus, DESIGN_PANES.len()),
            (View::Compare, Some(c)) => (&mut c.focus, COMPARE_PANES.len()),
            (View::Compare, None) => return,
        };
        *focus = if forward {
            (*focus + 1) % n
        } else {
            (*focus + n - 1) % n
        };
        if self.view == View::Front && self.front_focus > 0 {
            self.shown_plot = self.front_focus - 1;
        }
    }

    fn sort_by(&mut self, objective: usize) {
        let descending = self.sort.objective == objective && !self.sort.descending;
        self.sort = Sort {
            objective,
            descending,
        };
        if let Some(front) = &mut self.front {
            front.sort_by(self.sort);
        }
    }

    fn pick(&mut self, which: fn(&Front) -> Option<usize>) {
        if let Some(i) = self.front.as_ref().and_then(which) {
            self.selected = Some(i);
        }
    }

    pub fn selected_row(&self) -> Option<usize> {
        self.front.as_ref()?.row_of(self.selected?)
    }

    fn move_row(&mut self, delta: isize) {
        let Some(front) = &self.front else { return };
        let last = front.order.len().saturating_sub(1) as isize;
        if front.order.is_empty() {
            return;
        }
        let row = self.selected_row().unwrap_or(0) as isize;
        let next = row.saturating_add(delta).clamp(0, last) as usize;
        self.selected = Some(front.order[next]);
    }

    fn step_along(&mut self, axis: usize, forward: bool) {
        if let (Some(front), Some(i)) = (&self.front, self.selected) {
            self.selected = Some(front.step_along(i, axis, forward));
        }
    }

    fn on_mouse(&mut self, mouse: MouseEvent) {
        if self.view != View::Front || self.help || self.prompt.is_some() {
            return;
        }
        match mouse.kind {
            MouseEventKind::Down(MouseButton::Left) => self.click(mouse.column, mouse.row),
            MouseEventKind::ScrollDown => self.move_row(1),
            MouseEventKind::ScrollUp => self.move_row(-1),
            _ => {}
        }
    }

    /// Selects the design nearest a click on a plot, or the clicked table row.
    fn click(&mut self, column: u16, row: u16) {
        let at = Position::new(column, row);
        let l = layout::front(self.size, self.shown_plot);
        for &(projection, rect) in &l.plots {
            let canvas = layout::plot(layout::inner(rect)).canvas;
            if canvas.contains(at) {
                self.front_focus = projection + 1;
                self.shown_plot = projection;
                if let Some(i) = self.nearest(projection, canvas, at) {
                    self.selected = Some(i);
                }
                return;
            }
        }
        let body = layout::table_body(l.table);
        if body.contains(at) {
            self.front_focus = 0;
            let visible = usize::from(body.height);
            let Some(front) = &self.front else { return };
            let selected = self.selected_row().unwrap_or(0);
            let offset = layout::table_offset(selected, visible, front.order.len());
            if let Some(&i) = front.order.get(offset + usize::from(row - body.y)) {
                self.selected = Some(i);
            }
        }
    }

    /// The entry drawn nearest to cell `at`, measuring in cells (rows count double: a cell is
    /// about twice as tall as wide).
    fn nearest(&self, projection: usize, canvas: Rect, at: Position) -> Option<usize> {
        let front = self.front.as_ref()?;
        let (a, b) = PROJECTIONS[projection];
        let ([x0, x1], [y0, y1]) = (front.scales[a].bounds(), front.scales[b].bounds());
        let cx = f64::from(at.x - canvas.x) + 0.5;
        let cy = f64::from(at.y - canvas.y) + 0.5;
        let distance = |i: usize| {
            let px = (front.plot_value(i, a) - x0) / (x1 - x0) * f64::from(canvas.width);
            let py = (y1 - front.plot_value(i, b)) / (y1 - y0) * f64::from(canvas.height);
            (px - cx).powi(2) + (2.0 * (py - cy)).powi(2)
        };
        (0..front.entries.len()).min_by(|&i, &j| distance(i).total_cmp(&distance(j)))
    }
}

fn info(text: String) -> Message {
    Message { error: false, text }
}

fn error(text: String) -> Message {
    Message { error: true, text }
}
