//! SIGTERM lands the sim drones and ends the bridge and the mocap (threads of this test)
//! with success (its own test binary, the one file outside `tests/tests/e2e/`: the signal
//! flag is process-wide, and the SIGTERM it sends itself would stop every in-process
//! service of the tests beside it).

use std::thread;
use std::time::Duration;

use brswarm_e2e::{TestRun, collect_until_done, install_signal_handler, wait_for};
use brswarm_msgs::{Bus, topic};

#[test]
fn sigterm_lands_then_both_services_exit_cleanly() {
    install_signal_handler();
    let run = TestRun::new("test-bridge-signal");
    let args = run.args(&run.write_config("[scenario]\nagents = 3\n"), &["bridge.sim_noise_m=0.0"]);
    let bus = Bus::open(&run.id, "test-observer").expect("bus");
    let states = bus.subscriber(topic::MOCAP_STATE).expect("sub");
    let truths = bus.subscriber(topic::SIM_TRUTH).expect("sub");
    let bridge_args = args.clone();
    let bridge = thread::spawn(move || brswarm_bridge::run(&bridge_args));
    let mocap = thread::spawn(move || brswarm_mocap::run(&args));
    wait_for(&states, Duration::from_secs(10), |s| s.valid[..3].iter().all(|v| *v)).expect("mocap tracks all");

    // SAFETY: kill(2) on our own pid; ctrlc's handler (installed above) sets the flag.
    let rc = unsafe { libc::kill(libc::getpid(), libc::SIGTERM) };
    assert_eq!(rc, 0);

    let (bridge, during) = collect_until_done(&truths, bridge);
    assert!(bridge.is_ok(), "the bridge lands and exits 0: {bridge:?}");
    let mocap = mocap.join().expect("mocap thread");
    assert!(mocap.is_ok(), "the mocap exits 0: {mocap:?}");
    let last = during.last().expect("truth while landing");
    let first = during.first().expect("truth while landing");
    assert!((0..3).all(|i| first.position_m[i][2] > 0.2), "not airborne at the signal: {:?}", &first.position_m[..3]);
    assert!((0..3).all(|i| last.position_m[i][2] == 0.0), "not all down: {:?}", &last.position_m[..3]);
}
