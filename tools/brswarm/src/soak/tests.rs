//! The soak's verdict ([`judge`]) on made-up samples, including samples that must fail.

use super::*;

const WINDOW_S: f64 = 40.0;

fn rules() -> Rules {
    Rules { window_s: WINDOW_S, judge_timing: true }
}

fn window(k: u64, p99_ms: f64) -> Minute {
    Minute { minute: k, rss_kb: BTreeMap::new(), cycle_p99_ms: p99_ms, cycles: 400, faults: Vec::new() }
}

fn names() -> Vec<String> {
    ["bridge", "planner-0"].map(String::from).to_vec()
}

/// Samples of `name` (pid `pid`, born at `born_s` of the run) every 5 s from `from_s` to
/// `to_s`, its RSS `kb(run_s)`.
fn follow(name: &str, pid: u32, born_s: f64, from_s: f64, to_s: f64, kb: impl Fn(f64) -> u64) -> Vec<RssSample> {
    let mut out = Vec::new();
    let mut t = from_s;
    while t <= to_s + 1e-9 {
        out.push(RssSample { name: name.to_string(), pid, run_s: t, age_s: t - born_s, kb: kb(t) });
        t += RSS_SAMPLE_S as f64;
    }
    out
}

/// Three 40 s windows; bridge and planner-0 followed from 0 to 120 s, flat.
fn flat() -> (Vec<Minute>, Vec<RssSample>) {
    let windows = vec![window(0, 30.0), window(1, 8.0), window(2, 9.0)];
    let mut samples = follow("bridge", 10, 0.0, 0.0, 120.0, |_| 11_000);
    samples.extend(follow("planner-0", 11, 0.0, 0.0, 120.0, |t| 12_000 + t as u64));
    (windows, samples)
}

fn no_losses() -> BTreeMap<String, (u64, u64)> {
    BTreeMap::from([("bridge/setpoints".to_string(), (0, 0)), ("bridge/safety".to_string(), (2, 2))])
}

fn fails_for(v: &Verdict, text: &str) {
    assert!(v.failures.iter().any(|f| f.contains(text)), "no {text:?} in {:?}", v.failures);
}

#[test]
fn a_flat_soak_passes_and_compares_window_1_with_the_last() {
    let (windows, samples) = flat();
    let v = judge(&rules(), &windows, &samples, &names(), &no_losses());
    assert!(v.failures.is_empty(), "{:?}", v.failures);
    assert_eq!(v.cycle_p99_ms, Some((8.0, 9.0)), "window 1 against window 2, not window 0");
    // followed warm from 40 s (a window old) to 120 s
    assert_eq!(v.rss_followed_s.get("bridge"), Some(&80.0));
    assert!((v.rss_growth_pct["planner-0 (pid 11)"] - 100.0 * 80.0 / 12_040.0).abs() < 1e-9);
}

#[test]
fn fewer_than_three_windows_are_not_judged() {
    let (windows, samples) = flat();
    let v = judge(&rules(), &windows[..2], &samples, &names(), &no_losses());
    fails_for(&v, "only 2 windows measured");
    assert_eq!(v.cycle_p99_ms, None);
}

#[test]
fn a_cycle_p99_rising_from_the_reference_window_fails() {
    let (mut windows, samples) = flat();
    windows[2].cycle_p99_ms = 8.0 * 1.25 + 2.1;
    let v = judge(&rules(), &windows, &samples, &names(), &no_losses());
    fails_for(&v, "cycle p99 rose from 8.0 ms (window 1) to 12.1 ms (window 2)");
    // within 25 % + 2 ms: passes; window 0's warm-up figure is never the reference
    windows[2].cycle_p99_ms = 11.9;
    assert!(judge(&rules(), &windows, &samples, &names(), &no_losses()).failures.is_empty());
    windows.push(window(3, 29.0));
    fails_for(&judge(&rules(), &windows, &samples, &names(), &no_losses()), "to 29.0 ms (window 3)");
    // reported only: noted, not failed
    let v = judge(&Rules { judge_timing: false, ..rules() }, &windows, &samples, &names(), &no_losses());
    assert!(v.failures.is_empty(), "{:?}", v.failures);
    assert!(v.notes.iter().any(|n| n.contains("(not judged)")), "{:?}", v.notes);
}

#[test]
fn a_window_without_cycles_fails() {
    let (mut windows, samples) = flat();
    windows[1].cycles = 0;
    fails_for(&judge(&rules(), &windows, &samples, &names(), &no_losses()), "window 1: no cycle planned");
}

#[test]
fn rss_growing_10_percent_after_warm_up_fails() {
    let (windows, mut samples) = flat();
    samples.retain(|s| s.name != "bridge");
    // +12 % from 40 s to 120 s; the warm-up's own growth (0 → 40 s) does not count
    samples.extend(follow(
        "bridge",
        10,
        0.0,
        0.0,
        120.0,
        |t| if t < 40.0 { 5_000 } else { 10_000 + 15 * (t as u64 - 40) },
    ));
    let v = judge(&rules(), &windows, &samples, &names(), &no_losses());
    fails_for(&v, "bridge (pid 10): RSS grew 12.0 % (10000 → 11200 kB)");
    // the same growth during warm-up only: flat
    let mut warm_growth = flat().1;
    warm_growth.retain(|s| s.name != "bridge");
    warm_growth.extend(follow(
        "bridge",
        10,
        0.0,
        0.0,
        120.0,
        |t| if t < 40.0 { 5_000 + 100 * t as u64 } else { 11_000 },
    ));
    assert!(judge(&rules(), &windows, &warm_growth, &names(), &no_losses()).failures.is_empty());
}

#[test]
fn every_process_must_be_followed_for_a_window() {
    let (windows, mut samples) = flat();
    // planner-0 restarted at 90 s: its first incarnation followed 40 → 85 s (45 s), the
    // second born at 90 s never warm: followed long enough by the first
    samples.retain(|s| s.name != "planner-0");
    samples.extend(follow("planner-0", 11, 0.0, 0.0, 85.0, |_| 12_000));
    samples.extend(follow("planner-0", 12, 90.0, 90.0, 120.0, |_| 12_000));
    let v = judge(&rules(), &windows, &samples, &names(), &no_losses());
    assert!(v.failures.is_empty(), "{:?}", v.failures);
    assert_eq!(v.rss_followed_s.get("planner-0"), Some(&45.0));
    // restarted at 50 s and at 100 s: no incarnation followed warm for a window
    samples.retain(|s| s.name != "planner-0");
    samples.extend(follow("planner-0", 11, 0.0, 0.0, 50.0, |_| 12_000));
    samples.extend(follow("planner-0", 12, 50.0, 50.0, 100.0, |_| 12_000));
    samples.extend(follow("planner-0", 13, 100.0, 100.0, 120.0, |_| 12_000));
    let v = judge(&rules(), &windows, &samples, &names(), &no_losses());
    fails_for(&v, "planner-0: RSS followed warm for 10 s only, less than a window (40 s)");
    // a process never seen at all
    let mut expected = names();
    expected.push("recorder".to_string());
    fails_for(&judge(&rules(), &windows, &flat().1, &expected, &no_losses()), "recorder: RSS followed warm for 0 s");
}

#[test]
fn an_uncounted_loss_fails() {
    let (windows, samples) = flat();
    let mut losses = no_losses();
    losses.insert("bridge/safety".to_string(), (3, 2));
    let v = judge(&rules(), &windows, &samples, &names(), &losses);
    fails_for(&v, "bridge/safety: 3 messages missing from the file, 2 counted as dropped");
    assert_eq!(v.failures.len(), 1, "{:?}", v.failures);
}
