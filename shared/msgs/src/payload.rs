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

/// Implements [`Payload`] for a type whose first field is `header: Header`.
macro_rules! impl_payload {
    ($ty:ty, $topic:expr) => {
        impl $crate::Payload for $ty {
            const TOPIC: $crate::Topic<Self> = $topic;

            fn header(&self) -> &$crate::Header {
                &self.header
            }

            fn header_mut(&mut self) -> &mut $crate::Header {
                &mut self.header
            }
        }
    };
}

pub(crate) use impl_payload;

#[cfg(test)]
mod tests;
