//! A fixed-capacity predicted trajectory (positions over the horizon).

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};
use serde_big_array::BigArray;

use crate::MAX_HORIZON;
use crate::zero_default::zero_default;

/// Positions over the planning horizon, metres, world frame.
///
/// `points[k]` is the position after executing action `k`, i.e. p_{k+1} of the single
/// integrator p_{k+1} = p_k + dt·a_k. Only the first `horizon` entries of the enclosing
/// message are meaningful; the rest are zero.
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
#[type_name("brswarm::Trajectory")]
pub struct Trajectory {
    /// Positions p_1..p_H, metres; `[x, y, z]`.
    #[serde(with = "BigArray")]
    pub points: [[f64; 3]; MAX_HORIZON],
}

impl Trajectory {
    /// All points at the origin.
    pub const ZERO: Self = Self { points: [[0.0; 3]; MAX_HORIZON] };
}

zero_default!(Trajectory);
