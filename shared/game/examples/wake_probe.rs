//! How long a best-response helper thread takes to start after sleeping: the cost that
//! separates a planner process's best response (its pool slept since its last turn) from
//! the same best response in one process (a warm pool).
//!
//! A 2-thread rayon pool (the calling thread joins it, as in a planner) pinned to cores 0
//! and 1; after a pause of G µs the calling thread `join`s a 1.5 ms task with one that
//! notes when it started on the other thread. Prints p50 / p90 over 200 tries per G.
//!
//! Run: `cargo run --release -p brswarm-game --example wake_probe`

use std::time::{Duration, Instant};

fn pin(core: usize) {
    // SAFETY: cpu_set_t is plain data; CPU_SET stays below its capacity (core < 2);
    // sched_setaffinity(0) sets the calling thread's mask.
    unsafe {
        let mut set: libc::cpu_set_t = std::mem::zeroed();
        libc::CPU_SET(core, &mut set);
        libc::sched_setaffinity(0, size_of::<libc::cpu_set_t>(), &set);
    }
}

fn main() {
    pin(0);
    let pool = rayon::ThreadPoolBuilder::new().num_threads(2).use_current_thread().build().expect("pool");
    pool.broadcast(|c| pin(c.index()));
    for gap_us in [0u64, 100, 300, 1000, 2000, 10_000] {
        let mut started: Vec<f64> = (0..200)
            .map(|_| {
                std::thread::sleep(Duration::from_micros(gap_us));
                let t0 = Instant::now();
                let spin = || {
                    let t = Instant::now();
                    while t.elapsed() < Duration::from_micros(1500) {}
                };
                let (_, b) = pool.install(|| rayon::join(spin, || t0.elapsed()));
                b.as_secs_f64() * 1e6
            })
            .collect();
        started.sort_by(f64::total_cmp);
        println!(
            "pause {gap_us:>5} µs: helper thread starts after p50 {:.0} µs, p90 {:.0} µs",
            started[100], started[180]
        );
    }
}
