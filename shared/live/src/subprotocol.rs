//! The WebSocket subprotocol a client and the relay agree on, and the one the relay then asks
//! the foxglove SDK's server for.

/// `foxglove.sdk.v1.1`: advertisements reference a connection-scoped schema table.
pub const SDK_V1_1: &str = "foxglove.sdk.v1.1";
/// `foxglove.sdk.v1`: advertisements carry their schemas inline.
pub const SDK_V1: &str = "foxglove.sdk.v1";
/// `foxglove.websocket.v1`: the protocol's first name (npm `@foxglove/ws-protocol`,
/// older Foxglove and Lichtblick versions). Foxglove states that `foxglove.sdk.v1` is the
/// same protocol under a new name; the SDK 0.30 server negotiates only the `sdk` names, so
/// the relay accepts this one and speaks `foxglove.sdk.v1` upstream.
pub const WEBSOCKET_V1: &str = "foxglove.websocket.v1";

/// Every subprotocol a client may offer, most preferred first.
pub const SUPPORTED: [&str; 3] = [SDK_V1_1, SDK_V1, WEBSOCKET_V1];

/// The agreed subprotocol: `client` is answered to the client, `upstream` asked of the SDK.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Subprotocol {
    /// The name the client offered and gets back.
    pub client: &'static str,
    /// The name spoken to the foxglove SDK's server.
    pub upstream: &'static str,
}

/// The most preferred of [`SUPPORTED`] among `offered` (exact names, whatever the order the
/// client lists them in, as the SDK chooses), or `None`.
///
/// ```
/// use brswarm_live::select_subprotocol;
/// let s = select_subprotocol(["foxglove.sdk.v1", "foxglove.sdk.v1.1"]).unwrap();
/// assert_eq!((s.client, s.upstream), ("foxglove.sdk.v1.1", "foxglove.sdk.v1.1"));
/// let s = select_subprotocol(["foxglove.websocket.v1"]).unwrap();
/// assert_eq!((s.client, s.upstream), ("foxglove.websocket.v1", "foxglove.sdk.v1"));
/// assert_eq!(select_subprotocol(["foxglove.sdk.v2", "chat"]), None);
/// ```
pub fn select_subprotocol<'a>(offered: impl IntoIterator<Item = &'a str>) -> Option<Subprotocol> {
    let offered: Vec<&str> = offered.into_iter().map(str::trim).collect();
    SUPPORTED
        .into_iter()
        .find(|name| offered.contains(name))
        .map(|client| Subprotocol { client, upstream: if client == WEBSOCKET_V1 { SDK_V1 } else { client } })
}
