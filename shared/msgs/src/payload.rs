//! What every brswarm message type is.

use core::fmt::Debug;

use iceoryx2::prelude::ZeroCopySend;
use postcard_schema::Schema;
use serde::{Serialize, de::DeserializeOwned};

use crate::{Header, Topic};

/// A message that travels on exactly one brswarm service.
///
/// Implemented by the eight payload types of this crate: `#[repr(C)]`, fixed capacity, no
/// pointers ([`ZeroCopySend`]), [`Copy`] (the bus copies samples out of shared memory), and
/// serde + [`Schema`] so the recorder can postcard-encode them with an embedded schema.
pub trait Payload:
    ZeroCopySend + Debug + Copy + Default + Send + Serialize + DeserializeOwned + Schema + 'static
{
    /// The service this payload travels on.
    const TOPIC: Topic<Self>;

    /// The run/cycle/time stamp of the message.
    fn header(&self) -> &Header;

    /// Mutable access to the stamp (e.g. to re-stamp before publishing).
    fn header_mut(&mut self) -> &mut Header;
}

/// Implements [`Payload`] for a type whose first field is `header: Header`, and
/// `Default` as its all-zero `ZERO` constant.
///
/// After a `;`, the clamped counts the type reads from its own fields: `agents` adds
/// `agent_count()` (`n_agents` clamped to [`MAX_AGENTS`](crate::MAX_AGENTS)), `horizon`
/// adds `horizon_steps()` (`horizon` clamped to [`MAX_HORIZON`](crate::MAX_HORIZON)).
macro_rules! impl_payload {
    ($ty:ty, $topic:expr $(; $($count:ident),+)?) => {
        impl $crate::Payload for $ty {
            const TOPIC: $crate::Topic<Self> = $topic;

            fn header(&self) -> &$crate::Header {
                &self.header
            }

            fn header_mut(&mut self) -> &mut $crate::Header {
                &mut self.header
            }
        }

        $crate::zero_default::zero_default!($ty);

        $($($crate::payload::impl_payload!(@count $ty, $count);)+)?
    };
    (@count $ty:ty, agents) => {
        impl $ty {
            /// `n_agents` clamped to [`MAX_AGENTS`](crate::MAX_AGENTS) (safe to index with).
            pub fn agent_count(&self) -> usize {
                (self.n_agents as usize).min($crate::MAX_AGENTS)
            }
        }
    };
    (@count $ty:ty, horizon) => {
        impl $ty {
            /// `horizon` clamped to [`MAX_HORIZON`](crate::MAX_HORIZON) (safe to index with).
            pub fn horizon_steps(&self) -> usize {
                (self.horizon as usize).min($crate::MAX_HORIZON)
            }
        }
    };
}

pub(crate) use impl_payload;

#[cfg(test)]
mod tests;
