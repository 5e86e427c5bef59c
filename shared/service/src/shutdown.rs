//! One process-wide SIGINT/SIGTERM handler.

use std::sync::Arc;
use std::sync::OnceLock;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use crate::ServiceError;

static FLAG: OnceLock<Arc<Shutdown>> = OnceLock::new();

/// Set when the process got SIGINT or SIGTERM (counted, so a second ctrl-c can escalate).
#[derive(Debug, Default)]
pub struct Shutdown {
    requested: AtomicBool,
    signals: AtomicU32,
}

impl Shutdown {
    /// Installs the handler on first call and returns the process's flag.
    /// iceoryx2 nodes and waitsets must be created with signal handling disabled
    /// (the bus does that) or iceoryx2 replaces this handler.
    pub fn install() -> Result<Arc<Shutdown>, ServiceError> {
        if let Some(f) = FLAG.get() {
            return Ok(f.clone());
        }
        let flag = Arc::new(Shutdown::default());
        let h = flag.clone();
        ctrlc::set_handler(move || {
            h.signals.fetch_add(1, Ordering::SeqCst);
            h.requested.store(true, Ordering::SeqCst);
        })?;
        Ok(FLAG.get_or_init(|| flag).clone())
    }

    /// True once a signal arrived or [`Shutdown::request`] was called.
    pub fn is_requested(&self) -> bool {
        self.requested.load(Ordering::SeqCst)
    }

    /// Signals received so far.
    pub fn signals(&self) -> u32 {
        self.signals.load(Ordering::SeqCst)
    }

    /// Requests shutdown from inside the process.
    pub fn request(&self) {
        self.requested.store(true, Ordering::SeqCst);
    }
}
