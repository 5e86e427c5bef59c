//! Timers of the bench: wall time and the calling thread's CPU time.

use std::time::Instant;

/// CPU time consumed by the calling thread so far (s), from
/// `clock_gettime(CLOCK_THREAD_CPUTIME_ID)`; `None` where the clock is unavailable.
pub fn thread_cpu_s() -> Option<f64> {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_THREAD_CPUTIME_ID, &mut ts) };
    (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
}

/// CPU time consumed by the whole process so far (s), all threads.
pub fn process_cpu_s() -> Option<f64> {
    let mut ts = libc::timespec { tv_sec: 0, tv_nsec: 0 };
    // SAFETY: `ts` is a valid, writable timespec.
    let rc = unsafe { libc::clock_gettime(libc::CLOCK_PROCESS_CPUTIME_ID, &mut ts) };
    (rc == 0).then_some(ts.tv_sec as f64 + ts.tv_nsec as f64 * 1e-9)
}

/// One timed run: wall seconds and CPU seconds of this thread and of the process.
#[derive(Debug, Clone, Copy)]
pub struct Timing {
    /// Wall time (s).
    pub wall_s: f64,
    /// CPU time of the calling thread (s).
    pub thread_cpu_s: f64,
    /// CPU time of the process, all threads (s).
    pub process_cpu_s: f64,
}

/// Times `f` once.
pub fn time<T>(f: impl FnOnce() -> T) -> (T, Timing) {
    let (t0, p0) = (thread_cpu_s().unwrap_or(0.0), process_cpu_s().unwrap_or(0.0));
    let start = Instant::now();
    let out = f();
    let wall_s = start.elapsed().as_secs_f64();
    let (t1, p1) = (thread_cpu_s().unwrap_or(0.0), process_cpu_s().unwrap_or(0.0));
    (out, Timing { wall_s, thread_cpu_s: t1 - t0, process_cpu_s: p1 - p0 })
}

/// Wall time the timed runs of [`best_of`] fill at least (s): a few-millisecond figure
/// timed only `reps` times fell into a slow spell of a shared virtual machine (clock
/// ramps, a neighbour) as often as not.
pub const MIN_TIMED_S: f64 = 0.3;

/// The best (smallest) of at least `reps` runs of `f` by wall time and by thread CPU
/// time (each minimised separately: the least disturbed run by either clock), after one
/// untimed warm-up run; runs are repeated until they fill [`MIN_TIMED_S`] of wall time.
pub fn best_of(reps: usize, mut f: impl FnMut()) -> Timing {
    f();
    let mut best = Timing { wall_s: f64::INFINITY, thread_cpu_s: f64::INFINITY, process_cpu_s: f64::INFINITY };
    let start = Instant::now();
    let mut done = 0;
    while done < reps.max(1) || start.elapsed().as_secs_f64() < MIN_TIMED_S {
        let ((), t) = time(&mut f);
        best.wall_s = best.wall_s.min(t.wall_s);
        best.thread_cpu_s = best.thread_cpu_s.min(t.thread_cpu_s);
        best.process_cpu_s = best.process_cpu_s.min(t.process_cpu_s);
        done += 1;
    }
    best
}

/// Load average over the last minute (`/proc/loadavg`), if readable.
pub fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg").ok()?.split_whitespace().next()?.parse().ok()
}

/// The current clock of CPU 0 (GHz) from `/proc/cpuinfo`, if readable.
pub fn cpu_clock_ghz() -> Option<f64> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("cpu MHz"))?;
    let mhz: f64 = line.split(':').nth(1)?.trim().parse().ok()?;
    Some(mhz / 1000.0)
}

/// The CPU's model name from `/proc/cpuinfo`, if readable.
pub fn cpu_model() -> Option<String> {
    let info = std::fs::read_to_string("/proc/cpuinfo").ok()?;
    let line = info.lines().find(|l| l.starts_with("model name"))?;
    Some(line.split(':').nth(1)?.trim().to_string())
}
