//! The relay between the clients and the foxglove SDK's server: one upstream connection per
//! client, read as fast as the SDK writes, and an [`Outbox`] per client that drops (and
//! counts) the oldest data messages when the client reads slower than the run produces.
//!
//! Why a relay: the SDK's server already keeps a bounded queue per client and drops the
//! oldest messages of a slow one, but it does not report how many (foxglove 0.30:
//! `ConnectedClient::log` discards the count `send_lossy` returns). The SDK's upstream
//! queues are drained by this relay at loopback speed, so they never fill; the losses all
//! happen in the [`Outbox`], where they are counted (`docs/recording.md`, "Live view").

use std::net::SocketAddr;
use std::sync::atomic::Ordering;
use std::sync::{Arc, Mutex, PoisonError};

use futures_util::{SinkExt, StreamExt};
use tokio::net::{TcpListener, TcpStream};
use tokio::sync::Notify;
use tokio_tungstenite::tungstenite::client::IntoClientRequest;
use tokio_tungstenite::tungstenite::handshake::server::{ErrorResponse, Request, Response};
use tokio_tungstenite::tungstenite::http::{HeaderValue, StatusCode, header::SEC_WEBSOCKET_PROTOCOL};
use tokio_tungstenite::tungstenite::{self, Message};

use crate::live_stats::Counters;
use crate::{Outbox, Subprotocol, select_subprotocol, subprotocol};

/// The first byte of a binary `MessageData` frame (Foxglove WebSocket protocol): the only
/// messages a slow client may miss.
const MESSAGE_DATA_OPCODE: u8 = 0x01;

/// What every client connection needs.
#[derive(Debug, Clone)]
pub(crate) struct RelayConfig {
    /// The SDK's server (loopback, ephemeral port).
    pub(crate) upstream: SocketAddr,
    /// Data messages one client may have waiting.
    pub(crate) backlog: usize,
    /// The kernel send buffer of each client socket, bytes (0: the system's default).
    pub(crate) send_buffer_bytes: usize,
}

/// Why a client connection ended other than by a close.
#[derive(Debug, thiserror::Error)]
enum RelayError {
    #[error("{0}")]
    WebSocket(#[from] tungstenite::Error),
    #[error("it left more than {} control messages unread: disconnected as too slow", crate::CONTROL_LIMIT)]
    TooSlow,
}

/// Accepts clients on `listener` until the runtime stops, one task each.
pub(crate) async fn accept_loop(listener: TcpListener, config: Arc<RelayConfig>, counters: Arc<Counters>) {
    loop {
        match listener.accept().await {
            Ok((stream, peer)) => {
                tokio::spawn(serve_client(stream, peer, config.clone(), counters.clone()));
            }
            Err(e) => {
                // e.g. out of file descriptors: wait a little rather than spin
                eprintln!("live: accepting a client failed: {e}");
                tokio::time::sleep(std::time::Duration::from_millis(100)).await;
            }
        }
    }
}

/// One client from connection to close, counted in `counters`.
async fn serve_client(stream: TcpStream, peer: SocketAddr, config: Arc<RelayConfig>, counters: Arc<Counters>) {
    Counters::add(&counters.clients_total, 1);
    counters.clients_now.fetch_add(1, Ordering::Relaxed);
    let outbox = Arc::new(Mutex::new(Outbox::new(config.backlog)));
    let result = relay(stream, &config, &counters, &outbox).await;
    counters.clients_now.fetch_sub(1, Ordering::Relaxed);
    let dropped = outbox.lock().unwrap_or_else(PoisonError::into_inner).dropped();
    match result {
        Ok(Some(protocol)) => {
            eprintln!("live: client {peer} ({}) left; {dropped} messages dropped for it", protocol.client)
        }
        Ok(None) => eprintln!("live: client {peer} refused: it offered none of {:?}", subprotocol::SUPPORTED),
        Err(RelayError::TooSlow) => {
            Counters::add(&counters.cut_slow, 1);
            eprintln!("live: client {peer} {}; {dropped} messages dropped for it", RelayError::TooSlow);
        }
        Err(e) => eprintln!("live: client {peer} lost: {e}; {dropped} messages dropped for it"),
    }
}

/// The WebSocket handshake with the client, the upstream connection, then the three pumps
/// until either side closes. `Ok(None)`: the client offered no subprotocol we speak.
async fn relay(
    stream: TcpStream,
    config: &RelayConfig,
    counters: &Counters,
    outbox: &Mutex<Outbox<Message>>,
) -> Result<Option<Subprotocol>, RelayError> {
    let _ = stream.set_nodelay(true);
    if config.send_buffer_bytes > 0 {
        let _ = socket2::SockRef::from(&stream).set_send_buffer_size(config.send_buffer_bytes);
    }
    let mut chosen = None;
    let accepted = tokio_tungstenite::accept_hdr_async(stream, |req: &Request, mut res: Response| {
        let offered = req
            .headers()
            .get_all(SEC_WEBSOCKET_PROTOCOL)
            .iter()
            .flat_map(|h| h.to_str().unwrap_or_default().split(','))
            .map(str::to_owned)
            .collect::<Vec<_>>();
        match select_subprotocol(offered.iter().map(String::as_str)) {
            Some(s) => {
                res.headers_mut().insert(SEC_WEBSOCKET_PROTOCOL, HeaderValue::from_static(s.client));
                chosen = Some(s);
                Ok(res)
            }
            None => Err(refusal()),
        }
    })
    .await;
    let client = match (accepted, chosen) {
        (Ok(ws), Some(_)) => ws,
        (Err(_), None) => return Ok(None),
        (Err(e), Some(_)) => return Err(e.into()),
        (Ok(_), None) => return Ok(None),
    };
    let protocol = chosen.expect("the handshake succeeded with a subprotocol");
    let mut request = format!("ws://{}/", config.upstream).into_client_request()?;
    request.headers_mut().insert(SEC_WEBSOCKET_PROTOCOL, HeaderValue::from_static(protocol.upstream));
    let (upstream, _) = tokio_tungstenite::connect_async(request).await?;

    let (mut client_tx, mut client_rx) = client.split();
    let (mut up_tx, mut up_rx) = upstream.split();
    let wake = Notify::new();
    let push = |m: Message| -> Result<(), RelayError> {
        let mut q = outbox.lock().unwrap_or_else(PoisonError::into_inner);
        let result = match &m {
            Message::Binary(b) if b.first() == Some(&MESSAGE_DATA_OPCODE) => {
                Counters::add(&counters.dropped, q.push_data(m));
                Ok(())
            }
            _ => q.push_control(m).map_err(|_| RelayError::TooSlow),
        };
        wake.notify_one();
        result
    };

    // client → SDK: subscriptions and the like, forwarded as they come
    let to_upstream = async {
        while let Some(m) = client_rx.next().await {
            match m? {
                Message::Close(frame) => {
                    let _ = up_tx.send(Message::Close(frame)).await;
                    break;
                }
                Message::Ping(_) | Message::Pong(_) | Message::Frame(_) => {}
                m => up_tx.send(m).await?,
            }
        }
        Ok::<(), RelayError>(())
    };
    // SDK → outbox: never waits for the client
    let from_upstream = async {
        while let Some(m) = up_rx.next().await {
            match m? {
                Message::Close(frame) => {
                    push(Message::Close(frame))?;
                    return Ok(());
                }
                Message::Ping(_) | Message::Pong(_) | Message::Frame(_) => {}
                m => push(m)?,
            }
        }
        push(Message::Close(None))
    };
    // outbox → client, at the client's pace
    let to_client = async {
        loop {
            let next = outbox.lock().unwrap_or_else(PoisonError::into_inner).pop();
            match next {
                Some(m) => {
                    let (close, data) = (matches!(m, Message::Close(_)), is_data(&m));
                    client_tx.send(m).await?;
                    if data {
                        Counters::add(&counters.sent, 1);
                    }
                    if close {
                        return Ok::<(), RelayError>(());
                    }
                }
                None => wake.notified().await,
            }
        }
    };
    tokio::select! {
        r = to_upstream => r?,
        r = async { tokio::try_join!(from_upstream, to_client) } => { r?; }
    }
    Ok(Some(protocol))
}

fn is_data(m: &Message) -> bool {
    matches!(m, Message::Binary(b) if b.first() == Some(&MESSAGE_DATA_OPCODE))
}

/// `400 Bad Request` naming the subprotocols we speak.
fn refusal() -> ErrorResponse {
    let mut res = ErrorResponse::new(Some(format!(
        "expected a sec-websocket-protocol header with one of: {}",
        subprotocol::SUPPORTED.join(", ")
    )));
    *res.status_mut() = StatusCode::BAD_REQUEST;
    res
}
