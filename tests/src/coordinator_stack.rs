//! The coordinator in-process against planner threads and a simulated world (mocap,
//! bridge and recorder stand-ins) on a real iceoryx2 bus: the stack of the coordinator
//! tests (`tests/tests/e2e/coordinator_stack.rs`) and of the `round_overhead` example.
//!
//! [`CoordinatorStack`] starts the world and the planners in the order they are asked
//! for, runs the coordinator, and [`CoordinatorStack::finish`] ends the rest the way
//! the launcher would (`control` Stop) and collects what each saw.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use brswarm_config::RunConfig;
use brswarm_coordinator::{Coordinator, CoordinatorError, CoordinatorOptions, CoordinatorReport};
use brswarm_msgs::{Bus, Command, Control, Health, MocapState, Plan, ProcessKind, monotonic_ns, topic};
use brswarm_planner::{Planner, PlannerOptions, PlannerService};
use brswarm_service::{ServiceArgs, ServiceContext};
use brswarm_test_kit::TestRun;
use nalgebra::Vector3;

/// How long the world and the scripted planners run at most, s.
const AT_MOST: Duration = Duration::from_secs(60);

/// The coordinator's result.
pub type CoordinatorResult = Result<CoordinatorReport, CoordinatorError>;

/// How a scripted planner ends after its last answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// Stays on the bus, beating but silent, until the stack finishes.
    Linger,
    /// Leaves the bus cleanly (its node is removed).
    Leave,
    /// SIGKILLs its process with the node alive (a crash).
    Die,
}

/// What the simulated world saw.
#[derive(Debug, Default)]
pub struct WorldLog {
    /// Every plan, in order of arrival.
    pub plans: Vec<Plan>,
    /// `ibr/round` messages seen by the "recorder".
    pub rounds: usize,
    /// Of each of them: cycle, publication and deadline (`CLOCK_MONOTONIC` ns).
    pub round_times: Vec<(u64, u64, u64)>,
}

/// What a finished stack saw.
#[derive(Debug)]
pub struct StackEnd {
    /// The world's log.
    pub world: WorldLog,
    /// Strategies each planner thread sent, by agent.
    pub answered: BTreeMap<usize, u64>,
}

/// A planner thread and what it returns: the strategies it sent.
type PlannerThread = (usize, JoinHandle<u64>);

/// A run of the coordinator stack: its run, config, world and planner threads.
///
/// Declare it before the test's own buses and children: dropped last, it removes the
/// run's iceoryx2 leftovers.
pub struct CoordinatorStack {
    planners: Vec<PlannerThread>,
    world: Option<JoinHandle<WorldLog>>,
    stop: Arc<AtomicBool>,
    stop_sent: bool,
    starts: Vec<Vector3<f64>>,
    config: PathBuf,
    run: TestRun,
}

impl CoordinatorStack {
    /// A run named `name` (e.g. `coord-gs`) with the config `toml` (checked to be valid),
    /// and the world started: it flies the config's agents from their starts.
    pub fn new(name: &str, toml: &str) -> Self {
        let run = TestRun::new(name);
        let config = run.write_config(toml);
        let c = RunConfig::load(&config, &[]).expect("test config is valid");
        let game = c.game().expect("game");
        let starts: Vec<Vector3<f64>> = game.scenario.agents.iter().map(|a| a.start).collect();
        let stop = Arc::new(AtomicBool::new(false));
        let world = spawn_world(run.id.clone(), starts.clone(), game.params.dt_s, stop.clone());
        Self { planners: Vec::new(), world: Some(world), stop, stop_sent: false, starts, config, run }
    }

    /// Starts a real planner service for each agent of `agents`, on its own thread.
    pub fn planners(mut self, agents: impl IntoIterator<Item = usize>, options: PlannerOptions) -> Self {
        for agent in agents {
            let thread = spawn_planner(self.args(), agent, options.clone());
            self.planners.push((agent, thread));
        }
        self
    }

    /// Starts a scripted planner for `agent` that answers until cycle `answer_until_cycle`
    /// at most (`None`: never), then ends as `ending` says.
    pub fn scripted(mut self, agent: usize, answer_until_cycle: Option<u64>, ending: Ending) -> Self {
        let thread = spawn_scripted_planner(self.args(), agent, answer_until_cycle, ending, self.stop.clone());
        self.planners.push((agent, thread));
        self
    }

    /// The run id.
    pub fn run_id(&self) -> &str {
        &self.run.id
    }

    /// The config file.
    pub fn config(&self) -> &Path {
        &self.config
    }

    /// The agents' start positions, m.
    pub fn starts(&self) -> &[Vector3<f64>] {
        &self.starts
    }

    /// Service arguments of this run (no `--set`).
    pub fn args(&self) -> ServiceArgs {
        self.run.args(&self.config, &[])
    }

    /// Starts the coordinator with `options` on its own thread.
    pub fn spawn_coordinator(&self, options: CoordinatorOptions) -> JoinHandle<CoordinatorResult> {
        spawn_coordinator(self.args(), options)
    }

    /// Runs the coordinator with `options` to its end.
    pub fn run_coordinator(&self, options: CoordinatorOptions) -> CoordinatorResult {
        self.spawn_coordinator(options).join().expect("coordinator thread")
    }

    /// Sends `control` Stop to the run, as the launcher would (once: later calls and
    /// [`finish`](Self::finish) do not send it again).
    pub fn send_stop(&mut self) {
        if !self.stop_sent {
            send_stop(&self.run.id);
            self.stop_sent = true;
        }
    }

    /// Ends the world (after it read the plans published so far) and the scripted
    /// planners, sends `control` Stop to the real ones, and joins them all (once). The run
    /// (its iceoryx2 leftovers) goes when the stack is dropped.
    pub fn finish(&mut self) -> StackEnd {
        self.stop.store(true, Ordering::Relaxed);
        let world = self.world.take().expect("a stack finishes once").join().expect("world");
        self.send_stop();
        let answered = std::mem::take(&mut self.planners)
            .into_iter()
            .map(|(agent, thread)| (agent, thread.join().unwrap_or_else(|_| panic!("planner {agent}"))))
            .collect();
        StackEnd { world, answered }
    }
}

impl Drop for CoordinatorStack {
    /// Ends the world and the scripted planners of a stack that did not finish (a failed
    /// test), so that they do not run on into the next test.
    fn drop(&mut self) {
        self.stop.store(true, Ordering::Relaxed);
    }
}

/// A planner service on its own thread; the strategies it sent.
pub fn spawn_planner(args: ServiceArgs, agent: usize, options: PlannerOptions) -> JoinHandle<u64> {
    std::thread::Builder::new()
        .name(format!("planner-{agent}"))
        .spawn(move || {
            let ctx = ServiceContext::start(ProcessKind::Planner, &format!("planner-{agent}"), Some(agent), &args)
                .expect("planner context");
            let planner = Planner::new(&ctx.config, agent, options).expect("planner");
            PlannerService::new(ctx, planner).run().expect("planner runs").answered
        })
        .expect("thread")
}

/// A planner that beats and subscribes to `ibr/round` but answers until `cycle` at most
/// (`None`: never), then ends as `ending` says (or when `stop` is set, or after 60 s);
/// the strategies it sent.
pub fn spawn_scripted_planner(
    args: ServiceArgs,
    agent: usize,
    answer_until_cycle: Option<u64>,
    ending: Ending,
    stop: Arc<AtomicBool>,
) -> JoinHandle<u64> {
    std::thread::spawn(move || {
        let config = RunConfig::load(&args.config, &[]).expect("config");
        let planner = Planner::new(&config, agent, PlannerOptions::default()).expect("planner");
        let bus = Bus::open(&args.run_id, &format!("planner-{agent}")).expect("bus");
        let health = bus.publisher(topic::HEALTH).expect("pub");
        let rounds = bus.subscriber(topic::IBR_ROUND).expect("sub");
        let strategies = bus.publisher(topic::IBR_STRATEGY).expect("pub");
        let mut beat = Health::new(ProcessKind::Planner);
        beat.agent = agent as u32;
        let mut answered = 0;
        let began = Instant::now();
        while !stop.load(Ordering::Relaxed) && began.elapsed() < AT_MOST {
            beat.header = bus.header(0);
            health.publish(&beat).expect("beat");
            for r in rounds.wait(Duration::from_millis(50)).expect("wait") {
                if !r.should_respond(agent) {
                    continue;
                }
                if answer_until_cycle.is_some_and(|c| r.header.cycle <= c) {
                    let mut reply = planner.respond(&r).expect("answer");
                    reply.header.stamp();
                    strategies.publish(&reply).expect("publish");
                    answered += 1;
                } else if ending == Ending::Leave {
                    return answered;
                } else if ending == Ending::Die {
                    // SAFETY: kill(2) on our own pid with SIGKILL; nothing after it runs.
                    unsafe {
                        libc::kill(libc::getpid(), libc::SIGKILL);
                    }
                }
            }
        }
        answered
    })
}

/// Mocap, bridge and recorder stand-ins: beats as all three, subscribes to `plan` (twice)
/// and `ibr/round`, flies perfect single integrators along the latest plan (its action at
/// the time since the plan's cycle began) and publishes `mocap/state` every 10 ms, until
/// a `finished` plan, `stop` (then it reads the plans already sent), or 60 s.
fn spawn_world(run_id: String, starts: Vec<Vector3<f64>>, dt_s: f64, stop: Arc<AtomicBool>) -> JoinHandle<WorldLog> {
    std::thread::spawn(move || {
        let bus = Bus::open(&run_id, "world").expect("bus");
        let health = bus.publisher(topic::HEALTH).expect("pub");
        let mocap = bus.publisher(topic::MOCAP_STATE).expect("pub");
        let bridge_plans = bus.subscriber(topic::PLAN).expect("sub");
        let recorder_plans = bus.subscriber(topic::PLAN).expect("sub");
        let recorder_rounds = bus.subscriber(topic::IBR_ROUND).expect("sub");
        let n = starts.len();
        let mut positions = starts;
        let mut log = WorldLog::default();
        let mut current: Option<Plan> = None;
        let began = Instant::now();
        let mut last_beat: Option<Instant> = None;
        let mut last_ns = monotonic_ns();
        let read = |log: &mut WorldLog, current: &mut Option<Plan>| {
            for p in bridge_plans.drain().expect("plans") {
                log.plans.push(p);
                *current = Some(p);
            }
            recorder_plans.drain().expect("plans");
            for r in recorder_rounds.drain().expect("rounds") {
                log.rounds += 1;
                log.round_times.push((r.header.cycle, r.header.mono_ns, r.deadline_mono_ns));
            }
        };
        while began.elapsed() < AT_MOST {
            let stopping = stop.load(Ordering::Relaxed);
            read(&mut log, &mut current);
            if stopping || current.is_some_and(|p| p.finished) {
                break;
            }
            let now = monotonic_ns();
            let step_s = now.saturating_sub(last_ns) as f64 * 1e-9;
            last_ns = now;
            if let Some(p) = &current {
                let since = now.saturating_sub(p.cycle_start_mono_ns) as f64 * 1e-9;
                let k = ((since / dt_s) as usize).min(p.horizon_steps().saturating_sub(1));
                for (i, x) in positions.iter_mut().enumerate() {
                    let a = Vector3::from(p.actions[i].actions[k]);
                    let a = brswarm_game::dynamics::clamp_speed(a, 0.0, 1.0);
                    *x += a * step_s;
                }
            }
            let mut m = MocapState {
                header: bus.header(0),
                frame: log.plans.len() as u64,
                n_agents: n as u32,
                ..MocapState::ZERO
            };
            for (i, x) in positions.iter().enumerate() {
                m.position_m[i] = [x.x, x.y, x.z];
                m.valid[i] = true;
                m.stamp_mono_ns[i] = now;
            }
            mocap.publish(&m).expect("mocap");
            if last_beat.is_none_or(|t| t.elapsed() >= Duration::from_millis(100)) {
                for kind in [ProcessKind::Bridge, ProcessKind::Mocap, ProcessKind::Recorder] {
                    let mut h = Health::new(kind);
                    h.header = bus.header(0);
                    health.publish(&h).expect("beat");
                }
                last_beat = Some(Instant::now());
            }
            std::thread::sleep(Duration::from_millis(10));
        }
        log
    })
}

/// The coordinator on its own thread.
fn spawn_coordinator(args: ServiceArgs, options: CoordinatorOptions) -> JoinHandle<CoordinatorResult> {
    std::thread::Builder::new()
        .name("coordinator".into())
        .spawn(move || {
            let ctx = ServiceContext::start(ProcessKind::Coordinator, "coordinator", None, &args)?;
            Coordinator::new(ctx, options)?.run()
        })
        .expect("thread")
}

/// Sends `control` Stop to the run (as the launcher would).
pub fn send_stop(run_id: &str) {
    let bus = Bus::open(run_id, "launcher").expect("bus");
    let control = bus.publisher(topic::CONTROL).expect("pub");
    control.publish(&Control::new(bus.header(0), 1, Command::Stop)).expect("stop");
    // late joiners get the latched command; give the planners time to read it
    std::thread::sleep(Duration::from_millis(300));
    control.deliver_history().expect("history");
}
