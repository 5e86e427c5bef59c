//! Errors of the recorder service.

use std::path::PathBuf;

/// Why the recorder could not record (every variant names what it was doing).
#[derive(Debug, thiserror::Error)]
pub enum RecorderError {
    /// Starting the service scaffolding (config, bus, heartbeat) or its heartbeat failed.
    #[error("recorder: {0}")]
    Service(#[from] brswarm_service::ServiceError),
    /// Subscribing or receiving failed.
    #[error("recorder: {0}")]
    Bus(#[from] brswarm_msgs::BusError),
    /// Writing the MCAP file failed.
    #[error("recorder: {0}")]
    Record(#[from] brswarm_record::RecordError),
    /// The run config could not be turned into metadata.
    #[error("recorder: run config as metadata: {0}")]
    Config(#[from] brswarm_config::ConfigError),
    /// The folder of the output could not be created.
    #[error("recorder: creating the folder {path}: {source}")]
    CreateDir {
        /// The folder.
        path: PathBuf,
        /// The OS error.
        source: std::io::Error,
    },
    /// The WaitSet failed while sleeping.
    #[error("recorder: waiting for samples: {0:?}")]
    Wait(iceoryx2::waitset::WaitSetRunError),
    /// A sample could not be postcard-encoded.
    #[error("recorder: postcard-encoding a sample of {topic}: {source}")]
    Encode {
        /// The service.
        topic: &'static str,
        /// The postcard error.
        source: postcard::Error,
    },
    /// The writer thread could not be started.
    #[error("recorder: starting the writer thread: {0}")]
    Spawn(std::io::Error),
    /// The writer thread stopped taking messages (it failed; its error follows on finish).
    #[error("recorder: the writer thread stopped (disk full or I/O error?)")]
    WriterGone,
    /// The writer thread panicked.
    #[error("recorder: the writer thread panicked")]
    WriterPanicked,
}

impl From<brswarm_scene::RunRecordingError> for RecorderError {
    fn from(e: brswarm_scene::RunRecordingError) -> Self {
        match e {
            brswarm_scene::RunRecordingError::Config(e) => Self::Config(e),
            brswarm_scene::RunRecordingError::Record(e) => Self::Record(e),
        }
    }
}
