//! Waiting for samples on the iceoryx2 bus.

use std::time::{Duration, Instant};

use brswarm_msgs::{Payload, Subscriber};

/// Waits up to `timeout` for a sample of `sub` for which `ok` holds; returns it.
pub fn wait_for<T: Payload>(sub: &Subscriber<T>, timeout: Duration, mut ok: impl FnMut(&T) -> bool) -> Option<T> {
    let start = Instant::now();
    while start.elapsed() < timeout {
        for sample in sub.wait(Duration::from_millis(50)).expect("wait") {
            if ok(&sample) {
                return Some(sample);
            }
        }
    }
    None
}

/// Collects every sample of `sub` until `thread` has finished (a publisher's unread
/// samples may go with it when its process or thread ends), then joins it.
pub fn collect_until_done<T: Payload, R>(sub: &Subscriber<T>, thread: std::thread::JoinHandle<R>) -> (R, Vec<T>) {
    let mut got = Vec::new();
    while !thread.is_finished() {
        got.extend(sub.wait(Duration::from_millis(20)).expect("wait"));
    }
    got.extend(sub.drain().expect("drain"));
    (thread.join().expect("the thread does not panic"), got)
}
