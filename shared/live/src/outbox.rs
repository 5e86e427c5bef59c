//! [`Outbox`]: what one client has yet to receive — every control message, in order, and at
//! most `backlog` data messages, the oldest dropped (and counted) when the client falls behind.

use std::collections::VecDeque;

/// The control messages one client may have waiting before it is disconnected as too slow
/// (advertisements, statuses, service answers: a handful per connection; the foxglove SDK's
/// own limit for its control queue is its backlog, 1024 by default).
pub const CONTROL_LIMIT: usize = 1024;

/// A client queued more than [`CONTROL_LIMIT`] control messages without reading them.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct ControlOverflow;

/// The queue in front of one client: a FIFO of control and data messages in arrival order,
/// holding at most `backlog` data messages. Pushing data into a full backlog drops the
/// oldest data message still queued (never a control message) and counts it.
///
/// # Example
/// ```
/// use brswarm_live::Outbox;
/// let mut q = Outbox::new(2);
/// q.push_control("advertise").unwrap();
/// q.push_data("a");
/// q.push_data("b");
/// q.push_data("c"); // the backlog holds 2: "a" is dropped
/// assert_eq!(q.dropped(), 1);
/// assert_eq!(q.pop(), Some("advertise"));
/// assert_eq!((q.pop(), q.pop(), q.pop()), (Some("b"), Some("c"), None));
/// ```
#[derive(Debug, Clone)]
pub struct Outbox<T> {
    queue: VecDeque<(bool, T)>,
    backlog: usize,
    data: usize,
    control: usize,
    dropped: u64,
}

impl<T> Outbox<T> {
    /// An empty outbox keeping at most `backlog` (≥ 1) data messages.
    pub fn new(backlog: usize) -> Self {
        Self { queue: VecDeque::new(), backlog: backlog.max(1), data: 0, control: 0, dropped: 0 }
    }

    /// Queues a data message; returns how many old data messages it pushed out (0 or 1).
    pub fn push_data(&mut self, message: T) -> u64 {
        let mut dropped = 0;
        if self.data >= self.backlog
            && let Some(k) = self.queue.iter().position(|(is_data, _)| *is_data)
        {
            self.queue.remove(k);
            self.data -= 1;
            dropped = 1;
        }
        self.queue.push_back((true, message));
        self.data += 1;
        self.dropped += dropped;
        dropped
    }

    /// Queues a control message; fails when [`CONTROL_LIMIT`] are already waiting (the
    /// client does not read: disconnect it).
    pub fn push_control(&mut self, message: T) -> Result<(), ControlOverflow> {
        if self.control >= CONTROL_LIMIT {
            return Err(ControlOverflow);
        }
        self.queue.push_back((false, message));
        self.control += 1;
        Ok(())
    }

    /// The oldest message still queued.
    pub fn pop(&mut self) -> Option<T> {
        let (is_data, message) = self.queue.pop_front()?;
        if is_data {
            self.data -= 1;
        } else {
            self.control -= 1;
        }
        Some(message)
    }

    /// Data messages dropped so far.
    pub fn dropped(&self) -> u64 {
        self.dropped
    }

    /// Messages queued (control and data).
    pub fn len(&self) -> usize {
        self.queue.len()
    }

    /// True when nothing is queued.
    pub fn is_empty(&self) -> bool {
        self.queue.is_empty()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    proptest! {
        /// Against a model: every control message comes out, in order; the data that comes
        /// out is the newest data in arrival order with at most `backlog` of it queued at any
        /// time; what is missing is exactly what was counted as dropped.
        #[test]
        fn keeps_controls_and_the_newest_data(backlog in 1usize..8, ops in proptest::collection::vec(0u8..4, 0..200)) {
            let mut q = Outbox::new(backlog);
            let (mut pushed_data, mut out) = (0u64, Vec::new());
            for (i, op) in ops.iter().enumerate() {
                match op {
                    0 => q.push_control((false, i)).expect("below the control limit"),
                    1 | 2 => { q.push_data((true, i)); pushed_data += 1; }
                    _ => out.extend(q.pop()),
                }
                let queued_data = q.queue.iter().filter(|(d, _)| *d).count();
                prop_assert!(queued_data <= backlog);
                prop_assert_eq!(queued_data, q.data);
            }
            while let Some(m) = q.pop() { out.push(m); }
            let controls: Vec<usize> = ops.iter().enumerate().filter(|(_, o)| **o == 0).map(|(i, _)| i).collect();
            let got_controls: Vec<usize> = out.iter().filter(|(d, _)| !d).map(|(_, i)| *i).collect();
            prop_assert_eq!(got_controls, controls);
            let got_data: Vec<usize> = out.iter().filter(|(d, _)| *d).map(|(_, i)| *i).collect();
            prop_assert!(got_data.windows(2).all(|w| w[0] < w[1]), "in order");
            prop_assert_eq!(got_data.len() as u64 + q.dropped(), pushed_data);
            let all: Vec<usize> = out.iter().map(|(_, i)| *i).collect();
            prop_assert!(all.windows(2).all(|w| w[0] < w[1]), "arrival order kept across kinds");
        }
    }

    #[test]
    fn too_many_controls_overflow() {
        let mut q = Outbox::new(1);
        for k in 0..CONTROL_LIMIT {
            q.push_control(k).expect("room");
        }
        assert_eq!(q.push_control(0), Err(ControlOverflow));
        assert_eq!(q.pop(), Some(0));
        assert!(q.push_control(1).is_ok());
    }
}
