//! Every uncontrolled body of a game, predicted once per cycle for every planner.

use nalgebra::Vector3;

use crate::body_prediction::{BodyObservation, BodyPredictor, body_key};
use crate::{Game, Profile};

/// The predictors of a game's uncontrolled bodies (`scenario.uncontrolled`, in order).
///
/// Once per cycle, before IBR, [`UncontrolledBodies::cycle`] takes what is seen of every
/// body, updates the bounded-rational posteriors against the cycle's initial profile (the
/// agents' plans) and returns every body's predicted trajectory; every agent's best
/// responses of the cycle include them in their collision term
/// ([`crate::Beliefs::uncontrolled`]). `brswarm sim` and the stack's coordinator drive the
/// same code.
///
/// # Example
/// ```
/// use brswarm_game::{Game, GameParams, Profile, Scenario, ScriptedPath, UncontrolledBodies, UncontrolledModel, UncontrolledSpec};
/// use nalgebra::Vector3;
/// let mut s = Scenario::swap(2, 4.0, 0.3, 0.1, 500);
/// s.uncontrolled.push(UncontrolledSpec {
///     name: "person".into(),
///     model: UncontrolledModel::ConstantVelocity,
///     candidate_goals_m: vec![],
///     path: Some(ScriptedPath { waypoints_m: vec![Vector3::new(0.0, 2.0, 0.3), Vector3::new(0.0, -2.0, 0.3)], speed_mps: 0.5, start_s: 0.0 }),
/// });
/// let game = Game::new(s, GameParams::default()).unwrap();
/// let mut bodies = UncontrolledBodies::new(&game);
/// let seen = game.scenario.uncontrolled[0].observation_at(1.0, 0.2);
/// let starts: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
/// let profile = Profile::straight_to_goals(&starts, &starts, 10, 0.2, 1.0);
/// let predicted = bodies.cycle(&game, 5, 1, &[Some(seen)], &profile);
/// let p = predicted[0].as_ref().unwrap();
/// assert!((p[9].y - (seen.position.y - 1.0)).abs() < 1e-9); // 0.5 m/s for 2 s
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct UncontrolledBodies {
    predictors: Vec<BodyPredictor>,
}

impl UncontrolledBodies {
    /// Fresh predictors (uniform posteriors) for every body of `game`.
    pub fn new(game: &Game) -> Self {
        let grid = &game.params.others.grid;
        let predictors =
            game.scenario.uncontrolled.iter().enumerate().map(|(b, spec)| BodyPredictor::new(b, spec, grid)).collect();
        Self { predictors }
    }

    /// Number of bodies.
    pub fn len(&self) -> usize {
        self.predictors.len()
    }

    /// True without bodies.
    pub fn is_empty(&self) -> bool {
        self.predictors.is_empty()
    }

    /// The predictor of body `b`.
    pub fn predictor(&self, b: usize) -> Option<&BodyPredictor> {
        self.predictors.get(b)
    }

    /// Cycle `cycle` under run seed `seed`: takes `seen[b]` (what is seen of body b; `None`
    /// or a missing entry: the body is not seen and not predicted this cycle) into body b's
    /// posterior and predicts it against the agents' plans in `profile`. Returns per body
    /// its predicted trajectory (m, position after step k at index k), `None` when it is
    /// ignored or not seen.
    pub fn cycle(
        &mut self,
        game: &Game,
        cycle: u64,
        seed: u64,
        seen: &[Option<BodyObservation>],
        profile: &Profile,
    ) -> Vec<Option<Vec<Vector3<f64>>>> {
        let others: Vec<&[Vector3<f64>]> = profile.trajectories.iter().map(Vec::as_slice).collect();
        self.predictors
            .iter_mut()
            .enumerate()
            .map(|(b, pred)| {
                let seen = seen.get(b)?.as_ref()?;
                pred.observe(game, seen, &others, body_key(seed, b, cycle, 0));
                pred.predict(game, seen, &others, body_key(seed, b, cycle, 1))
            })
            .collect()
    }
}

impl crate::UncontrolledSpec {
    /// What the simulation shows of the body at time `t_s` (s from the run's start): its
    /// scripted position and its velocity over the last `dt_s` (`None` before `dt_s`).
    pub fn observation_at(&self, t_s: f64, dt_s: f64) -> BodyObservation {
        let position = self.position_at(t_s);
        let velocity = (t_s >= dt_s - 1e-9 && dt_s > 0.0).then(|| (position - self.position_at(t_s - dt_s)) / dt_s);
        BodyObservation { position, velocity }
    }
}
