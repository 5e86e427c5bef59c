//! `brswarm top [RUN_ID]`: a terminal view of a running stack, and `launch --monitor`.
//!
//! Attaches to a run by id (default: the newest under `--runs`, i.e. `launch.run_dir`)
//! and shows, redrawn 4 times a second: every process (pid, state, heartbeat age, CPU %,
//! the core it ran on last and the cores it may use, deadline misses, errors, its status
//! line), the cycle time p50/p99 against the budget, IBR iterations and convergence,
//! deadline misses and late replies, per agent β, samples, ESS, KL bits, best-response
//! time, late replies, planner status, safety state and reason, distance to the goal and
//! pose age, the mocap rate and staleness, the setpoint rate and the safety states.
//!
//! It never disturbs the run: it joins the bus as a watcher ([`Feed`],
//! [`Bus::observe`](brswarm_msgs::Bus::observe): subscribers only, one slot per topic
//! within [`TopicLimits`](brswarm_msgs::TopicLimits), no dead-node clean-up) and reads
//! `/proc`; the watching thread runs at nice 10, so the stack's processes come first.
//!
//! The data model is [`TopState`] (a fold of the messages, tested without a bus), drawn
//! by [`view::render`]; `--once` prints one frame as text ([`view::frame_text`]).
//! Keys: `q` or Esc quits, and so does ctrl-c (in `launch --monitor`, ctrl-c is the
//! launcher's: once lands, twice is the emergency stop; `q` only closes the view).

mod feed;
mod proc_sampler;
mod run_target;
mod top_state;
pub mod view;

#[cfg(test)]
mod tests;

pub use feed::Feed;
pub use proc_sampler::{ProcSampler, ProcStat};
pub use run_target::RunTarget;
pub use top_state::{
    AgentRow, CYCLE_WINDOW, CycleSample, CycleStats, ProcessRow, RATE_WINDOW_NS, Rate, RunInfo, SILENT_AFTER_NS,
    TopState,
};

use std::io::IsTerminal as _;
use std::path::PathBuf;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context, bail};
use brswarm_msgs::monotonic_ns;
use ratatui::crossterm::event::{self, Event, KeyCode, KeyEventKind, KeyModifiers};

/// How often the view reads the bus (its subscribers buffer 64 messages each), and the
/// longest it sleeps waiting for a key.
const POLL: Duration = Duration::from_millis(50);
/// How often the view is redrawn.
const REDRAW: Duration = Duration::from_millis(250);
/// How often `/proc` and the node list are read.
const SAMPLE: Duration = Duration::from_secs(1);
/// The nice value of the watching thread (the stack runs at 0).
pub const WATCH_NICE: i32 = 10;

/// Options of `brswarm top`.
#[derive(Debug, Clone, clap::Args)]
pub struct TopArgs {
    /// The run to watch (default: the newest, the one whose `config.toml` was written last).
    pub run_id: Option<String>,
    /// The folder holding the runs (`launch.run_dir` of the launch; default `runs`).
    #[arg(long, value_name = "DIR", default_value = "runs")]
    pub runs: PathBuf,
    /// Print one frame as text after listening `--wait` seconds, then exit (no terminal
    /// needed; exits non-zero when nothing was heard from the run).
    #[arg(long)]
    pub once: bool,
    /// With `--once`: how long to listen before printing, s.
    #[arg(long, value_name = "S", default_value_t = 2.0)]
    pub wait: f64,
    /// With `--once`: the frame's width, columns.
    #[arg(long, value_name = "COLUMNS", default_value_t = 160)]
    pub width: u16,
}

/// A run being watched: its feed, what is known, and the `/proc` sampler.
pub struct Watch {
    feed: Feed,
    /// What is known of the run.
    pub state: TopState,
    sampler: ProcSampler,
    sampled: Option<Instant>,
}

impl Watch {
    /// Attaches to `target` as watcher `name` (its node's name on the run's bus).
    pub fn open(target: &RunTarget, name: &str) -> anyhow::Result<Self> {
        let feed =
            Feed::open(&target.run_id, name).with_context(|| format!("joining the bus of run {}", target.run_id))?;
        Ok(Self {
            feed,
            state: TopState::new(RunInfo::from_config(&target.run_id, &target.config)),
            sampler: ProcSampler::new(),
            sampled: None,
        })
    }

    /// Reads the bus; once a [`SAMPLE`] period also the node list and `/proc`.
    pub fn poll(&mut self) -> anyhow::Result<()> {
        self.feed.drain(&mut self.state)?;
        if self.sampled.is_none_or(|t| t.elapsed() >= SAMPLE) {
            self.sample()?;
        }
        Ok(())
    }

    fn sample(&mut self) -> anyhow::Result<()> {
        self.sampled = Some(Instant::now());
        self.state.on_nodes(&self.feed.nodes()?);
        for pid in self.state.live_pids() {
            let stat = self.sampler.sample(pid);
            if stat.is_none() {
                self.sampler.forget(pid);
            }
            self.state.on_proc(pid, stat);
        }
        Ok(())
    }
}

/// Lowers the calling thread's priority to [`WATCH_NICE`] (on Linux the nice value is
/// per thread): the watcher never takes a core from the stack. A failure is ignored
/// (the view still works, at normal priority).
pub fn lower_priority() {
    // SAFETY: setpriority(2) on the calling thread (who = 0) with a valid nice value.
    let _ = unsafe { libc::setpriority(libc::PRIO_PROCESS, 0, WATCH_NICE) };
}

/// What ctrl-c does in the interactive view.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum CtrlC {
    /// Quits the view (`brswarm top`).
    Quits,
    /// Is the launcher's (`launch --monitor`): raises SIGINT in this process, so the
    /// launcher's own handler lands the drones (twice: emergency stop). The terminal is
    /// in raw mode, so the key does not raise it by itself.
    Signals,
}

/// The interactive view of `watch` on this terminal (alternate screen, raw mode) until
/// `q`/Esc, ctrl-c (see [`CtrlC`]) or `stop` is set; `log` is shown at the bottom.
/// The terminal is restored on every exit, an error included.
pub fn interactive(
    watch: &mut Watch,
    ctrl_c: CtrlC,
    log: Option<&Mutex<Vec<String>>>,
    stop: Option<&AtomicBool>,
) -> anyhow::Result<()> {
    let mut terminal = ratatui::try_init().context("setting up the terminal")?;
    let result = (|| -> anyhow::Result<()> {
        let hint = match ctrl_c {
            CtrlC::Quits => "q quits",
            CtrlC::Signals => "q closes the view · ctrl-c lands, twice: emergency stop",
        };
        let mut drawn: Option<Instant> = None;
        loop {
            if stop.is_some_and(|s| s.load(Ordering::Relaxed)) {
                return Ok(());
            }
            watch.poll()?;
            if drawn.is_none_or(|t| t.elapsed() >= REDRAW) {
                let lines = log.map(|l| l.lock().unwrap_or_else(|e| e.into_inner()).clone()).unwrap_or_default();
                terminal.draw(|f| view::render(f, &watch.state, monotonic_ns(), &lines, hint))?;
                drawn = Some(Instant::now());
            }
            if event::poll(POLL)?
                && let Event::Key(key) = event::read()?
                && key.kind == KeyEventKind::Press
            {
                match key.code {
                    KeyCode::Char('q') | KeyCode::Esc => return Ok(()),
                    KeyCode::Char('c') if key.modifiers.contains(KeyModifiers::CONTROL) => match ctrl_c {
                        CtrlC::Quits => return Ok(()),
                        // SAFETY: raise(3) with a valid signal; the process's handler counts it.
                        CtrlC::Signals => unsafe {
                            libc::raise(libc::SIGINT);
                        },
                    },
                    _ => {}
                }
            }
        }
    })();
    ratatui::try_restore().context("restoring the terminal")?;
    result
}

/// `brswarm top`.
pub fn run(args: &TopArgs) -> anyhow::Result<()> {
    let target = RunTarget::find(&args.runs, args.run_id.as_deref())?;
    brswarm_msgs::init_iceoryx_log_level();
    lower_priority();
    let name = format!("top-{}", std::process::id());
    let mut watch = Watch::open(&target, &name)?;
    if args.once {
        if !(args.wait.is_finite() && args.wait >= 0.0) {
            bail!("--wait {}: must be a number of seconds >= 0", args.wait);
        }
        let until = Instant::now() + Duration::from_secs_f64(args.wait);
        while Instant::now() < until {
            watch.poll()?;
            std::thread::sleep(POLL);
        }
        watch.sample()?;
        let s = &watch.state;
        let height = 6 + s.processes().len() as u16 + 3 + s.info.names.len().max(s.agents().len()) as u16 + 3;
        print!("{}", view::frame_text(s, monotonic_ns(), args.width.max(40), height, &[], "--once"));
        if s.messages() == 0 {
            bail!("nothing heard from run {} in {:.1} s: is it running?", target.run_id, args.wait);
        }
        return Ok(());
    }
    if !(std::io::stdout().is_terminal() && std::io::stdin().is_terminal()) {
        bail!("brswarm top needs a terminal (or --once to print one frame)");
    }
    interactive(&mut watch, CtrlC::Quits, None, None)
}
