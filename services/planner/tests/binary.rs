//! The `brswarm-planner` binary as the launcher runs it: a real process on a real bus.

use std::path::{Path, PathBuf};
use std::process::Stdio;
use std::time::{Duration, Instant};

use brswarm_config::RunConfig;
use brswarm_game::Profile;
use brswarm_msgs::{Bus, Command, Control, IbrRound, ProcessKind, monotonic_ns, topic};
use brswarm_planner::{Planner, PlannerOptions};
use brswarm_service::affinity;
use brswarm_test_kit::{KillOnDrop, TestRun, service_command};
use brswarm_wire::profile_wire;

/// How long the planner may take to exit.
const EXIT_WITHIN: Duration = Duration::from_secs(10);

/// A run of three agents, agent 1 with β = 0.05, 4000 samples.
struct Run {
    run: TestRun,
    config: PathBuf,
}

impl Run {
    fn new(test: &str) -> Self {
        let run = TestRun::new(&format!("planner-bin-{test}"));
        let config = run.write_config("[scenario]\nagents = 3\n[game]\nsamples = 4000\n[agent.1]\nbeta = 0.05\n");
        Self { run, config }
    }

    /// The planner binary with `extra` arguments, its stderr piped; killed if a test fails
    /// before it exits.
    fn planner(&self, extra: &[&str]) -> KillOnDrop {
        let exe = Path::new(env!("CARGO_BIN_EXE_brswarm-planner"));
        let child = service_command(exe, &self.run.id, &self.config, &[])
            .args(extra)
            .stderr(Stdio::piped())
            .spawn()
            .expect("planner starts");
        KillOnDrop(child)
    }
}

fn round_for(config: &Path, agent: usize, cycle: u64, iteration: u32) -> IbrRound {
    let game = RunConfig::load(config, &[]).expect("config").game().expect("game");
    let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
    let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
    let profile = Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0);
    let mut r = IbrRound { n_agents: 3, horizon: 10, iteration, ..IbrRound::ZERO };
    r.header.cycle = cycle;
    r.deadline_mono_ns = monotonic_ns() + 10_000_000_000;
    r.set_respond(agent, true);
    profile_wire::write_positions(&starts, &mut r.position_m);
    profile_wire::write_profile(&profile, &mut r.trajectories, &mut r.actions);
    r
}

/// Starts the test side of the bus and waits until the planner beats and subscribes.
fn connect(
    run: &Run,
    agent: u32,
) -> (Bus, brswarm_msgs::Publisher<IbrRound>, brswarm_msgs::Subscriber<brswarm_msgs::IbrStrategy>) {
    let bus = Bus::open(&run.run.id, "test-coordinator").expect("bus");
    let health = bus.subscriber(topic::HEALTH).expect("sub");
    let strategies = bus.subscriber(topic::IBR_STRATEGY).expect("sub");
    let rounds = bus.addressed_publisher(topic::IBR_ROUND, 4).expect("pub");
    let began = Instant::now();
    // The first heartbeat goes out before the planner is configured; wait for one that
    // names its β and sample budget.
    let mut described = false;
    while !described || rounds.subscriber_count() < 1 {
        assert!(began.elapsed() < Duration::from_secs(20), "planner did not come up");
        for h in health.wait(Duration::from_millis(100)).expect("wait") {
            if h.kind() == Ok(ProcessKind::Planner) && h.agent == agent && h.message().contains("N=4000") {
                described = true;
                if agent == 1 {
                    assert!(h.message().contains("β=0.05"), "{}", h.message());
                }
            }
        }
    }
    (bus, rounds, strategies)
}

#[test]
fn the_binary_answers_bit_identically_and_exits_0_on_sigterm() {
    let run = Run::new("sigterm");
    let core = affinity::allowed_cores().expect("cores")[0].to_string();
    let mut child = run.planner(&["--agent", "1", "--threads", "2", "--core", &core]);
    let (_bus, rounds, strategies) = connect(&run, 1);

    let round = round_for(&run.config, 1, 12, 3);
    rounds.publish_to(&round, round.respond_mask).expect("publish");
    let got = strategies.wait(Duration::from_secs(5)).expect("wait");
    assert_eq!(got.len(), 1);
    let config = RunConfig::load(&run.config, &[]).expect("config");
    let offline =
        Planner::new(&config, 1, PlannerOptions::default()).expect("planner").respond(&round).expect("answer");
    let reply = got[0];
    assert_eq!((reply.agent, reply.header.cycle, reply.iteration), (1, 12, 3));
    assert_eq!(reply.actions, offline.actions, "bit-identical to the offline best response");
    assert_eq!(reply.trajectory, offline.trajectory);
    assert_eq!(
        (reply.ess, reply.kl_bits, reply.log_z, reply.samples, reply.beta),
        (offline.ess, offline.kl_bits, offline.log_z, 4000, 0.05)
    );
    assert!(reply.compute_us > 0);

    // a round for somebody else is not answered
    rounds.publish(&round_for(&run.config, 0, 13, 0)).expect("publish");
    assert!(strategies.wait(Duration::from_millis(300)).expect("wait").is_empty());

    assert!(child.terminate(EXIT_WITHIN).expect("the planner exits on SIGTERM").success());
}

#[test]
fn the_injected_delay_holds_the_reply_and_control_stop_ends_the_binary() {
    let run = Run::new("delay");
    let mut child = run.planner(&["--agent", "2", "--inject-delay-ms", "150"]);
    let (bus, rounds, strategies) = connect(&run, 2);
    let round = round_for(&run.config, 2, 0, 0);
    let sent = Instant::now();
    rounds.publish_to(&round, round.respond_mask).expect("publish");
    let got = strategies.wait(Duration::from_secs(5)).expect("wait");
    assert_eq!(got.len(), 1);
    assert!(sent.elapsed() >= Duration::from_millis(150), "{:?}", sent.elapsed());
    assert!(got[0].compute_us < 150_000, "the delay is not compute time");

    // a round whose deadline passed is not answered
    let mut expired = round_for(&run.config, 2, 1, 0);
    expired.deadline_mono_ns = monotonic_ns();
    rounds.publish_to(&expired, expired.respond_mask).expect("publish");
    assert!(strategies.wait(Duration::from_millis(300)).expect("wait").is_empty());

    let control = bus.publisher(topic::CONTROL).expect("pub");
    control.publish(&Control::new(bus.header(0), 1, Command::Stop)).expect("stop");
    assert!(child.wait_exit(EXIT_WITHIN).success());
}

#[test]
fn a_bad_agent_is_refused_with_a_clear_error() {
    let run = Run::new("bad-agent");
    let mut child = run.planner(&["--agent", "9"]);
    let status = child.wait_exit(EXIT_WITHIN);
    assert!(!status.success());
    let mut err = String::new();
    std::io::Read::read_to_string(child.0.stderr.as_mut().expect("stderr"), &mut err).expect("stderr");
    assert!(err.contains("--agent 9 is out of range: the run has 3 agents"), "{err}");
}
