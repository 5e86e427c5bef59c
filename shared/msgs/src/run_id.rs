//! Run identifiers: the hash carried in every payload and the iceoryx2 prefix of a run.

/// 64-bit FNV-1a hash of a run id: the `run_id` field of every [`Header`](crate::Header).
///
/// Stable across processes, builds and platforms (it is part of the recorded data).
///
/// ```
/// use brswarm_msgs::run_id_hash;
/// assert_eq!(run_id_hash(""), 0xcbf2_9ce4_8422_2325);
/// assert_ne!(run_id_hash("run-a"), run_id_hash("run-b"));
/// ```
pub const fn run_id_hash(run_id: &str) -> u64 {
    const OFFSET: u64 = 0xcbf2_9ce4_8422_2325;
    const PRIME: u64 = 0x0000_0100_0000_01b3;
    let bytes = run_id.as_bytes();
    let mut hash = OFFSET;
    let mut i = 0;
    while i < bytes.len() {
        hash ^= bytes[i] as u64;
        hash = hash.wrapping_mul(PRIME);
        i += 1;
    }
    hash
}

/// Longest readable part of a run id kept in the iceoryx2 prefix (characters).
const PREFIX_READABLE_LEN: usize = 32;

/// The iceoryx2 `global.prefix` of a run: `brsw_<sanitised run id>_<hash>_`.
///
/// Every shared-memory segment and file of a run starts with it, so two runs (or two tests)
/// never see each other's services or nodes. Characters outside `[A-Za-z0-9-]` become `-`,
/// the readable part is cut at 32 characters and the 8-hex-digit hash keeps cut or
/// sanitised ids apart.
///
/// ```
/// use brswarm_msgs::iceoryx_prefix;
/// assert!(iceoryx_prefix("2026-01-02T10:00 swap6").starts_with("brsw_2026-01-02T10-00-swap6_"));
/// assert_ne!(iceoryx_prefix("a:b"), iceoryx_prefix("a-b"));
/// ```
pub fn iceoryx_prefix(run_id: &str) -> String {
    let readable: String = run_id
        .chars()
        .take(PREFIX_READABLE_LEN)
        .map(|c| if c.is_ascii_alphanumeric() || c == '-' { c } else { '-' })
        .collect();
    let hash = run_id_hash(run_id);
    format!("brsw_{readable}_{:08x}_", (hash >> 32) as u32 ^ hash as u32)
}
