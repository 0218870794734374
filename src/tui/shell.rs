//! The shell around the [`App`]: owns the terminal and the threads, fans terminal input,
//! signals and worker results into one channel, and carries out the app's effects.

use std::io::{self, Stdout};
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc::{self, Receiver, RecvTimeoutError, Sender};
use std::sync::Arc;
use std::thread::{self, JoinHandle};
use std::time::Duration;

use ratatui::backend::CrosstermBackend;
use ratatui::crossterm::event::{self as term, DisableMouseCapture, EnableMouseCapture};
use ratatui::crossterm::execute;
use ratatui::crossterm::terminal::{
    disable_raw_mode, enable_raw_mode, EnterAlternateScreen, LeaveAlternateScreen,
};
use ratatui::Terminal;
use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

use crate::design::run_dir::{Intent, RunDir, RunDirError, PINS};
use crate::moo::{Checkpoint, Config};
use crate::scenario::Loaded;

use super::app::{run_dir_for, App, Browse, Options, TICK_SECONDS};
use super::event::{Effect, Event};
use super::pins::Pin;
use super::render;
use super::worker::{self, Optimizer, Persist};

/// How often the input thread looks up from waiting to check that it should go on.
const INPUT_POLL: Duration = Duration::from_millis(100);

/// What the shell needs beyond the app's options.
pub struct Settings {
    pub options: Options,
    /// The run settings; each run replaces the seed.
    pub config: Config,
    /// Where the first run is saved (taken, so locked, by the caller); runs that `r` starts
    /// go to sibling directories (see [`super::app::run_dir_for`]).
    pub dir: Option<RunDir>,
    /// The first run continues this checkpoint.
    pub resume: Option<Checkpoint>,
    /// Pins saved with the resumed run.
    pub pins: Vec<Pin>,
    /// Browse a saved run instead of searching.
    pub browse: Option<Browse>,
}

type Term = Terminal<CrosstermBackend<Stdout>>;

/// Runs the explorer until the user quits.
pub fn run(loaded: Loaded, settings: Settings) -> anyhow::Result<()> {
    install_panic_hook();
    let mut terminal = TerminalGuard::enter(settings.options.mouse)?;
    let loaded = Arc::new(loaded);
    let (tx, rx) = mpsc::channel();
    let stop_input = Arc::new(AtomicBool::new(false));
    let input = spawn_input(tx.clone(), stop_input.clone())?;
    let signals = Signals::new([SIGTERM, SIGHUP, SIGINT])?;
    let signal_handle = signals.handle();
    let signal_thread = spawn_signals(signals, tx.clone())?;
    let mut app = App::new(loaded.clone(), settings.options);
    app.pins = settings.pins;
    app.browse = settings.browse;
    app.run_dir = settings.dir.as_ref().map(|d| d.path().to_path_buf());
    app.run_dir_base = app.run_dir.clone();
    let watching = Arc::new(AtomicBool::new(false));
    let mut shell = Shell {
        loaded,
        config: settings.config,
        tx,
        optimizer: None,
        retired: Vec::new(),
        jobs: Vec::new(),
        dir: settings.dir.map(Arc::new),
        resume: settings.resume.map(Box::new),
        base: app.run_dir_base.clone(),
        browse: app.browse.clone(),
        stop_watch: watching.clone(),
        watcher: None,
    };
    let result = event_loop(&mut app, &mut shell, &mut terminal.0, &rx);
    shell.shutdown();
    // The input thread is not joined: once the terminal has gone (SIGHUP), crossterm's read
    // may never return. It holds nothing that needs cleaning up, and it stops polling at
    // the next timeout when the terminal is still there.
    stop_input.store(true, Ordering::SeqCst);
    watching.store(true, Ordering::SeqCst);
    if let Some(w) = shell.watcher.take() {
        let _ = w.join();
    }
    drop(input);
    signal_handle.close();
    let _ = signal_thread.join();
    drop(terminal);
    result
}

fn event_loop(
    app: &mut App,
    shell: &mut Shell,
    terminal: &mut Term,
    rx: &Receiver<Event>,
) -> anyhow::Result<()> {
    let size = terminal.size()?;
    app.handle(Event::Resize {
        width: size.width,
        height: size.height,
    });
    if shell.execute_all(app.start(), terminal)? {
        return Ok(());
    }
    loop {
        terminal.draw(|frame| render::draw(frame, app))?;
        let Some(first) = next_event(app, rx) else {
            return Ok(());
        };
        // Handle everything already queued before drawing again, so that a burst of reports
        // or key repeats costs one frame.
        let mut quit = shell.execute_all(app.handle(first), terminal)?;
        while let (false, Ok(event)) = (quit, rx.try_recv()) {
            quit = shell.execute_all(app.handle(event), terminal)?;
        }
        if quit {
            return Ok(());
        }
    }
}

/// Blocks for the next event; while the app animates, a tick stands in after a while.
fn next_event(app: &App, rx: &Receiver<Event>) -> Option<Event> {
    if app.animating() {
        match rx.recv_timeout(Duration::from_secs_f64(TICK_SECONDS)) {
            Ok(event) => Some(event),
            Err(RecvTimeoutError::Timeout) => Some(Event::Tick),
            Err(RecvTimeoutError::Disconnected) => None,
        }
    } else {
        rx.recv().ok()
    }
}

struct Shell {
    loaded: Arc<Loaded>,
    config: Config,
    tx: Sender<Event>,
    optimizer: Option<Optimizer>,
    /// Cancelled runs still finishing their last generation.
    retired: Vec<Optimizer>,
    /// Simulations and exports under way.
    jobs: Vec<JoinHandle<()>>,
    /// Where the current run is saved.
    dir: Option<Arc<RunDir>>,
    /// The checkpoint the first run continues, until it starts.
    resume: Option<Box<Checkpoint>>,
    /// The first run's directory, which names the later runs'.
    base: Option<PathBuf>,
    browse: Option<Browse>,
    stop_watch: Arc<AtomicBool>,
    watcher: Option<JoinHandle<()>>,
}

impl Shell {
    /// Carries out effects in order; true once one of them is Quit.
    fn execute_all(&mut self, effects: Vec<Effect>, terminal: &mut Term) -> anyhow::Result<bool> {
        for effect in effects {
            if self.execute(effect, terminal)? {
                return Ok(true);
            }
        }
        Ok(false)
    }

    fn execute(&mut self, effect: Effect, terminal: &mut Term) -> anyhow::Result<bool> {
        self.jobs.retain(|j| !j.is_finished());
        self.retired.retain(|o| !o.is_finished());
        match effect {
            Effect::StartRun { run, seed } => {
                // The old run finishes its generation on its own, so that a restart never
                // waits for it; its reports carry the old run id, which the app ignores.
                if let Some(old) = self.optimizer.take() {
                    old.cancel();
                    self.retired.push(old);
                }
                let config = Config {
                    seed,
                    ..self.config.clone()
                };
                if run > 0 {
                    self.dir = match self.next_dir(run) {
                        Ok(dir) => dir,
                        Err(e) => {
                            let error = Some(format!("cannot start run {run}: {e}"));
                            let _ = self.tx.send(Event::RunEnded { run, error });
                            return Ok(false);
                        }
                    };
                }
                let persist = Persist {
                    resume: self.resume.take(),
                    dir: self.dir.clone(),
                };
                self.optimizer = Some(Optimizer::spawn_with(
                    self.loaded.clone(),
                    config,
                    run,
                    self.tx.clone(),
                    persist,
                )?);
            }
            Effect::Discard => self.optimizer.iter().for_each(Optimizer::discard),
            Effect::SavePins(text) => {
                if let Some(dir) = &self.dir {
                    let result = dir.write(PINS, text.as_bytes()).map_err(|e| e.to_string());
                    let _ = self.tx.send(Event::PinsSaved(result));
                }
            }
            Effect::Watch => {
                if let (Some(b), None) = (&self.browse, &self.watcher) {
                    self.watcher = Some(worker::watch(
                        self.loaded.clone(),
                        b.dir.clone(),
                        b.follow,
                        self.tx.clone(),
                        self.stop_watch.clone(),
                    )?);
                }
            }
            Effect::Pause => self.optimizer.iter().for_each(Optimizer::pause),
            Effect::Resume => self.optimizer.iter().for_each(Optimizer::resume),
            Effect::Simulate { request, design } => {
                let loaded = self.loaded.clone();
                self.job("simulate", move || Event::Simulated {
                    request,
                    result: worker::simulate(&loaded, &design).map(Box::new),
                })?;
            }
            Effect::Export {
                path,
                target,
                seed,
                overwrite,
            } => {
                let loaded = self.loaded.clone();
                self.job("export", move || Event::Exported {
                    result: worker::export(&loaded, &path, target, seed, overwrite).map(|_| ()),
                    path,
                })?;
            }
            Effect::MouseCapture(on) => {
                let out = terminal.backend_mut();
                if on {
                    execute!(out, EnableMouseCapture)?;
                } else {
                    execute!(out, DisableMouseCapture)?;
                }
            }
            Effect::Quit => return Ok(true),
        }
        Ok(false)
    }

    /// The directory of run `run`, a new one beside the first run's.
    fn next_dir(&self, run: u64) -> Result<Option<Arc<RunDir>>, RunDirError> {
        match &self.base {
            Some(base) => Ok(Some(Arc::new(RunDir::open(
                &run_dir_for(base, run),
                Intent::New,
            )?))),
            None => Ok(None),
        }
    }

    /// Runs `work` on its own thread and sends what it returns.
    fn job(&mut self, name: &str, work: impl FnOnce() -> Event + Send + 'static) -> io::Result<()> {
        let tx = self.tx.clone();
        let handle = thread::Builder::new().name(name.into()).spawn(move || {
            let _ = tx.send(work());
        })?;
        self.jobs.push(handle);
        Ok(())
    }

    /// Stops the optimizers after their current generation and waits for every thread.
    fn shutdown(&mut self) {
        for optimizer in self
            .optimizer
            .take()
            .into_iter()
            .chain(self.retired.drain(..))
        {
            optimizer.stop();
        }
        for job in self.jobs.drain(..) {
            let _ = job.join();
        }
    }
}

/// Reads the terminal and forwards the events the app cares about. Key releases and repeats
/// (reported by some terminals) are dropped here, so that a key press acts once.
fn spawn_input(tx: Sender<Event>, stop: Arc<AtomicBool>) -> io::Result<JoinHandle<()>> {
    thread::Builder::new().name("input".into()).spawn(move || {
        while !stop.load(Ordering::SeqCst) {
            match term::poll(INPUT_POLL) {
                Ok(false) => continue,
                Ok(true) => {}
                Err(_) => return,
            }
            let event = match term::read() {
                Ok(term::Event::Key(k)) if k.kind == term::KeyEventKind::Press => Event::Key(k),
                Ok(term::Event::Mouse(m)) => Event::Mouse(m),
                Ok(term::Event::Resize(width, height)) => Event::Resize { width, height },
                Ok(_) => continue,
                Err(_) => return,
            };
            if tx.send(event).is_err() {
                return;
            }
        }
    })
}

/// SIGTERM, SIGHUP (the SSH session went away) and SIGINT from outside (`kill -INT`; in raw
/// mode Ctrl-C arrives as a key) quit like `q` does, so that the terminal is restored and the
/// optimizer joined.
fn spawn_signals(mut signals: Signals, tx: Sender<Event>) -> io::Result<JoinHandle<()>> {
    thread::Builder::new()
        .name("signals".into())
        .spawn(move || {
            if signals.forever().next().is_some() {
                let _ = tx.send(Event::Terminate);
            }
        })
}

/// Raw mode, the alternate screen and mouse capture, undone on drop.
struct TerminalGuard(Term);

impl TerminalGuard {
    fn enter(mouse: bool) -> io::Result<Self> {
        enable_raw_mode()?;
        let entered = Self::screen(mouse);
        if entered.is_err() {
            restore_terminal();
        }
        entered
    }

    fn screen(mouse: bool) -> io::Result<Self> {
        let mut out = io::stdout();
        execute!(out, EnterAlternateScreen)?;
        if mouse {
            execute!(out, EnableMouseCapture)?;
        }
        Ok(TerminalGuard(Terminal::new(CrosstermBackend::new(out))?))
    }
}

impl Drop for TerminalGuard {
    fn drop(&mut self) {
        restore_terminal();
    }
}

fn restore_terminal() {
    // Best effort: each step is worth trying even if another failed.
    let _ = disable_raw_mode();
    let _ = execute!(
        io::stdout(),
        DisableMouseCapture,
        LeaveAlternateScreen,
        ratatui::crossterm::cursor::Show
    );
}

/// Restores the terminal before the panic message prints, whichever thread panicked. A
/// panic off the main thread then ends the process: the UI cannot go on without its worker,
/// and drawing on a restored terminal would garble it.
fn install_panic_hook() {
    let previous = std::panic::take_hook();
    std::panic::set_hook(Box::new(move |info| {
        restore_terminal();
        previous(info);
        if thread::current().name() != Some("main") {
            std::process::exit(101);
        }
    }));
}
