//! What flows into the app (events, from the terminal and from workers, all through one
//! channel) and what flows out of it (effects, which the shell carries out).

use std::path::PathBuf;

use ratatui::crossterm::event::{KeyEvent, MouseEvent};

use crate::design::{Design, Outcome};
use crate::moo::GenerationReport;
use crate::sim::trace::Trace;

#[derive(Debug, Clone)]
pub enum Event {
    Key(KeyEvent),
    Mouse(MouseEvent),
    Resize {
        width: u16,
        height: u16,
    },
    /// A generation of run `run` finished.
    Report {
        run: u64,
        report: Box<GenerationReport>,
    },
    /// The hypervolume of every generation of run `run` so far (a resumed or browsed run).
    History {
        run: u64,
        hypervolume: Vec<f64>,
    },
    /// Run `run` was saved to its directory as of `generation`, or failed to be.
    Saved {
        run: u64,
        generation: usize,
        result: Result<(), String>,
    },
    /// The pins were written to the run directory, or failed to be.
    PinsSaved(Result<(), String>),
    /// Run `run` stopped: reached its last generation, or failed with the message.
    RunEnded {
        run: u64,
        error: Option<String>,
    },
    /// The re-simulation asked for under `request` finished.
    Simulated {
        request: u64,
        result: Result<Box<Simulation>, String>,
    },
    Exported {
        path: PathBuf,
        result: Result<(), ExportError>,
    },
    /// Time passes while something is in progress (drives the spinner).
    Tick,
    /// SIGTERM, SIGHUP or SIGINT: quit as if asked to.
    Terminate,
}

/// A re-simulated design.
#[derive(Debug, Clone, PartialEq)]
pub struct Simulation {
    pub outcome: Outcome,
    /// The run's signals, thinned for drawing (of the first load case).
    pub trace: Trace,
    /// With several load cases, each case on its own (its outcome and signals), in order;
    /// empty with one.
    pub cases: Vec<Simulation>,
}

/// What an export writes: a design, its id and the generation that found it.
#[derive(Debug, Clone, PartialEq)]
pub struct Target {
    pub design: Design,
    pub id: u64,
    pub generation: usize,
}

#[derive(Debug, Clone, PartialEq)]
pub enum ExportError {
    /// The file exists and the export was not told to replace it.
    Exists(Target),
    Failed(String),
}

#[derive(Debug, Clone, PartialEq)]
pub enum Effect {
    /// Stop any run under way and start run `run` with `seed`.
    StartRun {
        run: u64,
        seed: u64,
    },
    Pause,
    Resume,
    Simulate {
        request: u64,
        design: Design,
    },
    /// Write `target`'s design file; an existing file only with `overwrite`.
    Export {
        path: PathBuf,
        target: Target,
        seed: u64,
        overwrite: bool,
    },
    MouseCapture(bool),
    /// Write `pins.toml` (this text) into the run directory.
    SavePins(String),
    /// The run under way is not to be saved when it stops (before `Quit` or `StartRun`).
    Discard,
    /// Load the browsed run directory, and reload it as it changes when following it.
    Watch,
    /// Stop everything, saving the run under way unless discarded, and leave.
    Quit,
}
