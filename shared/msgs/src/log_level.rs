//! iceoryx2's log level, set once per process.

use iceoryx2::prelude::{LogLevel, set_log_level_from_env_or};

/// Sets iceoryx2's log level from `IOX2_LOG_LEVEL` (`trace`, `debug`, `info`, `warn`,
/// `error`, `fatal`), or `Warn` when unset. Call it first thing in `main`: iceoryx2 does not
/// read the variable by itself, and its default (`Info`) is chatty for a 16-process stack.
pub fn init_iceoryx_log_level() {
    set_log_level_from_env_or(LogLevel::Warn);
}
