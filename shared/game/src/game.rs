//! A game ready to play: scenario, parameters and the compiled sampler.

use crate::{GameError, GameParams, MAX_AGENTS, MAX_HORIZON, Sampler, Scenario};

/// A validated game: the scenario, the parameters and the sampler compiled from them.
///
/// # Example
/// ```
/// use brswarm_game::{Game, GameParams, Scenario};
/// let game = Game::new(Scenario::swap(4, 6.0, 0.3, 0.1, 1000), GameParams::default()).unwrap();
/// assert_eq!(game.scenario.len(), 4);
/// ```
#[derive(Debug, Clone)]
pub struct Game {
    /// The scenario.
    pub scenario: Scenario,
    /// The parameters.
    pub params: GameParams,
    sampler: Sampler,
}

impl Game {
    /// Checks the invariants the math relies on and compiles the sampler.
    /// (User-facing validation with config key names lives in `brswarm-config`.)
    pub fn new(scenario: Scenario, params: GameParams) -> Result<Self, GameError> {
        if scenario.is_empty() {
            return Err(GameError::NoAgents);
        }
        if scenario.len() > MAX_AGENTS {
            return Err(GameError::TooManyAgents { got: scenario.len(), max: MAX_AGENTS });
        }
        let bad = |name, value: String, why| Err(GameError::Invalid { name, value, why });
        if params.horizon == 0 || params.horizon > MAX_HORIZON {
            return bad("horizon", params.horizon.to_string(), "must be in 1..=64");
        }
        if !(params.dt_s.is_finite() && params.dt_s > 0.0) {
            return bad("dt_s", params.dt_s.to_string(), "must be > 0");
        }
        if !(params.speed_min_mps >= 0.0 && params.speed_min_mps <= params.speed_max_mps) {
            return bad("speed_min_mps", params.speed_min_mps.to_string(), "must be in [0, speed_max_mps]");
        }
        if !(0.0..1.0).contains(&params.ibr.damping) {
            return bad("ibr.damping", params.ibr.damping.to_string(), "must be in [0, 1)");
        }
        if !(params.proposal.half_width > 0.0 && params.proposal.half_width <= 0.5) {
            return bad("proposal.half_width", params.proposal.half_width.to_string(), "must be in (0, 0.5]");
        }
        if !(params.proposal.prior_weight > 0.0 && params.proposal.prior_weight <= 1.0) {
            return bad("proposal.prior_weight", params.proposal.prior_weight.to_string(), "must be in (0, 1]");
        }
        if let Some(k) = params.kernel
            && !k.is_available()
        {
            return bad("kernel", k.as_str().into(), k.missing_feature());
        }
        for a in &scenario.agents {
            if !(a.beta >= 0.0 && a.beta.is_finite()) {
                return bad("beta", a.beta.to_string(), "must be finite and >= 0");
            }
            if let Some(k) = a.kl_bits
                && !(k >= 0.0 && k.is_finite())
            {
                return bad("kl_bits", k.to_string(), "must be finite and >= 0");
            }
            if a.samples == 0 {
                return bad("samples", "0".into(), "must be >= 1");
            }
            if a.samples > crate::MAX_SAMPLES {
                return bad("samples", a.samples.to_string(), "must be <= 4294967295");
            }
        }
        for b in &scenario.uncontrolled {
            if scenario.agents.iter().any(|a| a.name == b.name) {
                return bad("uncontrolled.name", b.name.clone(), "must differ from every agent's name");
            }
            if let Some(p) = &b.path {
                if p.waypoints_m.is_empty() {
                    return bad("uncontrolled.path_m", "[]".into(), "must give at least one waypoint");
                }
                if !(p.speed_mps.is_finite() && p.speed_mps > 0.0) {
                    return bad("uncontrolled.speed_mps", p.speed_mps.to_string(), "must be finite and > 0");
                }
            }
        }
        let sampler = Sampler::new(&scenario, &params);
        Ok(Self { scenario, params, sampler })
    }

    /// The compiled best-response sampler.
    pub fn sampler(&self) -> &Sampler {
        &self.sampler
    }
}
