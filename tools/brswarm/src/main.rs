//! The `brswarm` command line.

use clap::{Parser, Subcommand};

#[derive(Parser)]
#[command(name = "brswarm", version, about = "Bounded-rational game-theoretic planning for Crazyflie swarms")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Run the whole game in one process (perfect single integrator, as the paper).
    Sim(brswarm::sim::SimArgs),
    /// Launch the multi-process stack (default: simulated drones and mocap).
    Launch(brswarm::launch::LaunchArgs),
    /// Post-mortem of a recorded run: summary, CSV, plots, re-simulation.
    Analyze(brswarm::analyze::AnalyzeArgs),
    /// Serve a recorded run's Foxglove view live (Foxglove WebSocket), paced by log time.
    Replay(brswarm::replay::ReplayArgs),
    /// Plan-then-fly: upload `brswarm sim --trajectory-csv` trajectories through Crazyswarm2 and fly them.
    Fly(brswarm::fly::FlyArgs),
    /// Run one of the paper's experiments: table + plot.
    Experiment(brswarm::experiment_cli::ExperimentArgs),
    /// Best-response and IBR throughput figures; `--stack CONFIG`: the stack against one process.
    Bench(brswarm::bench::BenchArgs),
    /// The fault matrix: launch once per fault, inject it, check every drone lands.
    Chaos(brswarm::chaos::ChaosArgs),
    /// A long launch with a planner fault every minute: memory, cycle time, losses.
    Soak(brswarm::soak::SoakArgs),
    /// A terminal view of a running stack (default: the newest run); read-only.
    Top(brswarm::top::TopArgs),
    /// The pre-flight: config, crazyflies.yaml, take-off points, mocap, Crazyswarm2; a ✔/✘ checklist.
    Check(brswarm::check::CheckArgs),
    /// Emergency stop, motors off, from any terminal: on the run's bus and straight to the Crazyswarm2 server.
    Emergency(brswarm::emergency_cmd::EmergencyArgs),
}

/// Runs the command; an error is printed as its chain of causes on one line (`{:#}`),
/// never with anyhow's backtrace (which `RUST_BACKTRACE` would add to `{:?}`): a failed
/// run names its cause, a panic keeps its backtrace.
fn main() -> std::process::ExitCode {
    match run(Cli::parse().command) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("Error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn run(command: Command) -> anyhow::Result<()> {
    match command {
        Command::Sim(a) => brswarm::sim::run(&a).map(|_| ()),
        Command::Launch(a) => brswarm::launch::run(&a),
        Command::Analyze(a) => brswarm::analyze::run(&a).map(|_| ()),
        Command::Replay(a) => brswarm::replay::run(&a),
        Command::Fly(a) => brswarm::fly::run(&a),
        Command::Experiment(a) => brswarm::experiment_cli::run(&a),
        Command::Bench(a) if a.stack.is_some() => brswarm::bench::stack::run(&a).map(|_| ()),
        Command::Bench(a) => brswarm::bench::run(&a).map(|_| ()),
        Command::Chaos(a) => brswarm::chaos::run(&a).map(|_| ()),
        Command::Soak(a) => brswarm::soak::run(&a).map(|_| ()),
        Command::Top(a) => brswarm::top::run(&a),
        Command::Check(a) => brswarm::check::run(&a),
        Command::Emergency(a) => brswarm::emergency_cmd::run(&a),
    }
}
