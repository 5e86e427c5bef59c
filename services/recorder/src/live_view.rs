//! The recorder's live Foxglove view: the view channels the file gets, served over the
//! Foxglove WebSocket protocol while the run goes on (`--live HOST:PORT`).

use std::net::SocketAddr;
use std::sync::Arc;

use brswarm_live::{LiveOptions, LiveServer};
use brswarm_scene::{SceneTopic, ViewSink};

use crate::writer_thread::WRITER_NICE;

/// Starts the live server on `addr` with the Foxglove view's channels
/// ([`brswarm_scene::channel_specs`], the specs the file's channels are made from).
///
/// A live view that cannot start (the port is taken, ...) never stops a recording: it says
/// why on stderr and the run goes on without it (`None`).
pub(crate) fn start_live(addr: SocketAddr, backlog: usize) -> Option<Arc<LiveServer>> {
    let options = LiveOptions { backlog, nice: WRITER_NICE, ..LiveOptions::default() };
    match LiveServer::start(addr, &brswarm_scene::channel_specs(), options) {
        Ok(live) => {
            eprintln!(
                "brswarm-recorder: live Foxglove view on {} (Foxglove: Open connection → Foxglove WebSocket → {})",
                live.url(),
                live.url()
            );
            Some(Arc::new(live))
        }
        Err(e) => {
            eprintln!("brswarm-recorder: warning: no live view: {e}; recording goes on");
            None
        }
    }
}

/// The [`ViewSink`] that logs every view message on the live server's channel of the same
/// index (both are in [`SceneTopic::ALL`] order).
pub(crate) struct LiveSink(pub(crate) Arc<LiveServer>);

impl ViewSink for LiveSink {
    fn view_message(&mut self, topic: SceneTopic, log_time_ns: u64, data: &[u8]) {
        self.0.log(topic.index(), log_time_ns, data);
    }
}
