//! `[game]`: the game's numeric parameters (`docs/architecture.md`, "What the system does" and "Defaults").

use brswarm_game::{IbrOrder, IbrStreams, Kernel, MAX_HORIZON, Proposal, Sampling};
use serde::{Deserialize, Serialize};

use crate::ConfigError;
use crate::check::{at_least_one, beta, check, kl_bits, non_negative, num, positive, samples};

/// Every IBR order, as the config spells them (`game.ibr_order`).
pub const IBR_ORDERS: [IbrOrder; 3] = IbrOrder::ALL;

/// Every stream policy, as the config spells them (`game.ibr_streams`).
pub const IBR_STREAMS: [IbrStreams; 2] = [IbrStreams::Common, IbrStreams::PerIteration];

/// Every sampling scheme, as the config spells them (`game.sampling`).
pub const SAMPLINGS: [Sampling; 3] = Sampling::ALL;

/// Every proposal, as the config spells them (`game.proposal`).
pub const PROPOSALS: [Proposal; 2] = Proposal::ALL;

/// `game.kernel`: the best-response kernel path, forced or chosen at run time.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum KernelChoice {
    /// The widest path this CPU runs (AVX-512, else AVX2 + FMA, else scalar). The default.
    #[default]
    Auto,
    /// The portable scalar path (any CPU; slow on x86: its fused multiply-adds are calls).
    Scalar,
    /// AVX2 + FMA.
    Avx2,
    /// AVX-512F.
    Avx512,
}

impl KernelChoice {
    /// Every choice, in the config's order.
    pub const ALL: [KernelChoice; 4] = [Self::Auto, Self::Scalar, Self::Avx2, Self::Avx512];

    /// The config spelling: `auto`, `scalar`, `avx2` or `avx512`.
    pub fn as_str(&self) -> &'static str {
        match self {
            Self::Auto => "auto",
            Self::Scalar => "scalar",
            Self::Avx2 => "avx2",
            Self::Avx512 => "avx512",
        }
    }

    /// The forced kernel, `None` for `auto`.
    pub fn kernel(self) -> Option<Kernel> {
        match self {
            Self::Auto => None,
            Self::Scalar => Some(Kernel::Scalar),
            Self::Avx2 => Some(Kernel::Avx2),
            Self::Avx512 => Some(Kernel::Avx512),
        }
    }
}

/// `[game]`: rationality, sampling, horizon, IBR and limits shared by all agents.
///
/// `beta` and `samples` are the defaults of every agent; `[agent.<i>]` overrides them.
///
/// # Example
/// ```
/// use brswarm_config::GameConfig;
/// use brswarm_game::{IbrOrder, IbrStreams, Sampling};
/// let g = GameConfig::default();
/// assert_eq!(g.beta, 0.1);
/// assert_eq!(g.samples, 20_000);
/// assert_eq!(g.horizon, 10);
/// assert_eq!(g.dt_s, 0.2);
/// assert_eq!(g.steps, 80);
/// assert_eq!(g.ibr_iterations, 10);
/// assert_eq!(g.ibr_order, IbrOrder::GaussSeidel);
/// assert_eq!(g.ibr_damping, 0.0);
/// assert_eq!(g.ibr_streams, brswarm_game::IbrStreams::Common);
/// assert_eq!(g.convergence_tol_m, 0.02);
/// assert_eq!(g.safety_distance_m, 0.25);
/// assert_eq!(g.goal_tolerance_m, 0.1);
/// assert_eq!(g.speed_min_mps, 0.0);
/// assert_eq!(g.speed_max_mps, 1.0);
/// assert_eq!(g.seed, 1);
/// assert_eq!(g.sampling, brswarm_game::Sampling::Iid);
/// assert_eq!(g.proposal, brswarm_game::Proposal::Prior);
/// assert_eq!(g.proposal_width, 0.1);
/// assert_eq!(g.proposal_prior_weight, 0.2);
/// assert_eq!(g.kernel, brswarm_config::KernelChoice::Auto);
/// ```
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(default, deny_unknown_fields)]
pub struct GameConfig {
    /// `game.beta`: rationality level β of every agent (1/utility units), finite, ≥ 0;
    /// 0 plays the prior. Default 0.1.
    pub beta: f64,
    /// `game.kl_bits`: the information budget K of every agent (bits), finite, ≥ 0, played
    /// instead of `game.beta`: each best response plays the β at which KL(π̂ ‖ q) of its
    /// samples is K (`brswarm_game::kl_budget`; at most log₂ `samples` bits are
    /// reachable). `agent.<i>.beta` or `agent.<i>.kl_bits` override it per agent. Default
    /// absent (every agent plays `game.beta`).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kl_bits: Option<f64>,
    /// `game.samples`: importance samples per best response of every agent, ≥ 1.
    /// Default 20000 (the paper used 5e5).
    pub samples: usize,
    /// `game.horizon`: planning horizon H (steps), 1..=64. Default 10 (2 s).
    pub horizon: usize,
    /// `game.dt_s`: time step of dynamics and plans (s), > 0. Default 0.2.
    pub dt_s: f64,
    /// `game.steps`: executed steps T of an episode (`sim`), ≥ 1. Default 80 (16 s).
    pub steps: usize,
    /// `game.ibr_iterations`: maximum IBR iterations per cycle, ≥ 1. Default 10 (paper).
    pub ibr_iterations: usize,
    /// `game.ibr_order`: `"gauss-seidel"` (one agent at a time, random order each
    /// iteration), `"jacobi"` (all at once) or `"wavefront"` (Gauss-Seidel's order and
    /// result, agents that cannot interact within the horizon answering in the same
    /// round). Default `"gauss-seidel"`.
    pub ibr_order: IbrOrder,
    /// `game.ibr_streams`: `"common"` (each agent reuses its sample stream in every IBR
    /// iteration of a cycle: common random numbers, a deterministic best-response map
    /// within the cycle) or `"per-iteration"` (a fresh stream every iteration). Default
    /// `"common"` (`docs/ibr.md` has the measurements).
    pub ibr_streams: IbrStreams,
    /// `game.ibr_damping`: weight of the old plan in an IBR update, in [0, 1):
    /// new = (1 − d)·BR + d·old. Default 0.0.
    pub ibr_damping: f64,
    /// `game.convergence_tol_m`: IBR stops when no trajectory point moved more than
    /// this in an iteration (m), ≥ 0. Default 0.02.
    pub convergence_tol_m: f64,
    /// `game.safety_distance_m`: centre distance below which two agents collide (m), > 0;
    /// the collision metric, and the least distance between starts. Default 0.25.
    pub safety_distance_m: f64,
    /// `game.goal_tolerance_m`: distance to the goal within which an agent has arrived
    /// (m), > 0. Default 0.1.
    pub goal_tolerance_m: f64,
    /// `game.speed_min_mps`: minimum speed a_min (m/s), ≥ 0, ≤ `speed_max_mps`; also the
    /// prior's lower speed. Default 0.0.
    pub speed_min_mps: f64,
    /// `game.speed_max_mps`: maximum speed a_max (m/s), > 0, ≤ `bridge.max_speed_mps`
    /// (the bridge streams nothing faster); also the prior's upper speed. Default 1.0.
    pub speed_max_mps: f64,
    /// `game.seed`: run seed of every random stream, 0..=2^63−1. Default 1.
    pub seed: u64,
    /// `game.sampling`: how best-response samples are drawn from the uniform prior:
    /// `"iid"` (independent, the paper's estimator), `"antithetic"` (pairs with opposite
    /// directions) or `"rqmc"` (randomised quasi-Monte Carlo, a randomly shifted Kronecker
    /// sequence). All estimate the same best response; see `docs/sampler.md` for the
    /// error each reaches per sample. Default `"iid"`.
    pub sampling: Sampling,
    /// `game.proposal`: where the importance samples come from: `"prior"` (the uniform
    /// prior q, the paper's method) or `"adaptive"` (a defensive mixture of the prior and
    /// a box around the agent's previous strategy, with exact weights q·e^{βU}/p: the
    /// same estimate, fewer samples at high β; `docs/sampler.md`). Default `"prior"`.
    pub proposal: Proposal,
    /// `game.proposal_width`: half-width w of the adaptive proposal's box in each of the
    /// prior's unit coordinates (speed, cos polar angle, azimuth in turns), in (0, 0.5].
    /// Default 0.1.
    pub proposal_width: f64,
    /// `game.proposal_prior_weight`: weight α of the prior in the adaptive mixture, in
    /// (0, 1]; every weight q/p is at most 1/α. Default 0.2.
    pub proposal_prior_weight: f64,
    /// `game.kernel`: the best-response kernel path, `"auto"` (the widest this CPU runs)
    /// or forced: `"scalar"`, `"avx2"` or `"avx512"` (an error when the CPU lacks it).
    /// Every path gives bit-identical results. Default `"auto"`.
    pub kernel: KernelChoice,
    /// `game.others_samples`: samples an agent that predicts the others itself
    /// (`agent.<i>.others_beta = "known"` or `"estimated"`) draws of each other's problem,
    /// per prediction and per observation, ≥ 1. Default 4096.
    pub others_samples: usize,
    /// `game.others_sigma_mps`: σ of the β estimate's observation model (m/s, per axis and
    /// step), beyond both sides' Monte-Carlo error, > 0 (`brswarm_game::beta_estimate`).
    /// Default 0.05.
    pub others_sigma_mps: f64,
}

impl Default for GameConfig {
    fn default() -> Self {
        Self {
            beta: 0.1,
            kl_bits: None,
            samples: 20_000,
            horizon: 10,
            dt_s: 0.2,
            steps: 80,
            ibr_iterations: 10,
            ibr_order: IbrOrder::GaussSeidel,
            ibr_streams: IbrStreams::Common,
            ibr_damping: 0.0,
            convergence_tol_m: 0.02,
            safety_distance_m: 0.25,
            goal_tolerance_m: 0.1,
            speed_min_mps: 0.0,
            speed_max_mps: 1.0,
            seed: 1,
            sampling: Sampling::Iid,
            proposal: Proposal::Prior,
            proposal_width: 0.1,
            proposal_prior_weight: 0.2,
            kernel: KernelChoice::Auto,
            others_samples: 4096,
            others_sigma_mps: 0.05,
        }
    }
}

impl GameConfig {
    /// Checks the section's own keys, naming the key, its value and why (also
    /// `speed_min_mps` ≤ `speed_max_mps`). `speed_max_mps` against the bridge's limit is
    /// checked with the whole config.
    pub fn validate(&self) -> Result<(), ConfigError> {
        beta("game.beta", self.beta)?;
        if let Some(k) = self.kl_bits {
            kl_bits("game.kl_bits", k)?;
        }
        samples("game.samples", self.samples)?;
        if self.horizon == 0 || self.horizon > MAX_HORIZON {
            return Err(ConfigError::invalid(
                "game.horizon",
                self.horizon,
                format!("must be in 1..={MAX_HORIZON} steps"),
            ));
        }
        positive("game.dt_s", self.dt_s)?;
        at_least_one("game.steps", self.steps, "an episode executes at least one step")?;
        at_least_one("game.ibr_iterations", self.ibr_iterations, "IBR runs at least one iteration")?;
        check("game.ibr_damping", self.ibr_damping, (0.0..1.0).contains(&self.ibr_damping), "must be in [0, 1)")?;
        non_negative("game.convergence_tol_m", self.convergence_tol_m)?;
        positive("game.safety_distance_m", self.safety_distance_m)?;
        positive("game.goal_tolerance_m", self.goal_tolerance_m)?;
        non_negative("game.speed_min_mps", self.speed_min_mps)?;
        positive("game.speed_max_mps", self.speed_max_mps)?;
        if self.speed_min_mps > self.speed_max_mps {
            return Err(ConfigError::invalid(
                "game.speed_min_mps",
                num(self.speed_min_mps),
                format!("must be <= game.speed_max_mps = {:?}", self.speed_max_mps),
            ));
        }
        samples("game.others_samples", self.others_samples)?;
        positive("game.others_sigma_mps", self.others_sigma_mps)?;
        check(
            "game.proposal_width",
            self.proposal_width,
            self.proposal_width > 0.0 && self.proposal_width <= 0.5,
            "must be in (0, 0.5]",
        )?;
        check(
            "game.proposal_prior_weight",
            self.proposal_prior_weight,
            self.proposal_prior_weight > 0.0 && self.proposal_prior_weight <= 1.0,
            "must be in (0, 1]",
        )?;
        if let Some(k) = self.kernel.kernel()
            && !k.is_available()
        {
            return Err(ConfigError::invalid("game.kernel", format!("{:?}", k.as_str()), k.missing_feature()));
        }
        if i64::try_from(self.seed).is_err() {
            return Err(ConfigError::invalid("game.seed", self.seed, "must be <= 2^63 - 1 (a TOML integer)"));
        }
        Ok(())
    }
}

#[cfg(test)]
mod tests {
    use crate::RunConfig;
    use crate::test_support::rejects;

    #[test]
    fn ranges_of_game_keys() {
        for v in ["-0.1", "nan", "inf"] {
            rejects(&[&format!("game.beta={v}")], "game.beta");
        }
        for (set, key) in [
            ("game.samples=0", "game.samples"),
            ("game.samples=5000000000", "game.samples"),
            ("game.sampling=sobol", "game.sampling"),
            ("game.proposal=box", "game.proposal"),
            ("game.proposal_width=0", "game.proposal_width"),
            ("game.others_samples=0", "game.others_samples"),
            ("game.others_sigma_mps=0", "game.others_sigma_mps"),
            ("game.proposal_width=0.6", "game.proposal_width"),
            ("game.proposal_prior_weight=0", "game.proposal_prior_weight"),
            ("game.proposal_prior_weight=1.5", "game.proposal_prior_weight"),
            ("game.kernel=neon", "game.kernel"),
            ("game.horizon=0", "game.horizon"),
            ("game.dt_s=-0.2", "game.dt_s"),
            ("game.steps=0", "game.steps"),
            ("game.ibr_iterations=0", "game.ibr_iterations"),
            ("game.ibr_damping=1", "game.ibr_damping"),
            ("game.ibr_damping=-0.1", "game.ibr_damping"),
            ("game.speed_min_mps=-1", "game.speed_min_mps"),
            ("game.speed_max_mps=-1", "game.speed_max_mps"),
            ("game.safety_distance_m=0", "game.safety_distance_m"),
            ("game.goal_tolerance_m=0", "game.goal_tolerance_m"),
            ("game.convergence_tol_m=-1", "game.convergence_tol_m"),
        ] {
            rejects(&[set], key);
        }
        let e = rejects(&["game.horizon=65"], "game.horizon");
        assert!(e.to_string().contains("1..=64"), "{e}");
        rejects(&["game.horizon=64", "game.dt_s=0"], "game.dt_s");
        let e = rejects(&["game.speed_min_mps=2"], "game.speed_min_mps");
        assert!(e.to_string().contains("game.speed_max_mps = 1"), "{e}");
        rejects(&["game.seed=-1"], "game.seed"); // wrong type: a count
        // a forced kernel the CPU cannot run is refused naming the key, one it can is used
        for k in brswarm_game::Kernel::ALL {
            let set = format!("game.kernel={}", k.as_str());
            if k.is_available() {
                let c = RunConfig::from_toml_str_with_sets("", "test", &[set]).unwrap();
                assert_eq!(c.game().unwrap().sampler().kernel(), k);
            } else {
                let e = rejects(&[&set], "game.kernel");
                assert!(e.to_string().contains("lacks"), "{e}");
            }
        }
        let c = RunConfig::from_toml_str_with_sets("", "test", &["game.proposal=adaptive".into()]).unwrap();
        assert_eq!(c.game().unwrap().params.proposal.kind, brswarm_game::Proposal::Adaptive);
        assert!(RunConfig::from_toml_str("[game]\nibr_damping = 0.5\n", "ok").is_ok());
    }
}
