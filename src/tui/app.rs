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

use crate::design::decision::Genes;
use crate::design::front::id_label;
use crate::design::Design;
use crate::scenario::Loaded;

use super::compare::{Compare, COMPARE_PANES};
use super::event::{Effect, Event, ExportError, Simulation, Target};
use super::filter::FilterDialog;
use super::front::{Column, Entry, Filter, Front, Sort};
use super::layout::{self, PROJECTIONS};
use super::pins::{self, Pin};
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
    /// The design's id (its evaluation number), shown `e<N>`.
    pub id: u64,
    pub sim: SimState,
}

/// The selected design. It follows the design, not the table row: when the design leaves
/// the front it stays selected, with the data of the last front that held it, until the user
/// selects another.
#[derive(Debug, Clone, PartialEq)]
pub struct Selection {
    pub entry: Entry,
    /// The last generation whose front held the design.
    pub generation: usize,
    /// The first generation whose front no longer held it.
    pub off_since: Option<usize>,
    /// Picked by the user. Until then the explorer keeps its own pick, the current knee, so
    /// that a fresh run never shows a design the user did not choose as "off the front".
    pub chosen: bool,
}

/// The export path being edited, and what it will export.
#[derive(Debug, Clone, PartialEq)]
pub struct Prompt {
    pub path: String,
    pub target: Target,
    /// The file exists: the prompt now asks whether to replace it.
    pub confirm_overwrite: bool,
}

/// A question the status line asks before acting.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Confirm {
    /// Quit with generations not yet saved.
    Quit,
    /// Start a new run with generations of this one not yet saved.
    Restart,
}

/// A finished or running run read from its directory instead of searched here.
#[derive(Debug, Clone, PartialEq)]
pub struct Browse {
    pub dir: PathBuf,
    /// Reloaded as its writer saves it.
    pub follow: bool,
}

#[derive(Debug, Clone, PartialEq)]
pub struct Message {
    pub error: bool,
    pub text: String,
}

pub struct App {
    pub loaded: Arc<Loaded>,
    /// The decision-vector layout of `loaded`, made once: rows of the front decode through it
    /// at every frame.
    pub genes: Genes,
    pub marker: Marker,
    pub theme: Theme,
    pub generations: usize,
    pub population: usize,
    pub size: Rect,
    pub mouse: bool,
    pub run: Run,
    pub front: Option<Front>,
    pub selection: Option<Selection>,
    pub sort: Sort,
    pub filter: Filter,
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
    /// First line of the help overlay shown: it scrolls where the terminal is too short.
    pub help_scroll: u16,
    pub message: Option<Message>,
    pub pins: Vec<Pin>,
    /// The filter dialog (`f`), while open.
    pub filter_dialog: Option<FilterDialog>,
    /// The pins list (`B`) is open, with this pin selected.
    pub pin_list: Option<usize>,
    pub confirm: Option<Confirm>,
    /// Where the run is saved, when it is.
    pub run_dir: Option<PathBuf>,
    /// The directory of the first run; restarted runs go to siblings ([`run_dir_for`]).
    pub run_dir_base: Option<PathBuf>,
    /// The last generation of this run saved to `run_dir`.
    pub saved: Option<usize>,
    pub browse: Option<Browse>,
    /// Where `~` in the export prompt points.
    pub home: Option<PathBuf>,
    pub(crate) next_request: u64,
    /// Load case whose margins and signals the design view shows (index into the scenario's
    /// cases; `c` cycles).
    pub case: usize,
}

impl App {
    pub fn new(loaded: Arc<Loaded>, opts: Options) -> Self {
        App {
            genes: Genes::new(&loaded.scenario, &loaded.catalog),
            loaded,
            marker: opts.marker,
            theme: opts.theme,
            generations: opts.generations,
            population: opts.population,
            size: Rect::new(0, 0, opts.size.0, opts.size.1),
            mouse: opts.mouse,
            run: Run::new(0, opts.seed),
            front: None,
            selection: None,
            sort: Sort {
                column: Column::Objective(0),
                descending: false,
            },
            filter: Filter::default(),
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
            help_scroll: 0,
            message: None,
            pins: Vec::new(),
            filter_dialog: None,
            pin_list: None,
            confirm: None,
            run_dir: None,
            run_dir_base: None,
            saved: None,
            browse: None,
            home: std::env::var_os("HOME").map(PathBuf::from),
            next_request: 0,
            case: 0,
        }
    }

    /// The effects that open the explorer: the first run, or watching the browsed one.
    pub fn start(&self) -> Vec<Effect> {
        match &self.browse {
            Some(_) => vec![Effect::Watch],
            None => vec![Effect::StartRun {
                run: self.run.id,
                seed: self.run.seed,
            }],
        }
    }

    /// Generations of the search not yet in its run directory (none when nothing saves).
    pub fn unsaved(&self) -> bool {
        self.run_dir.is_some()
            && self.browse.is_none()
            && self.run.generation.is_some()
            && self.saved != self.run.generation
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

    /// The selected design's data: from the current front, or the last front that held it.
    pub fn selected_entry(&self) -> Option<&Entry> {
        self.selection.as_ref().map(|s| &s.entry)
    }

    /// The selected design's entry index in the current front, if it is on it.
    pub fn selected(&self) -> Option<usize> {
        self.front.as_ref()?.find(self.selection.as_ref()?.entry.id)
    }

    /// Selects entry `i` of the current front.
    fn select(&mut self, i: usize) {
        let Some(front) = &self.front else { return };
        if let Some(entry) = front.entries.get(i) {
            self.selection = Some(Selection {
                entry: entry.clone(),
                generation: front.generation,
                off_since: None,
                chosen: true,
            });
        }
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
            Event::History { run, hypervolume } => {
                if run == self.run.id {
                    self.run.hypervolume = hypervolume;
                }
                Vec::new()
            }
            Event::Saved {
                run,
                generation,
                result,
            } => {
                if run == self.run.id {
                    match result {
                        Ok(()) => self.saved = Some(generation),
                        Err(e) => self.message = Some(error(format!("saving the run failed: {e}"))),
                    }
                }
                Vec::new()
            }
            Event::PinsSaved(result) => {
                if let Err(e) = result {
                    self.message = Some(error(format!("saving the pins failed: {e}")));
                }
                Vec::new()
            }
            Event::Simulated { request, result } => {
                self.on_simulated(request, result);
                Vec::new()
            }
            Event::Exported { path, result } => {
                self.on_exported(path, result);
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
        // A resumed or reloaded run repeats generations its history already holds.
        r.hypervolume.truncate(report.generation);
        r.hypervolume.push(report.hypervolume);
        // A followed run may go on after it was last seen finished (a resumed `optimize`).
        if r.state == RunState::Starting || self.browse.is_some() {
            r.state = RunState::Running;
        }
        let front = Front::new(report, self.sort, self.filter);
        match &mut self.selection {
            Some(s) if s.chosen => match front.find(s.entry.id) {
                Some(i) => {
                    s.entry = front.entries[i].clone();
                    s.generation = front.generation;
                    s.off_since = None;
                }
                None => {
                    s.off_since.get_or_insert(front.generation);
                }
            },
            _ => {
                self.selection = front.picks.knee.map(|i| Selection {
                    entry: front.entries[i].clone(),
                    generation: front.generation,
                    off_since: None,
                    chosen: false,
                })
            }
        }
        self.front = Some(front);
    }

    fn on_exported(&mut self, path: PathBuf, result: Result<(), ExportError>) {
        self.message = match result {
            Ok(()) => Some(info(format!("exported {}", path.display()))),
            Err(ExportError::Exists(target)) => {
                self.prompt = Some(Prompt {
                    path: path.display().to_string(),
                    target,
                    confirm_overwrite: true,
                });
                None
            }
            Err(ExportError::Failed(e)) => {
                Some(error(format!("export to {} failed: {e}", path.display())))
            }
        };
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
            // The second Ctrl-C forces the quit (saving, as a quit does).
            if self.confirm.take() == Some(Confirm::Quit) {
                return vec![Effect::Quit];
            }
            return self.quit();
        }
        // A message stays until the user does something else.
        self.message = None;
        if self.help {
            self.on_help_key(key.code);
            return Vec::new();
        }
        if let Some(confirm) = self.confirm.take() {
            return self.on_confirm_key(confirm, key.code);
        }
        if self.prompt.is_some() {
            return self.on_prompt_key(key);
        }
        if self.pin_list.is_some() {
            return self.on_pin_list_key(key.code);
        }
        if self.filter_dialog.is_some() {
            self.on_filter_key(key);
            return Vec::new();
        }
        match key.code {
            KeyCode::Char('?') => self.help = true,
            KeyCode::Char('q') => return self.quit(),
            KeyCode::Char('B') => self.open_pin_list(),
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

    fn quit(&mut self) -> Vec<Effect> {
        if self.unsaved() {
            self.confirm = Some(Confirm::Quit);
            Vec::new()
        } else {
            vec![Effect::Quit]
        }
    }

    /// y saves and goes on, n goes on without saving, anything else stays.
    fn on_confirm_key(&mut self, confirm: Confirm, code: KeyCode) -> Vec<Effect> {
        let save = match code {
            KeyCode::Char('y') => true,
            KeyCode::Char('n') => false,
            _ => return Vec::new(),
        };
        let mut effects = if save {
            Vec::new()
        } else {
            vec![Effect::Discard]
        };
        match confirm {
            Confirm::Quit => effects.push(Effect::Quit),
            Confirm::Restart => effects.extend(self.restart_now()),
        }
        effects
    }

    fn on_front_key(&mut self, code: KeyCode) -> Vec<Effect> {
        let plot = self.front_focus.checked_sub(1).map(|p| PROJECTIONS[p]);
        match (code, plot) {
            (KeyCode::Char('b'), _) => return self.toggle_pin(),
            (KeyCode::Char('f'), _) => self.filter_dialog = Some(FilterDialog::new(&self.filter)),
            (KeyCode::Char('x'), _) => self.set_filter(Filter::default()),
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
            (KeyCode::Char(c @ '1'..='3'), _) => {
                self.sort_by(Column::Objective(c as usize - '1' as usize))
            }
            (KeyCode::Char('4'), _) => self.sort_by(Column::WorstMargin),
            (KeyCode::Char('i'), _) => self.sort_by(Column::Id),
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
            KeyCode::Char('c') => {
                self.case = (self.case + 1) % self.loaded.scenario.cases.len().max(1)
            }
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
        if prompt.confirm_overwrite {
            return match key.code {
                KeyCode::Char('y') => self.export(true),
                KeyCode::Esc | KeyCode::Char('n') => {
                    // Back to editing the path, so another name is one edit away.
                    prompt.confirm_overwrite = false;
                    Vec::new()
                }
                _ => Vec::new(),
            };
        }
        let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
        match key.code {
            KeyCode::Esc => self.prompt = None,
            KeyCode::Enter => return self.export(false),
            KeyCode::Backspace => {
                prompt.path.pop();
            }
            KeyCode::Char('u') if ctrl => prompt.path.clear(),
            KeyCode::Char(c) if !ctrl => prompt.path.push(c),
            _ => {}
        }
        Vec::new()
    }

    /// Writes the prompt's design; an existing file is replaced only with `overwrite`, which
    /// the user gives by answering the worker's refusal.
    fn export(&mut self, overwrite: bool) -> Vec<Effect> {
        let Some(prompt) = self.prompt.take() else {
            return Vec::new();
        };
        let path = prompt.path.trim();
        if path.is_empty() {
            self.message = Some(error("export cancelled: no path".into()));
            return Vec::new();
        }
        let path = expand_home(path, self.home.as_deref());
        self.message = Some(info(format!("exporting {}...", path.display())));
        vec![Effect::Export {
            path,
            target: prompt.target,
            seed: self.run.seed,
            overwrite,
        }]
    }

    /// In the help overlay, the arrows, `j k` and the page keys scroll; any other key closes it.
    fn on_help_key(&mut self, code: KeyCode) {
        let page = 10;
        match code {
            KeyCode::Down | KeyCode::Char('j') => {
                self.help_scroll = self.help_scroll.saturating_add(1)
            }
            KeyCode::Up | KeyCode::Char('k') => {
                self.help_scroll = self.help_scroll.saturating_sub(1)
            }
            KeyCode::PageDown => self.help_scroll = self.help_scroll.saturating_add(page),
            KeyCode::PageUp => self.help_scroll = self.help_scroll.saturating_sub(page),
            _ => {
                self.help = false;
                self.help_scroll = 0;
            }
        }
    }

    fn open_prompt(&mut self) {
        let target = match self.view {
            View::Design => self.inspect.as_ref().map(|i| Target {
                design: i.design.clone(),
                id: i.id,
                generation: i.generation,
            }),
            View::Front | View::Compare => self.selected_target(),
        };
        match target {
            Some(target) => {
                self.prompt = Some(Prompt {
                    path: format!("design-{}.toml", id_label(target.id)),
                    target,
                    confirm_overwrite: false,
                });
            }
            None => self.message = Some(error("no design to export yet".into())),
        }
    }

    /// The selected design, on the front or off it.
    fn selected_target(&self) -> Option<Target> {
        let s = self.selection.as_ref()?;
        Some(Target {
            design: self.genes.design(&s.entry.x),
            id: s.entry.id,
            generation: s.generation,
        })
    }

    fn open_design(&mut self) -> Vec<Effect> {
        let (Some(target), Some(entry)) = (self.selected_target(), self.selected_entry().cloned())
        else {
            return Vec::new();
        };
        let request = self.next_request;
        self.next_request += 1;
        let design = target.design.clone();
        self.inspect = Some(Inspect {
            request,
            entry,
            design: target.design,
            generation: target.generation,
            id: target.id,
            sim: SimState::Running { ticks: 0 },
        });
        self.view = View::Design;
        self.joint = 0;
        vec![Effect::Simulate { request, design }]
    }

    /// The filter dialog: Tab or ↑↓ between fields, typing edits, Enter applies, Esc
    /// cancels.
    fn on_filter_key(&mut self, key: KeyEvent) {
        let Some(dialog) = &mut self.filter_dialog else {
            return;
        };
        let n = dialog.fields.len();
        let ctrl = key.modifiers.contains(KeyModifiers::CONTROL);
        match key.code {
            KeyCode::Esc => self.filter_dialog = None,
            KeyCode::Tab | KeyCode::Down => dialog.focus = (dialog.focus + 1) % n,
            KeyCode::BackTab | KeyCode::Up => dialog.focus = (dialog.focus + n - 1) % n,
            KeyCode::Backspace => {
                dialog.fields[dialog.focus].pop();
            }
            KeyCode::Char('u') if ctrl => dialog.fields[dialog.focus].clear(),
            KeyCode::Char(c) if !ctrl => dialog.fields[dialog.focus].push(c),
            KeyCode::Enter => match dialog.filter() {
                Ok(filter) => {
                    self.filter_dialog = None;
                    self.set_filter(filter);
                }
                Err(e) => dialog.error = Some(e),
            },
            _ => {}
        }
    }

    fn set_filter(&mut self, filter: Filter) {
        self.filter = filter;
        self.arrange();
        let shown = self.front.as_ref().map(|f| f.order.len());
        self.message = match shown {
            Some(n) if !filter.is_empty() => Some(info(format!("{n} designs pass the filter"))),
            _ => None,
        };
    }

    /// Pins the selected design, or unpins it.
    fn toggle_pin(&mut self) -> Vec<Effect> {
        let Some(sel) = &self.selection else {
            return Vec::new();
        };
        let id = sel.entry.id;
        if let Some(k) = self.pins.iter().position(|p| p.number() == id) {
            self.pins.remove(k);
            self.message = Some(info(format!("unpinned {}", id_label(id))));
        } else {
            let pin = Pin::new(&sel.entry, sel.generation, &self.loaded);
            self.pins.push(pin);
            self.message = Some(info(format!("pinned {} · B lists the pins", id_label(id))));
        }
        self.save_pins()
    }

    fn save_pins(&self) -> Vec<Effect> {
        match (&self.run_dir, &self.browse) {
            (Some(_), None) => vec![Effect::SavePins(pins::to_toml(&self.pins))],
            _ => Vec::new(),
        }
    }

    pub fn is_pinned(&self, id: u64) -> bool {
        self.pins.iter().any(|p| p.number() == id)
    }

    fn open_pin_list(&mut self) {
        if self.pins.is_empty() {
            self.message = Some(info("no pins yet: b pins the selected design".into()));
        } else {
            self.pin_list = Some(0);
        }
    }

    /// The pins list: move, select (Enter), open (o), unpin (b or d), close (Esc or B).
    fn on_pin_list_key(&mut self, code: KeyCode) -> Vec<Effect> {
        let Some(at) = self.pin_list else {
            return Vec::new();
        };
        let last = self.pins.len().saturating_sub(1);
        match code {
            KeyCode::Esc | KeyCode::Char('B') | KeyCode::Char('q') => self.pin_list = None,
            KeyCode::Up | KeyCode::Char('k') => self.pin_list = Some(at.saturating_sub(1)),
            KeyCode::Down | KeyCode::Char('j') => self.pin_list = Some((at + 1).min(last)),
            KeyCode::Enter | KeyCode::Char('o') => {
                let Some(id) = self.pins.get(at).map(|p| p.id.clone()) else {
                    return Vec::new();
                };
                self.select_pin(at);
                self.pin_list = None;
                self.message = Some(info(format!("selected {id}")));
                if code == KeyCode::Char('o') {
                    self.view = View::Front;
                    return self.open_design();
                }
            }
            KeyCode::Char('b') | KeyCode::Char('d') | KeyCode::Delete => {
                if at < self.pins.len() {
                    let pin = self.pins.remove(at);
                    self.message = Some(info(format!("unpinned {}", pin.id)));
                }
                self.pin_list = (!self.pins.is_empty()).then(|| at.min(self.pins.len() - 1));
                return self.save_pins();
            }
            _ => {}
        }
        Vec::new()
    }

    /// Selects a pin: its current front data when it is on the front, else its own.
    fn select_pin(&mut self, k: usize) {
        let pin = &self.pins[k];
        let on_front = self.front.as_ref().and_then(|f| f.find(pin.number()));
        match on_front {
            Some(i) => self.select(i),
            None => {
                let since = self.front.as_ref().map(|f| f.generation);
                self.selection = Some(Selection {
                    entry: pin.entry.clone(),
                    generation: pin.generation,
                    off_since: since.filter(|&g| g > pin.generation),
                    chosen: true,
                });
            }
        }
    }

    fn toggle_pause(&mut self) -> Vec<Effect> {
        if self.browse.is_some() {
            self.message = Some(info(
                "browsing a saved run: there is no search to pause".into(),
            ));
            return Vec::new();
        }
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

    /// A new run with the next seed, after asking when this one has unsaved generations.
    fn restart(&mut self) -> Vec<Effect> {
        if self.browse.is_some() {
            self.message = Some(info(
                "browsing a saved run: there is no search to restart".into(),
            ));
            return Vec::new();
        }
        if self.unsaved() {
            self.confirm = Some(Confirm::Restart);
            return Vec::new();
        }
        self.restart_now()
    }

    /// The front view starts over, an open design and the pins stay.
    fn restart_now(&mut self) -> Vec<Effect> {
        self.saved = None;
        if let Some(base) = &self.run_dir_base {
            self.run_dir = Some(run_dir_for(base, self.run.id + 1));
        }
        self.run = Run::new(self.run.id + 1, self.run.seed.wrapping_add(1));
        self.front = None;
        self.selection = None;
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

    /// Sorts by `column`; the same column again reverses the order.
    fn sort_by(&mut self, column: Column) {
        let descending = self.sort.column == column && !self.sort.descending;
        self.sort = Sort { column, descending };
        self.arrange();
    }

    fn arrange(&mut self) {
        if let Some(front) = &mut self.front {
            front.arrange(self.sort, self.filter);
        }
    }

    fn pick(&mut self, which: fn(&Front) -> Option<usize>) {
        if let Some(i) = self.front.as_ref().and_then(which) {
            self.select(i);
        }
    }

    /// The selected design's table row, if it is on the front and passes the filter.
    pub fn selected_row(&self) -> Option<usize> {
        self.front.as_ref()?.row_of(self.selected()?)
    }

    fn move_row(&mut self, delta: isize) {
        let Some(front) = &self.front else { return };
        if front.order.is_empty() {
            return;
        }
        let last = front.order.len() as isize - 1;
        let next = match (self.selected_row(), self.selected_entry()) {
            (Some(row), _) => (row as isize).saturating_add(delta),
            // Off the table: a step down lands on the row after where the design would sort.
            (None, Some(e)) => {
                let at = front.row_for(e) as isize;
                if delta > 0 {
                    at.saturating_add(delta - 1)
                } else {
                    at.saturating_add(delta)
                }
            }
            (None, None) => 0,
        };
        let i = front.order[next.clamp(0, last) as usize];
        self.select(i);
    }

    fn step_along(&mut self, axis: usize, forward: bool) {
        let next = match (&self.front, self.selected()) {
            (Some(front), Some(i)) => Some(front.step_along(i, axis, forward)),
            (Some(front), None) => front.order.first().copied(),
            _ => None,
        };
        if let Some(i) = next {
            self.select(i);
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
                    self.select(i);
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
                self.select(i);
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
        front
            .order
            .iter()
            .copied()
            .min_by(|&i, &j| distance(i).total_cmp(&distance(j)))
    }
}

/// The directory of run `run` of an explorer session whose first run writes to `base`:
/// `base` itself, then `base-r1`, `base-r2`, ... for the runs `r` starts.
pub fn run_dir_for(base: &std::path::Path, run: u64) -> PathBuf {
    if run == 0 {
        return base.to_path_buf();
    }
    let mut name = base.as_os_str().to_owned();
    name.push(format!("-r{run}"));
    PathBuf::from(name)
}

/// `~` or `~/...` under the home directory; any other path as typed.
pub fn expand_home(path: &str, home: Option<&std::path::Path>) -> PathBuf {
    match (path.strip_prefix('~'), home) {
        (Some(""), Some(home)) => home.to_path_buf(),
        (Some(rest), Some(home)) if rest.starts_with('/') => home.join(&rest[1..]),
        _ => PathBuf::from(path),
    }
}

fn info(text: String) -> Message {
    Message { error: false, text }
}

fn error(text: String) -> Message {
    Message { error: true, text }
}
