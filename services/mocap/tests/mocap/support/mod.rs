//! Test peers shared by the mocap integration tests.

#![allow(dead_code)] // every test binary uses a part of the peers' options

pub mod natnet_peer;
