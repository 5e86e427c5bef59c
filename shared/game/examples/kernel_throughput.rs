//! Quick best-response throughput on every available kernel:
//! `cargo run --release -p brswarm-game --example kernel_throughput -- [AGENTS] [H] [SAMPLES]`.

use brswarm_game::{Game, GameParams, Kernel, Scenario};
use std::time::Instant;

#[path = "../benches/probe/mod.rs"]
mod probe;

fn main() {
    let arg = |i: usize, d: usize| std::env::args().nth(i).and_then(|s| s.parse().ok()).unwrap_or(d);
    let (n, h, samples) = (arg(1, 6), arg(2, 20), arg(3, 200_000));
    let params = GameParams { horizon: h, ..GameParams::default() };
    let game = Game::new(Scenario::swap(n, 6.0, 0.3, 0.1, samples), params).expect("valid game");
    let profile = probe::straight_profile(&game, h);
    let others = profile.others(0);
    let input = probe::input(&game, &others, samples);
    // `throughput A H N KERNEL REPS [par]`: only KERNEL, REPS times, on one thread (or the
    // whole pool with `par`), for CPU-time runs under `/usr/bin/time`
    if let Some(name) = std::env::args().nth(4) {
        let Some(k) = Kernel::ALL.into_iter().find(|k| k.as_str() == name) else {
            eprintln!("unknown kernel {name:?}: expected scalar, avx2 or avx512");
            std::process::exit(2);
        };
        let Some(s) = game.sampler().with_kernel(k) else {
            eprintln!("kernel {name} is not available on this CPU");
            std::process::exit(2);
        };
        let parallel = std::env::args().nth(6).is_some_and(|a| a == "par");
        for _ in 0..arg(5, 20) {
            std::hint::black_box(if parallel { s.best_response(&input) } else { s.best_response_serial(&input) });
        }
        return;
    }
    for k in Kernel::ALL.into_iter().filter(|k| k.is_available()) {
        let culled = game.sampler().with_kernel(k).expect("available");
        // every pair tested (`brswarm bench`'s headline) and the game's sampler (culled)
        for (s, label, parallel) in [
            (culled.without_culling(), "all pairs", false),
            (culled.clone(), "culled", false),
            (culled, "culled", true),
        ] {
            let best = (0..25)
                .map(|_| {
                    let t = Instant::now();
                    std::hint::black_box(if parallel {
                        s.best_response(&input)
                    } else {
                        s.best_response_serial(&input)
                    });
                    t.elapsed().as_secs_f64()
                })
                .fold(f64::INFINITY, f64::min);
            let ss = (samples * h) as f64 / best;
            println!(
                "{:>7} {label:>9} {} thr: {:.2} ms  {:.3e} sample-steps/s  {:.3e} pair-steps/s",
                k.as_str(),
                if parallel { rayon::current_num_threads() } else { 1 },
                best * 1e3,
                ss,
                ss * (n - 1) as f64
            );
        }
    }
}
