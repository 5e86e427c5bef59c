//! [`LiveServer`]: the foxglove SDK's WebSocket server on a private context, with one channel
//! per [`ChannelSpec`], behind the counting relay.

use std::net::SocketAddr;
use std::sync::Arc;
use std::sync::atomic::Ordering;
use std::time::Duration;

use brswarm_record::ChannelSpec;
use foxglove::{Context, PartialMetadata, RawChannel, Schema, WebSocketServer, WebSocketServerHandle};

use crate::live_stats::{Counters, SubscriptionCounter};
use crate::relay::{RelayConfig, accept_loop};
use crate::{LiveError, LiveStats};

/// The SDK's own per-client queue (its upstream side, drained by the relay at loopback
/// speed): large, so that it never is where messages are lost.
const SDK_BACKLOG: usize = 16_384;

/// How long stopping waits for clients to get their close frames.
const STOP_GRACE: Duration = Duration::from_millis(300);

/// Options of a [`LiveServer`].
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct LiveOptions {
    /// Data messages one client may have waiting; past that the oldest are dropped and
    /// counted ([`LiveStats::dropped`]). Default 256 (≈ 2 s of a 6-drone run's view).
    pub backlog: usize,
    /// Kernel send buffer of each client socket, bytes, so that a stalled client holds at
    /// most this much in the kernel on top of its backlog (0: the system's default, which
    /// grows to megabytes). Default 64 KiB: ≈ 1 s of a 6-drone view, and 13 MB/s to a
    /// client 5 ms away.
    pub send_buffer_bytes: usize,
    /// Nice value of the server's threads (Linux; 0 leaves the default priority). Default 0.
    pub nice: i32,
    /// The server name clients show. Default `"brswarm"`.
    pub name: String,
}

impl Default for LiveOptions {
    fn default() -> Self {
        Self { backlog: 256, send_buffer_bytes: 64 << 10, nice: 0, name: "brswarm".into() }
    }
}

/// A live Foxglove WebSocket server: [`log`](Self::log) bytes on a channel and every client
/// subscribed to it gets them, in the channel's own encoding and schema.
///
/// The channels are the [`ChannelSpec`]s given at start (the same specs an MCAP file's
/// channels are made from, so a live view and a file have the same schemas by construction).
/// Clients connect, subscribe and leave at any time; [`log`](Self::log) never waits for a
/// client: each client keeps at most [`LiveOptions::backlog`] data messages, a slow one
/// loses the oldest and they are counted ([`LiveStats`]).
///
/// The server runs on its own runtime thread (the SDK's server and the relay); logging is
/// a copy into the SDK's queues, made on the caller's thread.
///
/// # Example
/// ```no_run
/// use brswarm_live::{LiveOptions, LiveServer};
/// use brswarm_record::ChannelSpec;
/// let specs = [ChannelSpec::foreign("/diagnostics", "brswarm.Diagnostics", "jsonschema", b"{}", "json")];
/// let live = LiveServer::start("127.0.0.1:8765".parse().unwrap(), &specs, LiveOptions::default())?;
/// println!("Foxglove: Open connection → Foxglove WebSocket → {}", live.url());
/// live.log(0, 1_700_000_000_000_000_000, br#"{"cycle": 1}"#);
/// let stats = live.stop();
/// println!("{} sent, {} dropped", stats.sent, stats.dropped);
/// # Ok::<(), brswarm_live::LiveError>(())
/// ```
pub struct LiveServer {
    runtime: Option<tokio::runtime::Runtime>,
    _context: Arc<Context>,
    channels: Vec<Arc<RawChannel>>,
    sdk: Option<WebSocketServerHandle>,
    addr: SocketAddr,
    counters: Arc<Counters>,
}

impl std::fmt::Debug for LiveServer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("LiveServer").field("addr", &self.addr).field("channels", &self.channels.len()).finish()
    }
}

impl LiveServer {
    /// Binds `addr` (port 0: any free port, see [`local_addr`](Self::local_addr)), starts
    /// the SDK's server on a loopback port of its own, registers `channels` (in order: the
    /// index is [`log`](Self::log)'s `channel`) and accepts clients.
    pub fn start(addr: SocketAddr, channels: &[ChannelSpec], options: LiveOptions) -> Result<Self, LiveError> {
        let nice = options.nice;
        let runtime = tokio::runtime::Builder::new_multi_thread()
            .worker_threads(1)
            .thread_name("brswarm-live")
            .enable_io()
            .enable_time()
            .on_thread_start(move || lower_priority(nice))
            .build()
            .map_err(LiveError::Runtime)?;
        let listener =
            runtime.block_on(tokio::net::TcpListener::bind(addr)).map_err(|source| LiveError::Bind { addr, source })?;
        let local = listener.local_addr().map_err(|source| LiveError::Bind { addr, source })?;

        let context = Context::new();
        let raw = channels
            .iter()
            .map(|spec| {
                let schema = (!spec.schema_encoding.is_empty() || !spec.schema_name.is_empty()).then(|| {
                    Schema::new(spec.schema_name.clone(), spec.schema_encoding.clone(), spec.schema_data.clone())
                });
                context
                    .channel_builder(spec.topic.clone())
                    .message_encoding(spec.message_encoding.clone())
                    .schema(schema)
                    .metadata(spec.metadata.clone())
                    .build_raw()
                    .map_err(|e| LiveError::Channel { topic: spec.topic.clone(), reason: e.to_string() })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let counters = Arc::new(Counters::default());
        let server = WebSocketServer::new()
            .name(options.name.clone())
            .listener(Arc::new(SubscriptionCounter(counters.clone())))
            .bind("127.0.0.1", 0)
            .context(&context)
            .message_backlog_size(SDK_BACKLOG);
        let sdk = runtime.block_on(server.start()).map_err(|e| LiveError::Sdk(e.to_string()))?;
        let upstream = SocketAddr::from(([127, 0, 0, 1], sdk.port()));

        let config =
            Arc::new(RelayConfig { upstream, backlog: options.backlog, send_buffer_bytes: options.send_buffer_bytes });
        runtime.spawn(accept_loop(listener, config, counters.clone()));
        Ok(Self { runtime: Some(runtime), _context: context, channels: raw, sdk: Some(sdk), addr: local, counters })
    }

    /// The address clients connect to (with the port chosen when started with port 0).
    pub fn local_addr(&self) -> SocketAddr {
        self.addr
    }

    /// `ws://HOST:PORT`, what to type in Foxglove's "Open connection → Foxglove WebSocket".
    pub fn url(&self) -> String {
        format!("ws://{}", self.addr)
    }

    /// Number of channels (the valid `channel` indices of [`log`](Self::log)).
    pub fn channel_count(&self) -> usize {
        self.channels.len()
    }

    /// Sends `data` (already encoded in the channel's message encoding) with log time
    /// `log_time_ns` (ns since the Unix epoch) to every client subscribed to `channel`.
    /// Never waits; an unknown `channel` index is ignored.
    pub fn log(&self, channel: usize, log_time_ns: u64, data: &[u8]) {
        if let Some(c) = self.channels.get(channel) {
            Counters::add(&self.counters.logged, 1);
            c.log_with_meta(data, PartialMetadata::with_log_time(log_time_ns));
        }
    }

    /// Tells every client the data starts over (a new session: they clear what they
    /// show), e.g. when a replay loops.
    pub fn clear_session(&self) {
        if let Some(sdk) = &self.sdk {
            sdk.clear_session(None);
        }
    }

    /// The counters so far.
    pub fn stats(&self) -> LiveStats {
        self.counters.snapshot(self.addr)
    }

    /// Clients connected now.
    pub fn clients(&self) -> u64 {
        self.counters.clients_now.load(Ordering::Relaxed)
    }

    /// Channel subscriptions of the connected clients now (a client subscribed to three
    /// channels counts three).
    pub fn subscriptions(&self) -> u64 {
        self.counters.subscriptions.load(Ordering::Relaxed)
    }

    /// Closes every connection (clients get a close frame) and returns the final counters.
    pub fn stop(mut self) -> LiveStats {
        self.shutdown();
        self.stats()
    }

    fn shutdown(&mut self) {
        if let (Some(sdk), Some(runtime)) = (self.sdk.take(), self.runtime.as_ref()) {
            // the SDK's stop spawns on the runtime it runs on: enter it
            let _guard = runtime.enter();
            let handle = sdk.stop();
            runtime.block_on(async {
                let _ = tokio::time::timeout(STOP_GRACE, handle.wait()).await;
                // let the relay pass the close frames on
                tokio::time::sleep(Duration::from_millis(50)).await;
            });
        }
        if let Some(runtime) = self.runtime.take() {
            runtime.shutdown_timeout(STOP_GRACE);
        }
    }
}

impl Drop for LiveServer {
    fn drop(&mut self) {
        self.shutdown();
    }
}

/// Sets the calling thread's nice value (Linux: per thread); failing is harmless.
fn lower_priority(nice: i32) {
    if nice == 0 {
        return;
    }
    // SAFETY: gettid has no preconditions.
    let tid = unsafe { libc::gettid() };
    // SAFETY: PRIO_PROCESS with a thread id of this process sets that thread's nice value;
    // raising one's own nice value needs no privilege.
    unsafe { libc::setpriority(libc::PRIO_PROCESS, tid as libc::id_t, nice) };
}
