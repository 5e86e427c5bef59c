//! A fixed-capacity action sequence (velocities over the horizon).

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Deserialize, Serialize};
use serde_big_array::BigArray;

use crate::MAX_HORIZON;
use crate::zero_default::zero_default;

/// Actions a_0..a_{H-1} of the single integrator: velocities, metres per second, world frame.
///
/// Only the first `horizon` entries of the enclosing message are meaningful; the rest are
/// zero.
#[repr(C)]
#[derive(ZeroCopySend, Debug, Clone, Copy, PartialEq, Serialize, Deserialize, Schema)]
#[type_name("brswarm::ActionSequence")]
pub struct ActionSequence {
    /// Velocities a_0..a_{H-1}, m/s; `[x, y, z]`.
    #[serde(with = "BigArray")]
    pub actions: [[f64; 3]; MAX_HORIZON],
}

impl ActionSequence {
    /// All actions zero (hover).
    pub const ZERO: Self = Self { actions: [[0.0; 3]; MAX_HORIZON] };
}

zero_default!(ActionSequence);
