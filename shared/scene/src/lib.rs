//! # brswarm-scene
//!
//! The Foxglove view of a run (`docs/recording.md`): channels in **Foxglove's own schemas**, derived
//! from the raw payloads, written next to the raw postcard channels by the recorder service
//! and by `brswarm sim --mcap`, so a run opens in Foxglove with a 3D view and plots.
//!
//! | topic | schema (encoding) | from | rate |
//! |---|---|---|---|
//! | [`WORLD_TOPIC`] `/scene/world` | `foxglove.SceneUpdate` (protobuf) | config | once, then 1 Hz |
//! | [`DRONES_TOPIC`] `/scene/drones` | `foxglove.SceneUpdate` (protobuf) | config | once, then 1 Hz |
//! | [`TF_TOPIC`] `/tf` | `foxglove.FrameTransforms` (protobuf) | `mocap/state` | mocap rate (100 Hz) |
//! | [`PLAN_TOPIC`] `/scene/plan` | `foxglove.SceneUpdate` (protobuf) | `plan` | cycle rate (10 Hz) |
//! | [`IBR_TOPIC`] `/scene/ibr` | `foxglove.SceneUpdate` (protobuf) | `ibr/strategy` + `plan` | cycle rate |
//! | [`DIAGNOSTICS_TOPIC`] `/diagnostics` | `brswarm.Diagnostics` (JSON, JSON Schema) | `plan` + `ibr/strategy` | cycle rate |
//! | [`SAFETY_TOPIC`] `/safety` | `brswarm.Safety` (JSON, JSON Schema) | `bridge/safety` | per report (on a change, 5 Hz) |
//!
//! - Frames: `world` (metres, z up), one child frame per drone named after it (`cf1`, ...),
//!   moved by `/tf`. Drones are cubes of the collision size
//!   ([`Scenario::agent_size_m`](brswarm_game::Scenario::agent_size_m)) locked to their frame.
//! - `/scene/world`: the workspace bounds (line list of the box edges), obstacles
//!   (translucent cubes), goals (spheres).
//! - `/scene/plan`: every agent's committed trajectory of the cycle (line strip from its
//!   snapshot position), replaced each cycle.
//! - `/scene/ibr`: the predicted trajectory of every agent in every IBR iteration of the
//!   cycle (thin, fading from early to late iterations), replaced each cycle.
//! - `/diagnostics`: [`Diagnostics`]: cycle time and budget, IBR iterations and whether they
//!   converged, deadline misses, min separation, ESS and KL bits (min / mean / per agent).
//! - `/safety`: [`Safety`]: every drone's safety state, reason of its last transition,
//!   whether it changed in this report and whether it is down.
//!
//! The same messages can go to a second place as they are written ([`ViewSink`], e.g. the
//! recorder's live Foxglove server), so a live view and the file are identical.
//!
//! # Example
//! ```
//! use brswarm_game::{Game, GameParams, Scenario};
//! use brswarm_scene::{RunView, SceneTopic};
//! let game = Game::new(Scenario::swap(2, 2.0, 0.5, 0.1, 100), GameParams::default()).unwrap();
//! let mut view = RunView::new(&game, 90.0);
//! let start = view.start(1_000);
//! assert!(start.iter().any(|m| m.topic == SceneTopic::World));
//! let specs = brswarm_scene::channel_specs();
//! assert_eq!(specs.len(), SceneTopic::ALL.len());
//! ```

#![warn(missing_docs)]

mod color;
mod diagnostics;
mod encode;
mod geometry;
mod raw_channels;
mod run_recording;
mod safety;
mod topics;
mod view;
mod view_sink;

pub use diagnostics::{AgentDiagnostics, Diagnostics, diagnostics_schema};
pub use raw_channels::{channel_spec, expected_rate_hz};
pub use run_recording::{CONFIG_ATTACHMENT, RunRecording, RunRecordingError};
pub use safety::{AgentSafety, Safety, safety_schema};
pub use topics::{
    DIAGNOSTICS_TOPIC, DRONES_TOPIC, IBR_TOPIC, PLAN_TOPIC, SAFETY_TOPIC, SceneTopic, TF_TOPIC, WORLD_FRAME,
    WORLD_TOPIC, channel_specs,
};
pub use view::{RunView, ViewMessage};
pub use view_sink::ViewSink;
