//! Test peers shared by the mocap integration tests.

pub mod natnet_peer;
