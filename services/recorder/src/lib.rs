//! # brswarm-recorder
//!
//! The recorder service (`docs/architecture.md`, "Processes and topics"; `docs/recording.md`): subscribes to every service of a run
//! ([`TopicId::ALL`](brswarm_msgs::TopicId::ALL)), sleeps in one WaitSet over all of them (no
//! polling), and writes each sample — postcard-encoded, with its postcard-schema embedded —
//! into `runs/<id>/run.mcap` through [`brswarm_record::McapRecorder`] on a writer thread.
//!
//! ```text
//! brswarm-recorder --run-id ID --config FILE [--set K=V]... --output runs/<id>/run.mcap
//!                  [--compression zstd|lz4|none] [--chunk-kib 1024] [--flush-interval-ms 1000]
//!                  [--core-assignment TEXT] [--live HOST:PORT] [--live-backlog 256]
//! ```
//!
//! - **Channels**: one per service, topic = service name, message encoding `postcard`,
//!   schema `brswarm::<Payload>` with encoding `postcard-schema`; channel metadata
//!   `expected_rate_hz`, `publisher`, `loss_detection` ([`brswarm_scene::channel_spec`]). The table with rates
//!   is in `docs/recording.md`.
//! - **Times**: log time = receive time ([`ReceiveClock`], non-decreasing across channels, so
//!   the file is in log-time order), publish time = the header's `wall_ns`.
//! - **Never blocks a publisher**: it only reads, and drains every subscriber on every
//!   wake-up; iceoryx2 buffers 64 samples per subscriber with safe overflow. Losses are
//!   counted from the payloads' counters ([`LossTracker`], [`Recorded`]) and full buffers,
//!   and written into the stats record (`dropped.<topic>`, `buffer_full.<topic>`).
//! - **Stops** on a `control` stop command (after draining what is pending) or on
//!   SIGINT/SIGTERM: writes the stats and the summary and exits 0. A SIGKILL leaves every
//!   closed chunk on disk ([`brswarm_record::recover`]).
//! - **Foxglove view**: next to the raw channels, the channels of [`brswarm_scene`] (3D
//!   scene, `/tf`, `/diagnostics`), derived on the writer thread ([`brswarm_scene::RunRecording`]); the
//!   config is attached as `config.toml`.
//! - **Live view** (`--live HOST:PORT`, `brswarm launch` passes `launch.live`): the same
//!   Foxglove messages, as the writer thread writes them, served over the Foxglove WebSocket
//!   protocol ([`brswarm_live::LiveServer`]); a client that falls behind loses its oldest
//!   messages, counted in the stats (`live.dropped`); the recording never waits for a client.
//! - **Heartbeat** kind `Recorder`: `header.cycle` = messages written, `errors` = samples
//!   known lost, message [`READY_MESSAGE`]` + counts` once subscribed.
//!
//! # Example
//! ```no_run
//! let args = brswarm_recorder::RecorderArgs::new("run-42", "runs/run-42/config.toml", "runs/run-42/run.mcap");
//! let outcome = brswarm_recorder::run(&args)?; // until control stop / ctrl-c
//! println!("{} messages, {} lost", outcome.stats.messages_total(), outcome.stats.dropped_total());
//! # Ok::<(), brswarm_recorder::RecorderError>(())
//! ```

#![warn(missing_docs)]

mod args;
mod error;
mod live_view;
mod loss_tracker;
mod progress;
mod receive_clock;
mod recorded;
mod recorder_service;
mod topic_tap;
mod writer_thread;

pub use args::{CompressionArg, RecorderArgs};
pub use error::RecorderError;
pub use loss_tracker::{LossTracker, Probe};
pub use progress::RecorderProgress;
pub use receive_clock::ReceiveClock;
pub use recorded::Recorded;
pub use recorder_service::{READY_MESSAGE, RecorderOutcome, StopCause, run, run_with_progress};
