//! A position swap from the command line: `cargo run --release -p brswarm-game --example swap -- N SAMPLES BETA [EGO_BETA] [SEED]`.
use brswarm_game::{Game, GameParams, Scenario};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let arg = |i: usize, d: &str| args.get(i).cloned().unwrap_or_else(|| d.to_string());
    let n: usize = arg(1, "6").parse().expect("N");
    let samples: usize = arg(2, "20000").parse().expect("SAMPLES");
    let beta: f64 = arg(3, "0.1").parse().expect("BETA");
    let ego: f64 = arg(4, &beta.to_string()).parse().expect("EGO_BETA");
    let seed: u64 = arg(5, "1").parse().expect("SEED");
    let mut s = Scenario::swap(n, 6.0, 0.3, beta, samples);
    s.agents[0].beta = ego;
    let game = Game::new(s, GameParams::default()).expect("valid game");
    let t = std::time::Instant::now();
    let r = game.run_episode(seed, |_| {});
    let m = &r.metrics;
    for (i, a) in m.agents.iter().enumerate() {
        println!(
            "{i} travelled {:.3} reached {} t {:?} err {:.3} minsep {:.3}",
            a.travelled_m, a.reached_goal, a.time_to_goal_s, a.final_goal_error_m, a.min_separation_m
        );
    }
    let maxz = r.states.iter().map(|s| s[0].z).fold(0.0, f64::max);
    println!(
        "min sep {:.3} collisions {} iters mean {:.2} ego max z {:.2} time {:.1}s",
        m.min_separation_m,
        m.collisions,
        r.ibr_iterations.iter().sum::<usize>() as f64 / r.ibr_iterations.len() as f64,
        maxz,
        t.elapsed().as_secs_f64()
    );
}
