//! The bridge integration tests, one binary (one link, one harness: the tests of every
//! file below share its threads). Each module is one file of tests.

/// The tests that fly the Crazyswarm2 stand-in, one at a time across the modules: they
/// read rates and gaps from the stand-in's log, which another stand-in's load would skew.
pub static SERIAL: std::sync::Mutex<()> = std::sync::Mutex::new(());

mod conformance;
mod crazyswarm2_faults;
mod poses_out;
mod robot_status;
mod standby_lander;
