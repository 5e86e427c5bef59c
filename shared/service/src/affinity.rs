//! CPU pinning with `sched_setaffinity(2)`: a planner runs on its own core(s), the
//! coordinator beside the planners' main threads, `brswarm bench --stack` likewise.
//!
//! # Example
//! ```
//! use brswarm_service::affinity;
//! let allowed = affinity::allowed_cores().unwrap();
//! assert!(!allowed.is_empty());
//! // Two best-response threads starting at the last allowed core wrap around.
//! let last = *allowed.last().unwrap();
//! let cores = affinity::worker_cores(&allowed, last, 2).unwrap();
//! assert_eq!(cores[0], last);
//! assert_eq!(cores[1], if allowed.len() > 1 { allowed[0] } else { last });
//! ```

use std::io;

/// Why a thread could not be pinned, or its affinity read.
#[derive(Debug, thiserror::Error)]
pub enum AffinityError {
    /// A core this process may not run on.
    #[error("--core {core} is not available to this process (allowed cores: {allowed:?})")]
    CoreUnavailable {
        /// The core asked for.
        core: usize,
        /// The cores the process may run on.
        allowed: Vec<usize>,
    },
    /// Reading or setting the CPU affinity failed.
    #[error("cannot {action} the CPU affinity (core {core:?}): {source}")]
    Os {
        /// `"read"` or `"set"`.
        action: &'static str,
        /// The core being pinned to, if any.
        core: Option<usize>,
        /// The OS error.
        #[source]
        source: io::Error,
    },
}

/// The cores the calling thread may run on (its affinity mask), ascending.
pub fn allowed_cores() -> Result<Vec<usize>, AffinityError> {
    // SAFETY: cpu_set_t is plain data; all-zero is a valid (empty) set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: pid 0 = the calling thread; `set` is a valid, writable cpu_set_t of the size passed.
    let rc = unsafe { libc::sched_getaffinity(0, size_of::<libc::cpu_set_t>(), &mut set) };
    if rc != 0 {
        return Err(AffinityError::Os { action: "read", core: None, source: io::Error::last_os_error() });
    }
    let max = 8 * size_of::<libc::cpu_set_t>();
    // SAFETY: every index is below the set's capacity in bits.
    Ok((0..max).filter(|&c| unsafe { libc::CPU_ISSET(c, &set) }).collect())
}

/// Pins the calling thread to `core` alone.
pub fn pin_current_thread(core: usize) -> Result<(), AffinityError> {
    if core >= 8 * size_of::<libc::cpu_set_t>() {
        return Err(AffinityError::CoreUnavailable { core, allowed: allowed_cores()? });
    }
    // SAFETY: cpu_set_t is plain data; all-zero is a valid (empty) set.
    let mut set: libc::cpu_set_t = unsafe { std::mem::zeroed() };
    // SAFETY: `core` is below the set's capacity (checked above).
    unsafe { libc::CPU_SET(core, &mut set) };
    // SAFETY: pid 0 = the calling thread; `set` is a valid cpu_set_t of the size passed.
    let rc = unsafe { libc::sched_setaffinity(0, size_of::<libc::cpu_set_t>(), &set) };
    if rc != 0 {
        return Err(AffinityError::Os { action: "set", core: Some(core), source: io::Error::last_os_error() });
    }
    Ok(())
}

/// The cores of `threads` best-response threads of a planner pinned to `core`: `core`
/// first, then the next allowed cores in ascending order, wrapping around (a planner with
/// 2 threads on a 2-core machine uses both cores during its turn).
pub fn worker_cores(allowed: &[usize], core: usize, threads: usize) -> Result<Vec<usize>, AffinityError> {
    let Some(first) = allowed.iter().position(|&c| c == core) else {
        return Err(AffinityError::CoreUnavailable { core, allowed: allowed.to_vec() });
    };
    Ok((0..threads).map(|k| allowed[(first + k) % allowed.len()]).collect())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn worker_cores_wrap_around_the_allowed_set() {
        assert_eq!(worker_cores(&[0, 1], 1, 3).expect("allowed"), vec![1, 0, 1]);
        assert_eq!(worker_cores(&[2, 5, 7], 5, 2).expect("allowed"), vec![5, 7]);
        assert!(matches!(worker_cores(&[0, 1], 4, 1), Err(AffinityError::CoreUnavailable { core: 4, .. })));
    }

    #[test]
    fn a_thread_can_be_pinned_to_an_allowed_core() {
        let allowed = allowed_cores().expect("affinity readable");
        let core = *allowed.last().expect("some core");
        std::thread::spawn(move || {
            pin_current_thread(core).expect("pinned");
            assert_eq!(allowed_cores().expect("readable"), vec![core]);
        })
        .join()
        .expect("thread");
        assert!(matches!(pin_current_thread(1 << 20), Err(AffinityError::CoreUnavailable { .. })));
    }
}
