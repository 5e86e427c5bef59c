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

/// A service client that calls with a [`CallPolicy`] (blocking).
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

    /// True once a server matched (non-blocking check).
    pub fn is_service_available(&self, node: &Ros2Node) -> bool {
        self.wait_for_service(node, Duration::from_millis(1)).is_ok()
    }

    /// Sends `request` and waits for its response; resends up to `policy.attempts`
    /// times when none comes within `policy.attempt_timeout`.
    pub fn call(&self, request: &Req, policy: CallPolicy) -> Result<Resp, Ros2Error> {
        let attempts = policy.attempts.max(1);
        for _ in 0..attempts {
            let id = self
                .client
                .send_request(request.clone())
                .map_err(|e| Ros2Error::Write { topic: self.name.clone(), why: e.to_string() })?;
            let deadline = Instant::now() + policy.attempt_timeout;
            while Instant::now() < deadline {
                match self.client.receive_response() {
                    Ok(Some((rid, resp))) if rid == id => return Ok(resp),
                    // Someone else's (or an earlier attempt's) response.
                    Ok(Some(_)) => continue,
                    Ok(None) => std::thread::sleep(Duration::from_millis(1)),
                    Err(e) => return Err(Ros2Error::Read { topic: self.name.clone(), why: e.to_string() }),
                }
            }
        }
        Err(Ros2Error::ServiceTimeout {
            service: self.name.clone(),
            attempts,
            timeout_ms: policy.attempt_timeout.as_millis() as u64,
        })
    }
}
