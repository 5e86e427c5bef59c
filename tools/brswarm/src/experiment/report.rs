//! Where an experiment writes, how it runs its sweep, and what it hands back.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

use anyhow::Context as _;
use brswarm_game::GameParams;

use super::sweep::{Job, RunContext, StepTiming, SweepRun, Throughput, run_jobs_timed};
use crate::format::format_duration;

/// How and where one experiment runs.
#[derive(Debug, Clone)]
pub struct Context {
    /// Directory for `<name>.md`, `<name>.csv`, `<name>.png` and extras (created if absent).
    pub out_dir: PathBuf,
    /// Threads and progress.
    pub run: RunContext,
    /// Which setting this is, for the report: `quick`, `paper`, or anything else.
    pub setting: String,
}

impl Context {
    /// `<out_dir>/<name><suffix>`, e.g. `path("ego-beta", ".csv")`.
    pub fn path(&self, name: &str, suffix: &str) -> PathBuf {
        self.out_dir.join(format!("{name}{suffix}"))
    }

    /// Creates the output directory.
    pub fn create_out_dir(&self) -> anyhow::Result<()> {
        std::fs::create_dir_all(&self.out_dir).with_context(|| format!("creating {}", self.out_dir.display()))
    }

    /// Runs the sweep; with progress on, first prints the expected wall time (from a
    /// ≈ 0.2 s calibration of the best-response throughput) and afterwards the measured one.
    pub fn sweep(&self, label: &str, jobs: &[Job]) -> anyhow::Result<Sweep> {
        let estimate_s = self.announce(label, jobs)?;
        let run = super::sweep::run_jobs(&self.run, label, jobs)?;
        self.report_done(label, &run);
        Ok(Sweep { run, estimate_s })
    }

    /// As [`sweep`](Self::sweep), but the episodes play one after the other, each on
    /// the whole pool, with every step timed ([`run_jobs_timed`]).
    pub fn sweep_timed(&self, label: &str, jobs: &[Job]) -> anyhow::Result<(Sweep, Vec<Vec<StepTiming>>)> {
        let estimate_s = self.announce(label, jobs)?;
        let (run, steps) = run_jobs_timed(&self.run, label, jobs)?;
        self.report_done(label, &run);
        Ok((Sweep { run, estimate_s }, steps))
    }

    /// With progress on: calibrates, prints the expected wall time and returns it.
    fn announce(&self, label: &str, jobs: &[Job]) -> anyhow::Result<Option<f64>> {
        Ok(if self.run.progress {
            let throughput = Throughput::calibrate(&self.run)?;
            let estimate = throughput.estimate_s(jobs);
            println!(
                "{label} ({} setting): {} episodes, expected wall time ≈ {} ({} threads, {:.2e} sample-checks/s)",
                self.setting,
                jobs.len(),
                format_duration(estimate),
                throughput.threads,
                throughput.units_per_s
            );
            Some(estimate)
        } else {
            None
        })
    }

    /// With progress on: prints the measured wall time of a finished sweep.
    fn report_done(&self, label: &str, run: &SweepRun) {
        if self.run.progress {
            println!(
                "{label}: {} episodes in {} (mean {:.2} IBR iterations per cycle)",
                run.results.len(),
                format_duration(run.wall_s),
                run.mean_ibr_iterations
            );
        }
    }
}

/// A finished sweep and its prior estimate.
#[derive(Debug, Clone)]
pub struct Sweep {
    /// The episodes.
    pub run: SweepRun,
    /// The wall time expected before the start (s), when progress was on.
    pub estimate_s: Option<f64>,
}

impl Sweep {
    /// The timing line of the report.
    pub fn timing_line(&self) -> String {
        let estimate = self.estimate_s.map(|e| format!(" (expected ≈ {})", format_duration(e))).unwrap_or_default();
        format!(
            "{} episodes in {}{estimate}; mean {:.2} IBR iterations per cycle.",
            self.run.results.len(),
            format_duration(self.run.wall_s),
            self.run.mean_ibr_iterations
        )
    }
}

/// What an experiment produced.
#[derive(Debug, Clone)]
pub struct ExperimentReport {
    /// Experiment name (`ego-beta`, ...).
    pub name: String,
    /// The result table(s) in markdown, as printed.
    pub table_markdown: String,
    /// Checks against the paper's claims, one sentence each, as measured.
    pub notes: Vec<String>,
    /// `<out_dir>/<name>.md`: settings, definitions, tables, checks, timing, plot link.
    pub markdown_path: PathBuf,
    /// `<out_dir>/<name>.csv`: the data of the figure.
    pub csv_path: PathBuf,
    /// `<out_dir>/<name>.png`: the figure.
    pub plot_path: PathBuf,
    /// Further files (per-episode CSV, extra figures).
    pub extra_paths: Vec<PathBuf>,
    /// Episodes played.
    pub episodes: usize,
    /// Wall time of the sweep (s).
    pub wall_s: f64,
    /// Wall time expected before the start (s), when progress was on.
    pub estimated_wall_s: Option<f64>,
}

impl ExperimentReport {
    /// The table and the checks, as printed on the terminal.
    pub fn printable(&self) -> String {
        let mut out = self.table_markdown.clone();
        if !self.notes.is_empty() {
            out.push('\n');
            for n in &self.notes {
                let _ = writeln!(out, "- {n}");
            }
        }
        out
    }
}

/// A markdown document under construction.
#[derive(Debug, Clone, Default)]
pub struct Markdown(pub String);

impl Markdown {
    /// A document starting with `# title`.
    pub fn new(title: &str) -> Self {
        Self(format!("# {title}\n\n"))
    }

    /// A paragraph.
    pub fn para(&mut self, text: &str) -> &mut Self {
        let _ = write!(self.0, "{text}\n\n");
        self
    }

    /// A `## heading`.
    pub fn heading(&mut self, text: &str) -> &mut Self {
        let _ = write!(self.0, "## {text}\n\n");
        self
    }

    /// A bullet list.
    pub fn bullets(&mut self, items: &[String]) -> &mut Self {
        for i in items {
            let _ = writeln!(self.0, "- {i}");
        }
        self.0.push('\n');
        self
    }

    /// A block of already-rendered markdown (a table).
    pub fn raw(&mut self, block: &str) -> &mut Self {
        self.0.push_str(block);
        self.0.push('\n');
        self
    }

    /// An image linked relative to the document.
    pub fn image(&mut self, alt: &str, path: &Path) -> &mut Self {
        let file = path.file_name().map(|f| f.to_string_lossy().into_owned()).unwrap_or_default();
        let _ = write!(self.0, "![{alt}]({file})\n\n");
        self
    }

    /// Writes the document to `path`.
    pub fn write(&self, path: &Path) -> anyhow::Result<()> {
        std::fs::write(path, &self.0).with_context(|| format!("writing {}", path.display()))
    }
}

/// The machine's load around a sweep in one sentence: the 1-minute load average
/// before and after (`/proc/loadavg`) and, when given, the process CPU time over the
/// wall time (s), i.e. how many cores the sweep kept busy on average.
pub fn load_note(before: Option<f64>, after: Option<f64>, cpu_wall_s: Option<(f64, f64)>) -> String {
    let load = |l: Option<f64>| l.map_or_else(|| "?".to_string(), |l| format!("{l:.2}"));
    let cpu = cpu_wall_s
        .filter(|(_, w)| *w > 0.0)
        .map(|(c, w)| format!("; process CPU time {c:.1} s over {w:.1} s of wall time ({:.2} cores busy)", c / w))
        .unwrap_or_default();
    format!("1-minute load average {} before the sweep, {} after{cpu}.", load(before), load(after))
}

/// The game parameters in one sentence, for the reports.
pub fn describe_params(p: &GameParams) -> String {
    let hold = p.prior.hold_steps(p.horizon);
    format!(
        "T = {} steps of dt = {} s, horizon H = {}, prior velocity held {} step{}, IBR ≤ {} iterations ({}{}, \
         tolerance {} m), speed ≤ {} m/s, goal weight {}, collision penalty {} within {} m, safety distance {} m",
        p.steps,
        p.dt_s,
        p.horizon,
        hold,
        if hold == 1 { "" } else { "s" },
        p.ibr.iterations,
        p.ibr.order.as_str(),
        if p.ibr.damping > 0.0 { format!(", damping {}", p.ibr.damping) } else { String::new() },
        p.ibr.convergence_tol_m,
        p.speed_max_mps,
        p.reward.goal_weight,
        p.reward.collision_penalty,
        p.reward.collision_radius_m,
        p.safety_distance_m
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn params_sentence_names_the_defaults() {
        let s = describe_params(&GameParams::default());
        assert!(s.contains("T = 80 steps of dt = 0.2 s"), "{s}");
        assert!(s.contains("held 10 steps"), "{s}");
        assert!(s.contains("gauss-seidel"), "{s}");
    }

    #[test]
    fn load_sentence() {
        assert_eq!(
            load_note(Some(2.0), Some(3.456), Some((30.0, 20.0))),
            "1-minute load average 2.00 before the sweep, 3.46 after; process CPU time 30.0 s over 20.0 s of wall \
             time (1.50 cores busy)."
        );
        assert_eq!(load_note(None, Some(1.0), None), "1-minute load average ? before the sweep, 1.00 after.");
    }

    #[test]
    fn markdown_document() {
        let mut m = Markdown::new("t");
        m.para("p").bullets(&["a".into()]).image("fig", Path::new("/x/y/fig.png"));
        assert_eq!(m.0, "# t\n\np\n\n- a\n\n![fig](fig.png)\n\n");
    }
}
