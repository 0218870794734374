//! The compare view's state: two or more designs side by side, each re-simulated for its
//! margins and signals. `c` on the front compares the pins when two or more are pinned, and
//! otherwise the selected design with S1, S2 and the knee.

use ratatui::crossterm::event::KeyCode;

use super::app::{App, Message, SimState, View};
use super::event::Effect;
use super::front::Entry;
use crate::design::{Constraint, Design, Margin};

/// The panes of the compare view, in Tab order.
pub const COMPARE_PANES: [&str; 2] = ["sheet", "signals"];
/// Rows a page key scrolls the sheet.
const PAGE: usize = 10;

/// Joints the sheet's motor, reducer and gain rows show at a time; `←`/`→` pages.
pub const SHEET_JOINTS: usize = 3;

/// Rows of the compare sheet for `joints` joints shown and `constraints` margin rows: four
/// section titles, the three objectives and the re-simulated verdict, the worst margin of
/// each constraint, a motor per joint, the six gains per joint, and with `reducers` a
/// section of one reducer per joint.
pub fn sheet_len(joints: usize, constraints: usize, reducers: bool) -> usize {
    let reducer_rows = if reducers { 1 + joints } else { 0 };
    4 + 3 + 1 + constraints + 7 * joints + reducer_rows
}

/// The joints the sheet shows: the page of [`SHEET_JOINTS`] that holds `focus`.
pub fn sheet_joints(n_joints: usize, focus: usize) -> std::ops::Range<usize> {
    crate::tui::render::joint_page::window(n_joints, focus, SHEET_JOINTS)
}

/// The margin rows of the sheet: every constraint any entry reports.
pub fn sheet_constraints(entries: &[CompareEntry]) -> Vec<Constraint> {
    crate::tui::margins::margin_rows(entries.iter().flat_map(|e| &e.margins))
}

/// One design in the compare view.
#[derive(Debug, Clone, PartialEq)]
pub struct CompareEntry {
    /// How the design is named: its number in the table.
    pub id: String,
    /// Why it is compared: `selected`, `S1`, `S2`, `knee`, joined when it is several.
    pub label: String,
    pub design: Design,
    /// As the optimizer found them.
    pub objectives: [f64; 3],
    /// Per constraint and joint; empty until known (the re-simulation fills them in).
    pub margins: Vec<Margin>,
    /// The re-simulation asked for under `request`.
    pub request: u64,
    pub sim: SimState,
}

impl CompareEntry {
    /// The smallest margin of constraint `c` over the joints, with its joint.
    pub fn worst(&self, c: Constraint) -> Option<(f64, usize)> {
        self.margins
            .iter()
            .filter(|m| m.constraint == c)
            .map(|m| (m.margin, m.joint))
            .min_by(|a, b| a.0.total_cmp(&b.0))
    }
}

#[derive(Debug, Clone, PartialEq)]
pub struct Compare {
    pub entries: Vec<CompareEntry>,
    /// Index into [`COMPARE_PANES`].
    pub focus: usize,
    /// First sheet row shown.
    pub scroll: usize,
}

impl Compare {
    pub fn new(entries: Vec<CompareEntry>) -> Self {
        Compare {
            entries,
            focus: 0,
            scroll: 0,
        }
    }

    /// The simulations the entries still wait for.
    pub fn effects(&self) -> Vec<Effect> {
        self.entries
            .iter()
            .filter(|e| matches!(e.sim, SimState::Running { .. }))
            .map(|e| Effect::Simulate {
                request: e.request,
                design: e.design.clone(),
            })
            .collect()
    }

    /// Files a finished re-simulation under the entry that asked for it.
    pub fn simulated(&mut self, request: u64, result: &Result<Box<super::Simulation>, String>) {
        for e in self.entries.iter_mut().filter(|e| e.request == request) {
            e.sim = match result {
                Ok(sim) => {
                    if e.margins.is_empty() {
                        e.margins = sim.outcome.margins.clone();
                    }
                    SimState::Done(sim.clone())
                }
                Err(err) => SimState::Failed(err.clone()),
            };
        }
    }
}

impl App {
    /// `c`: the pins side by side when two or more are pinned; otherwise the selected design
    /// beside S1, S2 and the knee, each once.
    pub fn open_compare(&mut self) -> Vec<Effect> {
        let picked = if self.pins.len() >= 2 {
            self.pins
                .iter()
                .map(|p| (p.entry.clone(), vec!["pinned"]))
                .collect()
        } else {
            self.selection_and_picks()
        };
        if picked.len() < 2 {
            self.message = Some(Message {
                error: true,
                text: "nothing to compare: pin two designs (b), or select one other than S1, S2 \
                       and the knee"
                    .into(),
            });
            return Vec::new();
        }
        let mut entries = Vec::with_capacity(picked.len());
        for (e, labels) in picked {
            entries.push(CompareEntry {
                id: crate::design::front::id_label(e.id),
                label: labels.join(" "),
                design: self.genes.design(&e.x),
                objectives: e.objectives,
                margins: Vec::new(),
                request: self.next_request,
                sim: SimState::Running { ticks: 0 },
            });
            self.next_request += 1;
        }
        let compare = Compare::new(entries);
        let effects = compare.effects();
        self.compare = Some(compare);
        self.view = View::Compare;
        effects
    }

    /// The selected design and the front's S1, S2 and knee, each once, with the names it has.
    fn selection_and_picks(&self) -> Vec<(Entry, Vec<&'static str>)> {
        let Some(front) = &self.front else {
            return Vec::new();
        };
        let p = front.picks;
        let selected = self.selected_entry().cloned();
        let picks = [(p.s1, "S1"), (p.s2, "S2"), (p.knee, "knee")]
            .into_iter()
            .filter_map(|(i, label)| Some((front.entries.get(i?)?.clone(), label)));
        let mut picked: Vec<(Entry, Vec<&'static str>)> = Vec::new();
        for (e, label) in selected.map(|e| (e, "selected")).into_iter().chain(picks) {
            match picked.iter_mut().find(|(f, _)| f.id == e.id) {
                Some((_, labels)) => labels.push(label),
                None => picked.push((e, vec![label])),
            }
        }
        picked
    }

    pub(crate) fn on_compare_key(&mut self, code: KeyCode) {
        let n = self.n_joints().max(1);
        let Some(compare) = &mut self.compare else {
            self.view = View::Front;
            return;
        };
        let sheet = compare.focus == 0;
        let reducers = self
            .loaded
            .scenario
            .actuators
            .iter()
            .any(|a| !a.reducer_choices.is_empty());
        let last = sheet_len(
            sheet_joints(n, self.joint).len(),
            sheet_constraints(&compare.entries).len(),
            reducers,
        );
        match code {
            KeyCode::Esc | KeyCode::Backspace if self.signals.full => self.signals.full = false,
            KeyCode::Esc | KeyCode::Backspace => self.view = View::Front,
            KeyCode::Right | KeyCode::Char('l') => self.joint = (self.joint + 1) % n,
            KeyCode::Left | KeyCode::Char('h') => self.joint = (self.joint + n - 1) % n,
            KeyCode::Down | KeyCode::Char('j') if sheet => {
                compare.scroll = (compare.scroll + 1).min(last)
            }
            KeyCode::Up | KeyCode::Char('k') if sheet => {
                compare.scroll = compare.scroll.saturating_sub(1)
            }
            KeyCode::PageDown => compare.scroll = (compare.scroll + PAGE).min(last),
            KeyCode::PageUp => compare.scroll = compare.scroll.saturating_sub(PAGE),
            KeyCode::Home | KeyCode::Char('g') => compare.scroll = 0,
            _ => {
                if self.signals.on_key(code) {
                    // Zoom, plot and content keys act on the overlaid signals: show them.
                    compare.focus = 1;
                }
            }
        }
    }
}
