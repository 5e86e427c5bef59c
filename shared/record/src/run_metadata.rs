//! What a recording says about its run: config, run id, seed, revision, host, cores.

use std::collections::BTreeMap;
use std::process::{Command, Stdio};

use crate::RecordError;

/// Metadata record name of the run description ([`RunMetadata`] minus the config).
pub const RUN_METADATA: &str = "brswarm.run";
/// Metadata record name of the run config; key `toml` holds the effective config as TOML.
pub const CONFIG_METADATA: &str = "brswarm.config";

/// The run a recording belongs to, written as two metadata records at the start of the file:
/// [`RUN_METADATA`] (`run_id`, `seed`, `git_revision`, `host`, `core_assignment`,
/// `started_wall_ns`, `version.<crate>` and any `extra` keys) and [`CONFIG_METADATA`]
/// (`toml`: the effective run config).
///
/// # Example
/// ```
/// use brswarm_record::RunMetadata;
/// let mut m = RunMetadata::new("run-42", 7, "[game]\nbeta = 0.1\n");
/// m.core_assignment = "planner-0=0,planner-1=1".into();
/// assert_eq!(m.versions["brswarm-record"], env!("CARGO_PKG_VERSION"));
/// assert!(!m.git_revision.is_empty()); // a commit hash, or "unknown" outside a git checkout
/// let records = m.to_records();
/// assert_eq!(RunMetadata::from_records(&records[0].metadata, &records[1].metadata).unwrap(), m);
/// ```
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct RunMetadata {
    /// The run id (`--run-id`).
    pub run_id: String,
    /// The run seed (`game.seed`).
    pub seed: u64,
    /// The effective run config, TOML text.
    pub config_toml: String,
    /// `git rev-parse HEAD` of the working directory, or `"unknown"` ([`git_revision`]).
    pub git_revision: String,
    /// The host name, or `"unknown"` ([`host_name`]).
    pub host: String,
    /// Which process runs on which core, e.g. `"planner-0=0,planner-1=1"`; free text, empty
    /// when not known.
    pub core_assignment: String,
    /// When recording started, ns since the Unix epoch (0 = not known).
    pub started_wall_ns: u64,
    /// Software versions by crate name (`brswarm-record` is always present).
    pub versions: BTreeMap<String, String>,
    /// Anything else worth keeping (written as-is into [`RUN_METADATA`]).
    pub extra: BTreeMap<String, String>,
}

impl RunMetadata {
    /// Metadata of run `run_id` with `seed` and `config_toml`; revision, host and this crate's
    /// version are filled in, the rest is empty.
    pub fn new(run_id: &str, seed: u64, config_toml: &str) -> Self {
        let mut versions = BTreeMap::new();
        versions.insert("brswarm-record".to_owned(), env!("CARGO_PKG_VERSION").to_owned());
        versions.insert("mcap".to_owned(), crate::MCAP_CRATE_VERSION.to_owned());
        Self {
            run_id: run_id.to_owned(),
            seed,
            config_toml: config_toml.to_owned(),
            git_revision: git_revision(),
            host: host_name(),
            core_assignment: String::new(),
            started_wall_ns: 0,
            versions,
            extra: BTreeMap::new(),
        }
    }

    /// The two metadata records ([`RUN_METADATA`], [`CONFIG_METADATA`]), in that order.
    pub fn to_records(&self) -> [mcap::records::Metadata; 2] {
        let mut run = self.extra.clone();
        run.insert("run_id".into(), self.run_id.clone());
        run.insert("seed".into(), self.seed.to_string());
        run.insert("git_revision".into(), self.git_revision.clone());
        run.insert("host".into(), self.host.clone());
        run.insert("core_assignment".into(), self.core_assignment.clone());
        run.insert("started_wall_ns".into(), self.started_wall_ns.to_string());
        for (name, version) in &self.versions {
            run.insert(format!("version.{name}"), version.clone());
        }
        let mut config = BTreeMap::new();
        config.insert("toml".into(), self.config_toml.clone());
        [
            mcap::records::Metadata { name: RUN_METADATA.into(), metadata: run },
            mcap::records::Metadata { name: CONFIG_METADATA.into(), metadata: config },
        ]
    }

    /// Parses the two records written by [`to_records`](Self::to_records).
    pub fn from_records(
        run: &BTreeMap<String, String>,
        config: &BTreeMap<String, String>,
    ) -> Result<Self, RecordError> {
        let get = |key: &str| {
            run.get(key).cloned().ok_or_else(|| RecordError::Metadata {
                name: RUN_METADATA.into(),
                key: key.into(),
                reason: "missing".into(),
            })
        };
        let number = |key: &str| -> Result<u64, RecordError> {
            get(key)?.parse().map_err(|e| RecordError::Metadata {
                name: RUN_METADATA.into(),
                key: key.into(),
                reason: format!("not an unsigned integer: {e}"),
            })
        };
        const KNOWN: [&str; 6] = ["run_id", "seed", "git_revision", "host", "core_assignment", "started_wall_ns"];
        let mut versions = BTreeMap::new();
        let mut extra = BTreeMap::new();
        for (k, v) in run {
            if let Some(name) = k.strip_prefix("version.") {
                versions.insert(name.to_owned(), v.clone());
            } else if !KNOWN.contains(&k.as_str()) {
                extra.insert(k.clone(), v.clone());
            }
        }
        Ok(Self {
            run_id: get("run_id")?,
            seed: number("seed")?,
            config_toml: config.get("toml").cloned().ok_or_else(|| RecordError::Metadata {
                name: CONFIG_METADATA.into(),
                key: "toml".into(),
                reason: "missing".into(),
            })?,
            git_revision: get("git_revision")?,
            host: get("host")?,
            core_assignment: get("core_assignment")?,
            started_wall_ns: number("started_wall_ns")?,
            versions,
            extra,
        })
    }
}

/// The commit of the working directory's git checkout: `$BRSWARM_GIT_REVISION` if set (the
/// launcher may pass it down), else `git rev-parse HEAD` (with `-dirty` appended when
/// `git status --porcelain` lists changes), else `"unknown"` (no git, not a checkout).
pub fn git_revision() -> String {
    if let Ok(rev) = std::env::var("BRSWARM_GIT_REVISION")
        && !rev.trim().is_empty()
    {
        return rev.trim().to_owned();
    }
    let run = |args: &[&str]| -> Option<String> {
        let out = Command::new("git").args(args).stdin(Stdio::null()).stderr(Stdio::null()).output().ok()?;
        out.status.success().then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
    };
    match run(&["rev-parse", "HEAD"]) {
        Some(rev) if !rev.is_empty() => {
            let dirty = run(&["status", "--porcelain", "--untracked-files=no"]).is_some_and(|s| !s.is_empty());
            if dirty { format!("{rev}-dirty") } else { rev }
        }
        _ => "unknown".to_owned(),
    }
}

/// The machine's host name (`/proc/sys/kernel/hostname`, else `$HOSTNAME`), or `"unknown"`.
pub fn host_name() -> String {
    std::fs::read_to_string("/proc/sys/kernel/hostname")
        .ok()
        .map(|s| s.trim().to_owned())
        .filter(|s| !s.is_empty())
        .or_else(|| std::env::var("HOSTNAME").ok().filter(|s| !s.is_empty()))
        .unwrap_or_else(|| "unknown".to_owned())
}
