//! The test process's signal handler.

use std::sync::Once;

/// Installs the process's signal handler ([`brswarm_service::Shutdown::install`]) once,
/// before any service thread starts (the installation must not race with itself).
pub fn install_signal_handler() {
    static ONCE: Once = Once::new();
    ONCE.call_once(|| {
        brswarm_service::Shutdown::install().expect("signal handler");
    });
}
