//! The recorder's command line.

use std::net::SocketAddr;
use std::path::PathBuf;

use brswarm_record::Compression;
use brswarm_service::ServiceArgs;

/// `brswarm-recorder --run-id ID --config FILE [--set K=V]... --output runs/<id>/run.mcap`
#[derive(Debug, Clone, PartialEq, Eq, clap::Parser)]
#[command(
    name = "brswarm-recorder",
    version,
    about = "Records every service of a brswarm run into one MCAP file (finalised on stop, SIGINT or SIGTERM)."
)]
pub struct RecorderArgs {
    /// Run id, config and overrides (as every service).
    #[command(flatten)]
    pub service: ServiceArgs,
    /// The MCAP file to write, e.g. `runs/<id>/run.mcap`; must not exist (missing folders
    /// are created).
    #[arg(long)]
    pub output: PathBuf,
    /// Chunk compression.
    #[arg(long, value_enum, default_value_t = CompressionArg::Zstd)]
    pub compression: CompressionArg,
    /// Uncompressed chunk size, KiB: a chunk is closed and flushed to disk when full.
    #[arg(long, default_value_t = 1024)]
    pub chunk_kib: u64,
    /// An open chunk is closed and flushed after this long even if not full, ms: the most a
    /// crash can lose.
    #[arg(long, default_value_t = 1000)]
    pub flush_interval_ms: u64,
    /// The core assignment to record (the launcher passes the pinning it applied); default:
    /// the one `launch.cores` asks for.
    #[arg(long)]
    pub core_assignment: Option<String>,
    /// The config file the run was launched with (recorded as `config_source`, e.g.
    /// `configs/swap6.toml`; `--config` is the run folder's effective copy).
    #[arg(long)]
    pub config_source: Option<String>,
    /// Serve the Foxglove view live over the Foxglove WebSocket protocol on this address
    /// (e.g. `127.0.0.1:8765`, port 0: any free port); `brswarm launch` passes
    /// `launch.live`. Default: no live view. A port that cannot be bound is a warning, not
    /// an error: the recording goes on.
    #[arg(long, value_name = "HOST:PORT")]
    pub live: Option<SocketAddr>,
    /// Data messages a live client may have waiting before the oldest are dropped for it
    /// (counted as `live.dropped` in the stats).
    #[arg(long, default_value_t = 256, value_name = "N")]
    pub live_backlog: usize,
}

impl RecorderArgs {
    /// Arguments for run `run_id` with `config`, writing `output`, everything else default.
    pub fn new(run_id: &str, config: impl Into<PathBuf>, output: impl Into<PathBuf>) -> Self {
        Self {
            service: ServiceArgs { run_id: run_id.to_owned(), config: config.into(), set: Vec::new() },
            output: output.into(),
            compression: CompressionArg::Zstd,
            chunk_kib: 1024,
            flush_interval_ms: 1000,
            core_assignment: None,
            config_source: None,
            live: None,
            live_backlog: 256,
        }
    }
}

/// `--compression`: how chunks are compressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum CompressionArg {
    /// zstd (default): measured as fast as lz4 end to end (the receive path is the limit)
    /// with files 1.3× (Jacobi) to 2.7× (Gauss-Seidel) smaller.
    Zstd,
    /// lz4.
    Lz4,
    /// Uncompressed chunks.
    None,
}

impl CompressionArg {
    /// The codec, `None` for uncompressed.
    pub fn codec(self) -> Option<Compression> {
        match self {
            CompressionArg::Zstd => Some(Compression::Zstd),
            CompressionArg::Lz4 => Some(Compression::Lz4),
            CompressionArg::None => None,
        }
    }
}
