//! What a pose source delivers: one frame of rigid-body positions.

use nalgebra::Vector3;

/// One rigid body in a [`Frame`].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BodySample {
    /// The body, an index into the source's [`body_names`](crate::Source::body_names).
    pub body: usize,
    /// Position, m, world frame (meaningless when not `tracked`).
    pub position_m: Vector3<f64>,
    /// The mocap system saw the body in this frame.
    pub tracked: bool,
}

/// One mocap frame: every body the source knows, captured at one instant.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Frame {
    /// The source's frame counter (NatNet frame id, sim frame, replayed frame).
    pub number: u64,
    /// When the poses were captured, `CLOCK_MONOTONIC` ns (the source's latency removed
    /// where it knows it).
    pub capture_mono_ns: u64,
    /// The bodies; a body missing from the list counts as not tracked.
    pub bodies: Vec<BodySample>,
}
