//! Every message type starts all zero: `Default` is its `ZERO` constant.

/// Implements `Default` for a type as its `ZERO` constant.
macro_rules! zero_default {
    ($ty:ty) => {
        impl Default for $ty {
            fn default() -> Self {
                Self::ZERO
            }
        }
    };
}

pub(crate) use zero_default;
