//! Console lines that never fail: a closed terminal (EIO), a closed pipe (EPIPE) or any
//! other write error is ignored, so the run goes on to land, record and summarise
//! (`docs/safety.md`, "Signals"). `println!` panics on such an error.

use std::io::Write as _;

/// Writes `text` and a newline to stdout; an error is ignored.
pub fn out_line(text: &str) {
    let mut o = std::io::stdout().lock();
    let _ = writeln!(o, "{text}");
    let _ = o.flush();
}

/// Writes `text` and a newline to stderr; an error is ignored.
pub fn err_line(text: &str) {
    let _ = writeln!(std::io::stderr().lock(), "{text}");
}

/// Writes `text` as it is to stdout; an error is ignored.
pub fn out_text(text: &str) {
    let mut o = std::io::stdout().lock();
    let _ = o.write_all(text.as_bytes());
    let _ = o.flush();
}
