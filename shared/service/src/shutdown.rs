//! One process-wide handler for SIGINT, SIGTERM and SIGHUP, counted apart.
//!
//! The signals mean different things to a process that can move a drone
//! (`docs/safety.md`, "Signals"):
//!
//! - **SIGTERM and SIGHUP** (a closed terminal, an SSH drop, `kill`, the launcher's death
//!   through `PR_SET_PDEATHSIG`) mean *land and finish*, however many arrive;
//! - **SIGINT** (ctrl-c) means the same the first time; only a **second SIGINT** is an
//!   emergency ([`Shutdown::emergency_requested`]).
//!
//! `ctrlc` (with its `termination` feature) folds all three into one callback and so cannot
//! tell a second ctrl-c from a SIGHUP that follows a SIGTERM; `signal-hook`'s iterator keeps
//! them apart, and counts on a thread of its own (nothing runs in the signal handler but
//! signal-hook's async-signal-safe write).

use std::sync::Arc;
use std::sync::Mutex;
use std::sync::atomic::{AtomicBool, AtomicU32, Ordering};

use signal_hook::consts::{SIGHUP, SIGINT, SIGTERM};
use signal_hook::iterator::Signals;

use crate::ServiceError;

static FLAG: Mutex<Option<Arc<Shutdown>>> = Mutex::new(None);

/// The process's shutdown flag: set by SIGINT, SIGTERM or SIGHUP (or
/// [`Shutdown::request`]), with the interrupts counted apart from the terminations.
///
/// # Example
/// ```
/// use brswarm_service::{Shutdown, SignalKind};
/// let s = Shutdown::default();
/// s.note(SignalKind::Hangup);
/// s.note(SignalKind::Terminate);
/// assert!(s.is_requested() && !s.emergency_requested()); // however many: land and finish
/// s.note(SignalKind::Interrupt);
/// assert!(!s.emergency_requested());
/// s.note(SignalKind::Interrupt); // only a second ctrl-c is an emergency
/// assert!(s.emergency_requested());
/// assert_eq!((s.interrupts(), s.terminations()), (2, 2));
/// ```
#[derive(Debug, Default)]
pub struct Shutdown {
    requested: AtomicBool,
    interrupts: AtomicU32,
    terminations: AtomicU32,
    hangups: AtomicU32,
}

/// What a signal asks of the process.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum SignalKind {
    /// SIGINT (ctrl-c): land and finish; the second one: emergency.
    Interrupt,
    /// SIGTERM: land and finish.
    Terminate,
    /// SIGHUP (the terminal closed): land and finish.
    Hangup,
}

impl SignalKind {
    /// The signal's name, `SIGINT`, `SIGTERM` or `SIGHUP`.
    pub const fn name(self) -> &'static str {
        match self {
            Self::Interrupt => "SIGINT",
            Self::Terminate => "SIGTERM",
            Self::Hangup => "SIGHUP",
        }
    }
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
        let mut signals = Signals::new([SIGINT, SIGTERM, SIGHUP]).map_err(ServiceError::Signal)?;
        let h = flag.clone();
        std::thread::Builder::new()
            .name("signals".into())
            .spawn(move || {
                for sig in signals.forever() {
                    h.note(match sig {
                        SIGINT => SignalKind::Interrupt,
                        SIGHUP => SignalKind::Hangup,
                        _ => SignalKind::Terminate,
                    });
                }
            })
            .map_err(ServiceError::Signal)?;
        *slot = Some(flag.clone());
        Ok(flag)
    }

    /// Counts one signal of `kind` and requests shutdown (what the handler does).
    pub fn note(&self, kind: SignalKind) {
        let counter = match kind {
            SignalKind::Interrupt => &self.interrupts,
            SignalKind::Terminate => &self.terminations,
            SignalKind::Hangup => {
                self.hangups.fetch_add(1, Ordering::SeqCst);
                &self.terminations
            }
        };
        counter.fetch_add(1, Ordering::SeqCst);
        self.requested.store(true, Ordering::SeqCst);
    }

    /// True once a signal arrived or [`Shutdown::request`] was called.
    pub fn is_requested(&self) -> bool {
        self.requested.load(Ordering::SeqCst)
    }

    /// True once a second SIGINT arrived: the emergency stop (motors off). SIGTERM and
    /// SIGHUP never escalate.
    pub fn emergency_requested(&self) -> bool {
        self.interrupts() >= 2
    }

    /// SIGINTs received so far.
    pub fn interrupts(&self) -> u32 {
        self.interrupts.load(Ordering::SeqCst)
    }

    /// SIGTERMs and SIGHUPs received so far.
    pub fn terminations(&self) -> u32 {
        self.terminations.load(Ordering::SeqCst)
    }

    /// SIGHUPs received so far (counted in [`terminations`](Self::terminations) too).
    pub fn hangups(&self) -> u32 {
        self.hangups.load(Ordering::SeqCst)
    }

    /// The first signal's kind that explains the shutdown, for messages: SIGINT when any
    /// came, else SIGHUP when any came, else SIGTERM; `None` without a signal.
    pub fn cause(&self) -> Option<SignalKind> {
        if self.interrupts() > 0 {
            Some(SignalKind::Interrupt)
        } else if self.hangups.load(Ordering::SeqCst) > 0 {
            Some(SignalKind::Hangup)
        } else if self.terminations() > 0 {
            Some(SignalKind::Terminate)
        } else {
            None
        }
    }

    /// Requests shutdown from inside the process.
    pub fn request(&self) {
        self.requested.store(true, Ordering::SeqCst);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn terminations_never_escalate_however_many() {
        let s = Shutdown::default();
        for _ in 0..10 {
            s.note(SignalKind::Terminate);
            s.note(SignalKind::Hangup);
        }
        assert!(s.is_requested());
        assert!(!s.emergency_requested());
        assert_eq!(s.terminations(), 20);
        assert_eq!(s.cause(), Some(SignalKind::Hangup));
    }

    #[test]
    fn one_interrupt_lands_the_second_is_the_emergency() {
        let s = Shutdown::default();
        assert_eq!(s.cause(), None);
        s.note(SignalKind::Terminate);
        s.note(SignalKind::Interrupt);
        assert!(!s.emergency_requested(), "a SIGTERM and one SIGINT are not two ctrl-c");
        s.note(SignalKind::Interrupt);
        assert!(s.emergency_requested());
        assert_eq!(s.cause(), Some(SignalKind::Interrupt));
    }

    #[test]
    fn request_sets_the_flag_without_a_signal() {
        let s = Shutdown::default();
        s.request();
        assert!(s.is_requested());
        assert_eq!((s.interrupts(), s.terminations(), s.cause()), (0, 0, None));
    }
}
