//! Best-response throughput: sample-steps/s and pair-steps/s (sample-steps × other
//! agents), on one core and on all cores, for 4, 6 and 10 agents (H = 10, hold = H,
//! K = 2e4). `cargo bench -p brswarm-game`.

use brswarm_game::{BestResponseInput, Game, GameParams, Profile, Scenario, StreamKey};
use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use std::hint::black_box;

fn bench(c: &mut Criterion) {
    let samples = 20_000;
    let mut group = c.benchmark_group("best_response");
    group.sample_size(20);
    for n in [4usize, 6, 10] {
        let game = Game::new(Scenario::swap(n, 6.0, 0.3, 0.1, samples), GameParams::default()).expect("valid");
        let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
        let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
        let profile = Profile::straight_to_goals(&starts, &goals, 10, 0.2, 1.0);
        let others = profile.others(0);
        let input = BestResponseInput {
            start: starts[0],
            goal: goals[0],
            beta: 0.1,
            samples,
            others: &others,
            key: StreamKey { seed: 1, agent: 0, cycle: 0, iteration: 0 },
        };
        let sample_steps = (samples * game.params.horizon) as u64;
        group.throughput(Throughput::Elements(sample_steps));
        group.bench_function(format!("{n}_agents_1_core_sample_steps"), |b| {
            b.iter(|| black_box(game.sampler().best_response_serial(black_box(&input))))
        });
        group.bench_function(format!("{n}_agents_all_cores_sample_steps"), |b| {
            b.iter(|| black_box(game.sampler().best_response(black_box(&input))))
        });
        group.throughput(Throughput::Elements(sample_steps * (n as u64 - 1)));
        group.bench_function(format!("{n}_agents_1_core_pair_steps"), |b| {
            b.iter(|| black_box(game.sampler().best_response_serial(black_box(&input))))
        });
    }
    group.finish();
}

criterion_group!(benches, bench);
criterion_main!(benches);
