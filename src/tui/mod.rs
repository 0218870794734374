//! The interactive design explorer: a live NSGA-II run, its three-objective front, and any
//! design on it re-simulated, inspected and exported.
//!
//! - [`app`]: the state machine (`App::handle(event) -> effects`), free of threads and I/O;
//! - [`render`]: free functions drawing an `&App`;
//! - [`shell`]: the terminal, the threads and the effects;
//! - [`worker`]: the optimizer run, re-simulations and exports, off the UI thread.

pub mod app;
pub mod compare;
pub mod event;
pub mod filter;
pub mod front;
pub mod layout;
pub mod margins;
pub mod pins;
pub mod render;
pub mod shell;
pub mod signals;
pub mod theme;
pub mod worker;

pub use app::{App, Options};
pub use event::{Effect, Event, Simulation};
pub use shell::{run, Settings};
pub use theme::Theme;
