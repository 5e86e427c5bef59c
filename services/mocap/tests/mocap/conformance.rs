//! The source conformance suite, run against every source that is built (now: `sim`).

use brswarm_mocap::conformance::{self, SimSourceHarness};

#[test]
fn the_sim_source_conforms() {
    conformance::run_all(|| SimSourceHarness::new(0.001, 0.0, 11));
}

#[test]
fn the_sim_source_conforms_without_noise() {
    conformance::run_all(|| SimSourceHarness::new(0.0, 0.0, 12));
}
