//! One process-wide SIGINT/SIGTERM handler.

use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use crate::ServiceError;

static FLAG: Mutex<Option<Arc<Shutdown>>> = Mutex::new(None);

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
    /// Safe to call from several threads at once: the first call installs, the others wait.
    pub fn install() -> Result<Arc<Shutdown>, ServiceError> {
        let mut slot = FLAG.lock().unwrap_or_else(|e| e.into_inner());
        if let Some(f) = slot.as_ref() {
            return Ok(f.clone());
        }
        let flag = Arc::new(Shutdown::default());
        let h = flag.clone();
        ctrlc::set_handler(move || {
            h.signals.fetch_add(1, Ordering::SeqCst);
            h.requested.store(true, Ordering::SeqCst);
        })?;
        *slot = Some(flag.clone());
        Ok(flag)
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
