//! Best-response kernel regression guard: sample-steps/s of one best response
//! (6 agents, H = 20, N = 1e5, the throughput target's setting) on every kernel this
//! CPU runs and every sampling scheme, on one thread and on the whole rayon pool; and
//! pair-steps for 4 and 10 agents. `cargo bench -p brswarm-game`.
//! The figures against the targets are printed by `brswarm bench`.

use brswarm_game::{Game, GameParams, Kernel, Sampling, Scenario};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

mod probe;

fn game(n: usize, samples: usize, sampling: Sampling) -> Game {
    let params = GameParams { horizon: 20, sampling, ..GameParams::default() };
    Game::new(Scenario::swap(n, 6.0, 0.3, 0.1, samples), params).expect("valid")
}

fn bench(c: &mut Criterion) {
    let samples = 100_000;
    let mut group = c.benchmark_group("best_response");
    group.sample_size(15);
    for n in [4usize, 6, 10] {
        for sampling in Sampling::ALL {
            if n != 6 && sampling != Sampling::Iid {
                continue;
            }
            let game = game(n, samples, sampling);
            let profile = probe::straight_profile(&game, 20);
            let others = profile.others(0);
            let input = probe::input(&game, &others, samples);
            let sample_steps = (samples * 20) as u64;
            for kernel in Kernel::ALL.into_iter().filter(|k| k.is_available()) {
                if kernel == Kernel::Scalar && (n != 6 || sampling != Sampling::Iid) {
                    continue;
                }
                let s = game.sampler().with_kernel(kernel).expect("available");
                let name = format!("{n}_agents_h20_{}_{}", kernel.as_str(), sampling.as_str());
                group.throughput(Throughput::Elements(sample_steps));
                group.bench_function(format!("{name}_1_thread_sample_steps"), |b| {
                    b.iter(|| black_box(s.best_response_serial(black_box(&input))))
                });
                if kernel == Kernel::detect() && sampling == Sampling::Iid {
                    group.bench_function(format!("{name}_all_threads_sample_steps"), |b| {
                        b.iter(|| black_box(s.best_response(black_box(&input))))
                    });
                    group.throughput(Throughput::Elements(sample_steps * (n as u64 - 1)));
                    group.bench_function(format!("{name}_1_thread_pair_steps"), |b| {
                        b.iter(|| black_box(s.best_response_serial(black_box(&input))))
                    });
                }
            }
        }
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
