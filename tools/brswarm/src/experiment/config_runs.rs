//! Run configs played offline under variants: the setting the `ibr-*` experiments share.
//!
//! Every config is read as it is (TOML, through [`brswarm_config::RunConfig`]; paths
//! relative to the working directory) with a variant's overrides, then `game.steps`
//! (when set) and the extra overrides applied; only its scenario and game parts are
//! used ([`config_jobs`]). Seeds 1..=S.
//!
//! # Example
//! ```
//! use brswarm::experiment::config_runs::ConfigRuns;
//! let runs = ConfigRuns::full(&["swap4", "swap6"]).quick();
//! assert_eq!(runs.configs[1], std::path::Path::new("configs/swap6.toml"));
//! assert_eq!((runs.seeds, runs.steps), (2, Some(30)));
//! assert_eq!(runs.sets(vec!["game.ibr_order=jacobi".into()]), ["game.ibr_order=jacobi", "game.steps=30"]);
//! assert_eq!(runs.list(), "`configs/swap4.toml`, `configs/swap6.toml`");
//! ```

use std::path::PathBuf;

use super::sweep::{Job, config_jobs, config_label};

/// Which configs, how many seeds and steps, and the overrides for all.
#[derive(Debug, Clone, PartialEq)]
pub struct ConfigRuns {
    /// Run configs (TOML), one group of rows each, relative to the working directory.
    pub configs: Vec<PathBuf>,
    /// Seeds 1..=seeds.
    pub seeds: usize,
    /// Executed steps per episode (`game.steps`); `None`: the config's.
    pub steps: Option<usize>,
    /// Further `KEY=VALUE` overrides for every config, applied last (tests).
    pub sets: Vec<String>,
}

impl ConfigRuns {
    /// The full setting: `configs/<stem>.toml` of every stem, 5 seeds, the configs' steps.
    pub fn full(stems: &[&str]) -> Self {
        Self {
            configs: stems.iter().map(|c| PathBuf::from(format!("configs/{c}.toml"))).collect(),
            seeds: 5,
            steps: None,
            sets: Vec::new(),
        }
    }

    /// The quick setting of these configs: 2 seeds, 30 steps.
    pub fn quick(self) -> Self {
        Self { seeds: 2, steps: Some(30), ..self }
    }

    /// A variant's overrides `variant`, then `game.steps` and [`Self::sets`]: in the order
    /// they are applied.
    pub fn sets(&self, variant: Vec<String>) -> Vec<String> {
        let mut sets = variant;
        if let Some(steps) = self.steps {
            sets.push(format!("game.steps={steps}"));
        }
        sets.extend(self.sets.iter().cloned());
        sets
    }

    /// The episodes, ordered by config, variant, seed, each with its config label (file
    /// stem) and its variant's `label`; `sets` gives a variant's overrides.
    pub fn jobs<V, L>(
        &self,
        variants: &[V],
        sets: impl Fn(&V) -> Vec<String>,
        label: impl Fn(&V) -> L,
    ) -> anyhow::Result<Vec<(String, L, Job)>> {
        let mut out = Vec::new();
        for path in &self.configs {
            for v in variants {
                for job in config_jobs(path, &self.sets(sets(v)), self.seeds)? {
                    out.push((config_label(path), label(v), job));
                }
            }
        }
        Ok(out)
    }

    /// The config labels (file stems), in order.
    pub fn labels(&self) -> Vec<String> {
        self.configs.iter().map(|p| config_label(p)).collect()
    }

    /// The config paths for the report: `` `configs/swap4.toml`, `configs/swap6.toml` ``.
    pub fn list(&self) -> String {
        self.configs.iter().map(|p| format!("`{}`", p.display())).collect::<Vec<_>>().join(", ")
    }

    /// `jobs` of [`Self::jobs`] as an [`Experiment::plan`](super::Experiment::plan): each
    /// job labelled by its config and variant; the error `empty` when there is none.
    pub fn plan<L>(jobs: Vec<(String, L, Job)>, empty: &str) -> anyhow::Result<Vec<((String, L), Job)>> {
        if jobs.is_empty() {
            anyhow::bail!("{empty}");
        }
        Ok(jobs.into_iter().map(|(c, l, j)| ((c, l), j)).collect())
    }

    /// `, N steps` when the steps are set, for the report's setting sentence.
    pub fn steps_note(&self) -> String {
        self.steps.map(|s| format!(", {s} steps")).unwrap_or_default()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_plan_labels_every_job_and_an_empty_one_is_an_error() {
        let job =
            Job { scenario: brswarm_game::Scenario::swap(2, 2.0, 0.3, 0.1, 10), params: Default::default(), seed: 3 };
        let plan = ConfigRuns::plan(vec![("swap2".to_string(), 'a', job.clone())], "none").expect("one job");
        assert_eq!(plan, [(("swap2".to_string(), 'a'), job)]);
        let err = ConfigRuns::plan::<char>(Vec::new(), "ibr-x: no configs").expect_err("no jobs");
        assert_eq!(err.to_string(), "ibr-x: no configs");
    }
}
