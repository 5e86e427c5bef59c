//! The stack's IBR timing in one process: the coordinator, N planner threads and a
//! simulated world on a real iceoryx2 bus, for a few seconds of flight.
//!
//! ```text
//! cargo run --release -p brswarm-e2e --example round_overhead -- [AGENTS] [SAMPLES] [ORDER] [THREADS] [STEPS] [DAMPING]
//! ```
//! e.g. `6 1 jacobi 1` (tiny best responses: the per-round overhead) or
//! `6 20000 gauss-seidel 2` (swap6 at 20000 samples). Prints per-cycle IBR time,
//! iterations, rounds and the time per round and per iteration.

use brswarm_coordinator::CoordinatorOptions;
use brswarm_e2e::coordinator_stack::CoordinatorStack;
use brswarm_planner::PlannerOptions;

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, d: &str| args.get(i).cloned().unwrap_or_else(|| d.to_string());
    let agents: usize = arg(1, "6").parse().expect("AGENTS is a count");
    let samples: usize = arg(2, "1").parse().expect("SAMPLES is a count");
    let order = arg(3, "jacobi");
    let threads: usize = arg(4, "1").parse().expect("THREADS is a count");
    let steps: usize = arg(5, "10").parse().expect("STEPS is a count");
    let damping: f64 = arg(6, "0").parse().expect("DAMPING is a number in [0, 1)");
    // With SAMPLES = 1 the best responses are noise and never converge: every cycle plays
    // all its iterations and the time per round is the stack's overhead.
    let toml = format!(
        "[scenario]\nagents = {agents}\n[game]\nsamples = {samples}\nsteps = {steps}\nibr_order = \"{order}\"\nibr_damping = {damping:?}\n"
    );
    let options = PlannerOptions { threads, ..PlannerOptions::default() };
    let mut stack = CoordinatorStack::new("overhead", &toml).planners(0..agents, options);
    let report = stack.run_coordinator(CoordinatorOptions::default()).expect("coordinator runs");
    stack.finish();
    let cycles = &report.cycles[1..]; // cycle 0 warms up
    let mut per_round: Vec<f64> = cycles.iter().map(|c| c.elapsed_us as f64 / c.rounds.max(1) as f64).collect();
    let mut per_iteration: Vec<f64> = cycles.iter().map(|c| c.elapsed_us as f64 / c.iterations.max(1) as f64).collect();
    let mut elapsed: Vec<f64> = cycles.iter().map(|c| c.elapsed_us as f64).collect();
    let q = |v: &mut Vec<f64>, p: f64| {
        v.sort_by(f64::total_cmp);
        v[((v.len() - 1) as f64 * p).round() as usize]
    };
    let iterations = cycles.iter().map(|c| f64::from(c.iterations)).sum::<f64>() / cycles.len() as f64;
    let rounds = cycles.iter().map(|c| f64::from(c.rounds)).sum::<f64>() / cycles.len() as f64;
    let late: u32 = cycles.iter().map(|c| c.late_rounds).sum();
    let min_sep = report.cycles.iter().map(|c| c.min_separation_m).fold(f64::INFINITY, f64::min);
    println!(
        "{agents} agents, {samples} samples, {order}, {threads} thread(s): {} cycles, {iterations:.2} it/cycle, {rounds:.1} rounds/cycle, {late} late rounds, overruns {}, min sep {min_sep:.3} m, end: {}",
        cycles.len(),
        report.overruns,
        report.end
    );
    println!(
        "  cycle IBR µs p50 {:.0} p99 {:.0} | per iteration µs p50 {:.0} p99 {:.0} | per round µs p50 {:.0} p99 {:.0}",
        q(&mut elapsed, 0.5),
        q(&mut elapsed, 0.99),
        q(&mut per_iteration, 0.5),
        q(&mut per_iteration, 0.99),
        q(&mut per_round, 0.5),
        q(&mut per_round, 0.99)
    );
}
