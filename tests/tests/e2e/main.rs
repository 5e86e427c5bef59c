//! The e2e integration tests, one binary (one link, one harness: the tests of every
//! file below share its threads). Each module is one file of tests.

mod bridge_and_mocap;
mod check;
mod coordinator_stack;
mod crazyflie_model;
mod crazyswarm2_dry_run;
mod crazyswarm2_standin;
mod faults;
mod launcher_signals;
mod live_view;
mod natnet_standin;
mod plan_then_fly_safety;
mod poses_publisher;
mod recording;
mod stack;
mod top;
mod uncontrolled;
