//! Service calls with timeouts and retries.

use std::time::{Duration, Instant};

use ros2_client::Client;

use crate::{Ros2Error, Ros2Node, block_on_timeout};

/// How patiently a service is called.
///
/// # Example
/// ```
/// let p = brswarm_ros2::CallPolicy::default();
/// assert_eq!((p.attempts, p.attempt_timeout.as_millis()), (5, 500));
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct CallPolicy {
    /// Requests sent before giving up (default 5; the first call after discovery is
    /// often lost).
    pub attempts: u32,
    /// How long each request waits for its response (default 500 ms).
    pub attempt_timeout: Duration,
}

impl Default for CallPolicy {
    fn default() -> Self {
        Self { attempts: 5, attempt_timeout: Duration::from_millis(500) }
    }
}

/// A service call in progress ([`ServiceCaller::start_call`]): its request, the
/// attempts sent so far and the current attempt's deadline.
#[derive(Debug, Clone)]
pub struct PendingCall<Req> {
    request: Req,
    policy: CallPolicy,
    sent: Vec<ros2_client::RmwRequestId>,
    started: Instant,
    deadline: Instant,
}

impl<Req> PendingCall<Req> {
    /// Requests sent so far (1 after `start_call`, at most `policy.attempts`).
    pub fn attempts_sent(&self) -> u32 {
        self.sent.len() as u32
    }

    /// Time since the first attempt was sent.
    pub fn elapsed(&self) -> Duration {
        self.started.elapsed()
    }

    /// The request.
    pub fn request(&self) -> &Req {
        &self.request
    }
}

/// Where a [`PendingCall`] stands after [`ServiceCaller::poll_call`].
#[derive(Debug, Clone, PartialEq)]
pub enum CallStatus<Resp> {
    /// No answer yet; attempts remain.
    Pending,
    /// The server answered.
    Answered(Resp),
    /// No answer after every attempt, or the middleware failed.
    Failed(Ros2Error),
}

/// A service client that calls with a [`CallPolicy`]: blocking ([`ServiceCaller::call`])
/// or polled ([`ServiceCaller::start_call`] + [`ServiceCaller::poll_call`]).
pub struct ServiceCaller<Req: ros2_client::Message, Resp: ros2_client::Message> {
    name: String,
    client: Client<Req, Resp>,
}

impl<Req: ros2_client::Message, Resp: ros2_client::Message> std::fmt::Debug for ServiceCaller<Req, Resp> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ServiceCaller").field("name", &self.name).finish_non_exhaustive()
    }
}

impl<Req, Resp> ServiceCaller<Req, Resp>
where
    Req: ros2_client::Message + Clone + 'static,
    Resp: ros2_client::Message + 'static,
{
    pub(crate) fn new(name: &str, client: Client<Req, Resp>) -> Self {
        Self { name: name.to_owned(), client }
    }

    /// The service's name.
    pub fn name(&self) -> &str {
        &self.name
    }

    /// Waits until a server matched the request and reply topics, at most `timeout`.
    pub fn wait_for_service(&self, node: &Ros2Node, timeout: Duration) -> Result<(), Ros2Error> {
        block_on_timeout(self.client.wait_for_service(node.node()), timeout).ok_or_else(|| Ros2Error::ServiceNotFound {
            service: self.name.clone(),
            waited_s: timeout.as_secs_f64(),
            domain_id: node.options().domain_id,
        })
    }

    /// True while a server is matched on both the request and the reply topic
    /// (non-blocking: reads the node's match table, no thread, no wait). Turns false
    /// again when the server goes away (its DDS endpoints are lost). Each check
    /// registers a status listener with the node that `ros2-client` frees only at the
    /// next graph event: fine now and then, not for every control period.
    pub fn is_service_available(&self, node: &Ros2Node) -> bool {
        use futures::FutureExt;
        self.client.wait_for_service(node.node()).now_or_never().is_some()
    }

    /// Starts a call without waiting for it: sends `request` (attempt 1) and returns the
    /// call's state; drive it with [`ServiceCaller::poll_call`]. Sending does not block.
    pub fn start_call(&self, request: Req, policy: CallPolicy) -> Result<PendingCall<Req>, Ros2Error> {
        let now = Instant::now();
        let mut call = PendingCall {
            request,
            policy: CallPolicy { attempts: policy.attempts.max(1), ..policy },
            sent: Vec::new(),
            started: now,
            deadline: now,
        };
        self.send_attempt(&mut call, now)?;
        Ok(call)
    }

    fn send_attempt(&self, call: &mut PendingCall<Req>, now: Instant) -> Result<(), Ros2Error> {
        let id = self
            .client
            .send_request(call.request.clone())
            .map_err(|e| Ros2Error::Write { topic: self.name.clone(), why: e.to_string() })?;
        call.sent.push(id);
        call.deadline = now + call.policy.attempt_timeout;
        Ok(())
    }

    /// Advances a call started with [`ServiceCaller::start_call`] without blocking: takes
    /// the responses that arrived; when the current attempt's `attempt_timeout` passed,
    /// resends (the request's next attempt), or fails after `policy.attempts` attempts
    /// with [`Ros2Error::ServiceTimeout`]. A late answer to any earlier attempt of the same
    /// call counts. Responses to other calls of this client are discarded, so drive one
    /// call per client at a time.
    pub fn poll_call(&self, call: &mut PendingCall<Req>) -> CallStatus<Resp> {
        loop {
            match self.client.receive_response() {
                Ok(Some((rid, resp))) if call.sent.contains(&rid) => return CallStatus::Answered(resp),
                Ok(Some(_)) => continue, // an abandoned call's late answer
                Ok(None) => break,
                Err(e) => return CallStatus::Failed(Ros2Error::Read { topic: self.name.clone(), why: e.to_string() }),
            }
        }
        let now = Instant::now();
        if now < call.deadline {
            return CallStatus::Pending;
        }
        if call.attempts_sent() >= call.policy.attempts {
            return CallStatus::Failed(Ros2Error::ServiceTimeout {
                service: self.name.clone(),
                attempts: call.attempts_sent(),
                timeout_ms: call.policy.attempt_timeout.as_millis() as u64,
            });
        }
        match self.send_attempt(call, now) {
            Ok(()) => CallStatus::Pending,
            Err(e) => CallStatus::Failed(e),
        }
    }

    /// Sends `request` and waits for its response; resends up to `policy.attempts`
    /// times when none comes within `policy.attempt_timeout` (blocking: at most
    /// attempts × timeout). A late answer to an earlier attempt counts. The polled form
    /// is [`ServiceCaller::start_call`] + [`ServiceCaller::poll_call`].
    pub fn call(&self, request: &Req, policy: CallPolicy) -> Result<Resp, Ros2Error> {
        let mut call = self.start_call(request.clone(), policy)?;
        loop {
            match self.poll_call(&mut call) {
                CallStatus::Pending => std::thread::sleep(Duration::from_millis(1)),
                CallStatus::Answered(resp) => return Ok(resp),
                CallStatus::Failed(e) => return Err(e),
            }
        }
    }
}
