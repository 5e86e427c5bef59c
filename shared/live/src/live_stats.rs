//! [`LiveStats`]: what the live server did — clients, messages logged, sent and dropped.

use std::collections::BTreeMap;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicU64, Ordering};

/// The counters the server's threads share.
#[derive(Debug, Default)]
pub(crate) struct Counters {
    pub(crate) logged: AtomicU64,
    pub(crate) clients_total: AtomicU64,
    pub(crate) clients_now: AtomicU64,
    pub(crate) sent: AtomicU64,
    pub(crate) dropped: AtomicU64,
    pub(crate) cut_slow: AtomicU64,
    pub(crate) subscriptions: AtomicU64,
}

/// Counts the clients' subscriptions (the SDK tells its listener of each).
pub(crate) struct SubscriptionCounter(pub(crate) std::sync::Arc<Counters>);

impl foxglove::websocket::ServerListener for SubscriptionCounter {
    fn on_subscribe(&self, _client: foxglove::websocket::Client, _channel: foxglove::websocket::ChannelView) {
        self.0.subscriptions.fetch_add(1, Ordering::Relaxed);
    }

    fn on_unsubscribe(&self, _client: foxglove::websocket::Client, _channel: foxglove::websocket::ChannelView) {
        // never below 0, whatever order the SDK reports in
        let _ = self.0.subscriptions.fetch_update(Ordering::Relaxed, Ordering::Relaxed, |n| Some(n.saturating_sub(1)));
    }
}

impl Counters {
    pub(crate) fn add(counter: &AtomicU64, n: u64) {
        counter.fetch_add(n, Ordering::Relaxed);
    }

    pub(crate) fn snapshot(&self, addr: SocketAddr) -> LiveStats {
        let get = |c: &AtomicU64| c.load(Ordering::Relaxed);
        LiveStats {
            addr,
            logged: get(&self.logged),
            clients_total: get(&self.clients_total),
            clients_now: get(&self.clients_now),
            sent: get(&self.sent),
            dropped: get(&self.dropped),
            cut_slow: get(&self.cut_slow),
        }
    }
}

/// A snapshot of the live server's counters.
///
/// # Example
/// ```
/// let stats = brswarm_live::LiveStats { dropped: 12, ..brswarm_live::LiveStats::new("127.0.0.1:8765".parse().unwrap()) };
/// let mut extra = std::collections::BTreeMap::new();
/// stats.write_into(&mut extra);
/// assert_eq!(extra["live.dropped"], "12");
/// assert_eq!(extra["live.addr"], "ws://127.0.0.1:8765");
/// ```
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct LiveStats {
    /// The address clients connect to.
    pub addr: SocketAddr,
    /// Messages handed to the server ([`LiveServer::log`](crate::LiveServer::log)), whether
    /// or not anyone subscribed.
    pub logged: u64,
    /// Clients that connected since the start.
    pub clients_total: u64,
    /// Clients connected now.
    pub clients_now: u64,
    /// Data messages written to clients (one per subscribing client and message).
    pub sent: u64,
    /// Data messages dropped for clients that fell behind (each client keeps at most its
    /// backlog; the oldest go first).
    pub dropped: u64,
    /// Clients disconnected because they left too many control messages unread.
    pub cut_slow: u64,
}

impl LiveStats {
    /// All counters zero, serving `addr`.
    pub fn new(addr: SocketAddr) -> Self {
        Self { addr, logged: 0, clients_total: 0, clients_now: 0, sent: 0, dropped: 0, cut_slow: 0 }
    }

    /// The `ws://` URL clients connect to.
    pub fn url(&self) -> String {
        format!("ws://{}", self.addr)
    }

    /// Writes the counters as `live.*` keys (the recorder's stats record): `live.addr`,
    /// `live.logged`, `live.clients`, `live.sent`, `live.dropped`, `live.cut_slow`.
    pub fn write_into(&self, extra: &mut BTreeMap<String, String>) {
        extra.insert("live.addr".into(), self.url());
        extra.insert("live.logged".into(), self.logged.to_string());
        extra.insert("live.clients".into(), self.clients_total.to_string());
        extra.insert("live.sent".into(), self.sent.to_string());
        extra.insert("live.dropped".into(), self.dropped.to_string());
        extra.insert("live.cut_slow".into(), self.cut_slow.to_string());
    }
}
