//! In-process stack for tests and examples: planner threads, a simulated world (mocap,
//! bridge and recorder stand-ins) and the coordinator, on a real iceoryx2 bus.

#![allow(dead_code)]

use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};
use std::thread::JoinHandle;
use std::time::{Duration, Instant};

use brswarm_config::RunConfig;
use brswarm_coordinator::{Coordinator, CoordinatorError, CoordinatorOptions, CoordinatorReport};
use brswarm_msgs::{Bus, Command, Control, Health, MocapState, Plan, ProcessKind, monotonic_ns, topic};
use brswarm_planner::{Planner, PlannerOptions, PlannerReport, PlannerService};
use brswarm_service::{ServiceArgs, ServiceContext};
use nalgebra::Vector3;

/// A run id no other test uses; removes the run's iceoryx2 leftovers when dropped
/// (declare it first so it is dropped last).
pub struct TestRun {
    pub id: String,
    pub dir: tempfile::TempDir,
}

impl TestRun {
    pub fn new(test: &str) -> Self {
        static COUNTER: AtomicU32 = AtomicU32::new(0);
        let id = format!("coord-{test}-{}-{}", std::process::id(), COUNTER.fetch_add(1, Ordering::Relaxed));
        Self { id, dir: tempfile::tempdir().expect("temp dir") }
    }

    /// Writes the run's config file and returns its path.
    pub fn config(&self, toml: &str) -> PathBuf {
        let path = self.dir.path().join("run.toml");
        std::fs::write(&path, toml).expect("config written");
        RunConfig::load(&path, &[]).expect("test config is valid");
        path
    }

    pub fn args(&self, config: &Path) -> ServiceArgs {
        ServiceArgs { run_id: self.id.clone(), config: config.to_path_buf(), set: Vec::new() }
    }
}

impl Drop for TestRun {
    fn drop(&mut self) {
        for _ in 0..50 {
            match Bus::remove_run_leftovers(&self.id) {
                Ok(true) => return,
                Ok(false) => std::thread::sleep(Duration::from_millis(20)),
                Err(e) => {
                    eprintln!("leftovers of {} not removed: {e}", self.id);
                    return;
                }
            }
        }
    }
}

/// A planner service on its own thread.
pub fn spawn_planner(args: ServiceArgs, agent: usize, options: PlannerOptions) -> JoinHandle<PlannerReport> {
    std::thread::Builder::new()
        .name(format!("planner-{agent}"))
        .spawn(move || {
            let ctx = ServiceContext::start(ProcessKind::Planner, &format!("planner-{agent}"), Some(agent), &args)
                .expect("planner context");
            let planner = Planner::new(&ctx.config, agent, options).expect("planner");
            PlannerService::new(ctx, planner).run().expect("planner runs")
        })
        .expect("thread")
}

/// How a scripted planner ends after its last answer.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Ending {
    /// Stays on the bus, beating but silent, until `stop`.
    Linger,
    /// Leaves the bus cleanly (its node is removed).
    Leave,
    /// SIGKILLs its process with the node alive (a crash).
    Die,
}

/// A planner that beats and subscribes to `ibr/round` but answers until `cycle` at most
/// (`None`: never), then ends as `ending` says.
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
        while !stop.load(Ordering::Relaxed) && began.elapsed() < Duration::from_secs(60) {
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

/// What the simulated world saw.
#[derive(Debug, Default)]
pub struct WorldLog {
    /// Every plan, in order of arrival.
    pub plans: Vec<Plan>,
    /// `ibr/round` messages seen by the "recorder".
    pub rounds: usize,
}

/// Mocap, bridge and recorder stand-ins: beats as all three, subscribes to `plan` (twice)
/// and `ibr/round`, flies perfect single integrators along the latest plan (its action at
/// the time since the plan's cycle began) and publishes `mocap/state` every 10 ms, until
/// a `finished` plan, `stop`, or 60 s.
pub fn spawn_world(
    run_id: String,
    starts: Vec<Vector3<f64>>,
    dt_s: f64,
    stop: Arc<AtomicBool>,
) -> JoinHandle<WorldLog> {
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
        while !stop.load(Ordering::Relaxed) && began.elapsed() < Duration::from_secs(60) {
            for p in bridge_plans.drain().expect("plans") {
                log.plans.push(p);
                current = Some(p);
            }
            recorder_plans.drain().expect("plans");
            log.rounds += recorder_rounds.drain().expect("rounds").len();
            if current.is_some_and(|p| p.finished) {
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
pub fn spawn_coordinator(
    args: ServiceArgs,
    options: CoordinatorOptions,
) -> JoinHandle<Result<CoordinatorReport, CoordinatorError>> {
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

/// Start positions of the config's agents.
pub fn starts(config: &Path) -> (Vec<Vector3<f64>>, f64) {
    let c = RunConfig::load(config, &[]).expect("config");
    let game = c.game().expect("game");
    (game.scenario.agents.iter().map(|a| a.start).collect(), game.params.dt_s)
}
