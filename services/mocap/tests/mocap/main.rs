//! The mocap integration tests, one binary (one link, one harness: the tests of every
//! file below share its threads). Each module is one file of tests.

mod conformance;
mod natnet;
mod poses;
mod process;
mod support;
