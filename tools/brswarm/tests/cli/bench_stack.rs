//! `brswarm bench --stack` end to end: a short swap4 through the real binary and the real
//! stack (the service binaries must be built beside it: `cargo build --workspace --bins`,
//! same profile as the test). Checks the printed table and the JSON figures, never a speed.

use std::path::{Path, PathBuf};
use std::process::Command;

fn brswarm() -> PathBuf {
    let exe = PathBuf::from(env!("CARGO_BIN_EXE_brswarm"));
    let dir = exe.parent().expect("the brswarm binary has a folder");
    for bin in ["brswarm-recorder", "brswarm-mocap", "brswarm-bridge", "brswarm-planner", "brswarm-coordinator"] {
        assert!(
            dir.join(bin).exists(),
            "{} is missing: build the service binaries first (`cargo build --workspace --bins`, same profile as the test)",
            dir.join(bin).display()
        );
    }
    exe
}

#[test]
fn stack_bench_prints_and_writes_the_figures() {
    let exe = brswarm();
    let scratch = tempfile::tempdir().expect("temp dir");
    let config = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/swap4.toml");
    let json = scratch.path().join("stack.json");
    let out = Command::new(exe)
        .current_dir(scratch.path())
        .env("RUST_BACKTRACE", "0")
        .arg("bench")
        .arg("--stack")
        .arg(&config)
        .args(["--stack-samples", "2000", "--set", "game.steps=10", "--set"])
        .arg(format!("launch.run_dir={}", scratch.path().join("runs").display()))
        .arg("--json")
        .arg(&json)
        .output()
        .expect("brswarm runs");
    let stdout = String::from_utf8_lossy(&out.stdout);
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert!(out.status.success(), "brswarm bench --stack failed: {}\n{stdout}\n{stderr}", out.status);
    for column in
        ["agents", "samples", "compared", "in-proc ms/it", "stack ms/it", "ratio", "exchange", "coord", "identical"]
    {
        assert!(stdout.contains(column), "no {column:?} in the table:\n{stdout}");
    }
    assert!(stdout.contains("cpu:") && stdout.contains("cores:"), "no machine facts:\n{stdout}");

    let text = std::fs::read_to_string(&json).expect("the JSON was written");
    let v: serde_json::Value = serde_json::from_str(&text).expect("JSON");
    assert_eq!(v["target_ratio"], 1.25);
    assert!(v["cores"].as_array().is_some_and(|c| !c.is_empty()), "{v}");
    let figures = v["figures"].as_array().expect("figures");
    assert_eq!(figures.len(), 1);
    let f = &figures[0];
    assert_eq!((f["agents"].as_u64(), f["samples"].as_u64()), (Some(4), Some(2000)));
    let c = &f["comparison"];
    assert!(c["cycles_compared"].as_u64().is_some_and(|n| n >= 1), "no compared cycle: {f}");
    for key in ["ratio", "ratio_all", "in_process_ms_per_iteration", "stack_ms_per_iteration"] {
        assert!(c[key].as_f64().is_some_and(|x| x > 0.0), "{key} not positive: {f}");
    }
    // A clean cycle (no deadline missed) of the stack is its in-process replay bit for
    // bit: every one of them is identical, whatever the machine's load; the others may
    // differ (a late answer changes the profile), never more of them than there are.
    let count = |key: &str| c[key].as_u64().unwrap_or_else(|| panic!("{key} missing: {f}"));
    assert_eq!(count("identical_clean_cycles"), count("cycles_compared"), "a clean cycle differed: {f}");
    assert!(count("identical_cycles") >= count("identical_clean_cycles"), "{f}");
    assert!(count("identical_cycles") <= count("cycles_all") && count("cycles_all") >= count("cycles_compared"), "{f}");
    for figure in ["exchange_latency", "coordinator_overhead"] {
        let p = &f[figure];
        assert!(p["count"].as_u64().is_some_and(|n| n >= 1), "{figure}: {f}");
        let (p50, p99) = (p["p50_us"].as_f64(), p["p99_us"].as_f64());
        assert!(p50.is_some_and(|a| p99.is_some_and(|b| 0.0 <= a && a <= b)), "{figure}: p50 ≤ p99: {f}");
    }
    // /proc/loadavg is there on Linux: the figure is the machine's load, ≥ 0
    assert!(f["load_average_before_stack"].as_f64().is_some_and(|l| l >= 0.0), "{f}");
    assert!(Path::new(f["run_dir"].as_str().expect("run_dir")).join("run.mcap").exists(), "{f}");
}
