//! The pre-flight's result: a ✔/✘ checklist.

use std::fmt;

/// How one check came out.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mark {
    /// Passed: ✔.
    Pass,
    /// Failed: ✘ (the check exits non-zero).
    Fail,
    /// Not applicable to this config, or not checkable after an earlier failure: –.
    Skip,
}

impl Mark {
    /// ✔, ✘ or –.
    pub fn symbol(self) -> &'static str {
        match self {
            Self::Pass => "✔",
            Self::Fail => "✘",
            Self::Skip => "–",
        }
    }
}

/// One line of the checklist: what was checked and what was found.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Item {
    /// The outcome.
    pub mark: Mark,
    /// What was checked (`config`, `mocap`, `robot cf2`, ...).
    pub what: String,
    /// What was found, or why it failed.
    pub detail: String,
}

/// The checklist, in the order the checks ran.
///
/// ```
/// use brswarm::check::{Checklist, Mark};
/// let mut list = Checklist::default();
/// list.pass("config", "configs/swap4.toml: 4 agents");
/// list.fail("mocap", "no frame from natnet in 3.0 s");
/// list.skip("robots", "bridge.backend = sim");
/// assert_eq!(list.failed(), vec!["mocap"]);
/// let text = list.to_string();
/// assert!(text.contains("✔ config") && text.contains("✘ mocap") && text.contains("– robots"), "{text}");
/// assert!(text.ends_with("pre-flight: 1 ✔, 1 ✘, 1 skipped\n"), "{text}");
/// ```
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct Checklist {
    /// The items.
    pub items: Vec<Item>,
}

impl Checklist {
    fn push(&mut self, mark: Mark, what: &str, detail: impl Into<String>) {
        self.items.push(Item { mark, what: what.to_string(), detail: detail.into() });
    }

    /// Adds a ✔.
    pub fn pass(&mut self, what: &str, detail: impl Into<String>) {
        self.push(Mark::Pass, what, detail);
    }

    /// Adds a ✘.
    pub fn fail(&mut self, what: &str, detail: impl Into<String>) {
        self.push(Mark::Fail, what, detail);
    }

    /// Adds a –.
    pub fn skip(&mut self, what: &str, detail: impl Into<String>) {
        self.push(Mark::Skip, what, detail);
    }

    /// Adds ✔ or ✘ from `result` (its error's text is the detail).
    pub fn result<E: fmt::Display>(&mut self, what: &str, result: Result<String, E>) {
        match result {
            Ok(detail) => self.pass(what, detail),
            Err(e) => self.fail(what, e.to_string()),
        }
    }

    /// The failed checks' names.
    pub fn failed(&self) -> Vec<&str> {
        self.items.iter().filter(|i| i.mark == Mark::Fail).map(|i| i.what.as_str()).collect()
    }

    fn count(&self, mark: Mark) -> usize {
        self.items.iter().filter(|i| i.mark == mark).count()
    }
}

impl fmt::Display for Checklist {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let width = self.items.iter().map(|i| i.what.chars().count()).max().unwrap_or(0);
        for i in &self.items {
            // a multi-line detail (an error with its causes) stays under its line
            let detail = i.detail.replace('\n', &format!("\n    {:width$}", ""));
            writeln!(f, "  {} {:width$}  {detail}", i.mark.symbol(), i.what)?;
        }
        writeln!(
            f,
            "pre-flight: {} ✔, {} ✘, {} skipped",
            self.count(Mark::Pass),
            self.count(Mark::Fail),
            self.count(Mark::Skip)
        )
    }
}
