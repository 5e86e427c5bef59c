//! # brswarm-live
//!
//! The live Foxglove view of a run (`docs/recording.md`, "Live view"): the foxglove SDK's
//! WebSocket server ([`foxglove::WebSocketServer`], protocol `foxglove.sdk.v1`) on a private
//! context whose channels are given as [`ChannelSpec`](brswarm_record::ChannelSpec)s — the
//! specs the MCAP file's channels are made from, so what Foxglove shows live and what it
//! shows from the file have the same topics and schemas by construction. Used by the
//! recorder (the run, live) and by `brswarm replay` (a recorded file).
//!
//! In Foxglove: *Open connection → Foxglove WebSocket → `ws://127.0.0.1:8765`*.
//!
//! - **Never slows the producer**: [`LiveServer::log`] copies the message into the queues
//!   of the subscribed clients and returns; the network is served by one runtime thread.
//! - **Slow clients lose, and it is counted**: clients connect through a relay that keeps
//!   an [`Outbox`] per client with at most [`LiveOptions::backlog`] data messages; a client
//!   that reads slower than the run produces loses the oldest, counted in
//!   [`LiveStats::dropped`] (the SDK drops silently, hence the relay: see `relay.rs`).
//!   Control messages (advertisements, statuses) are never dropped; a client that leaves
//!   [`CONTROL_LIMIT`] of them unread is disconnected.
//! - **Subprotocols**: `foxglove.sdk.v1.1`, `foxglove.sdk.v1` and the protocol's first name
//!   `foxglove.websocket.v1` (spoken to the SDK as `foxglove.sdk.v1`, the same protocol).
//!
//! # Example
//! ```no_run
//! use brswarm_live::{LiveOptions, LiveServer};
//! let specs = brswarm_record::ChannelSpec::foreign("/hello", "", "", b"", "json");
//! let live = LiveServer::start("127.0.0.1:0".parse().unwrap(), &[specs], LiveOptions::default())?;
//! live.log(0, 0, br#"{"hello": "world"}"#);
//! # Ok::<(), brswarm_live::LiveError>(())
//! ```

#![warn(missing_docs)]

mod error;
mod live_server;
mod live_stats;
mod outbox;
mod relay;
mod subprotocol;

pub use error::LiveError;
pub use live_server::{LiveOptions, LiveServer};
pub use live_stats::LiveStats;
pub use outbox::{CONTROL_LIMIT, ControlOverflow, Outbox};
pub use subprotocol::{SDK_V1, SDK_V1_1, SUPPORTED, Subprotocol, WEBSOCKET_V1, select_subprotocol};
