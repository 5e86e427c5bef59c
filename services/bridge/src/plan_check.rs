//! Plan-then-fly safety: fitted trajectories and the `go_to` moves to their starts,
//! checked against each other (`game.safety_distance_m`), the geofence (the bridge's
//! [`Geofence`]) and the obstacles (inflated by half the agent size) before anything
//! flies.

use std::fmt;

use brswarm_config::RunConfig;
use brswarm_game::Aabb;
use nalgebra::Vector3;

use crate::{Geofence, PiecewisePoly};

/// Rate at which motions are sampled for the checks, Hz (≥ 100).
pub const PLAN_CHECK_HZ: f64 = 200.0;

/// Slack of the geofence and obstacle checks, m (fits pass through waypoints that sit on
/// a face up to rounding).
pub const PLAN_CHECK_TOLERANCE_M: f64 = 1e-6;

/// Shortest `go_to`, s (as the bridge and `brswarm fly` command it).
pub const MIN_GO_TO_S: f64 = 1.0;

/// Which part of a plan-then-fly flight a finding is about.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FlightPhase {
    /// The uploaded trajectories, started together (time from their start, at
    /// timescale 1).
    Trajectories,
    /// The `go_to` moves from the take-off points to the trajectories' first points:
    /// group `group` (0-based) of `groups` flown one after the other (1 group: all at
    /// once). Time from the start of that group's moves.
    GoTo {
        /// The group.
        group: usize,
        /// How many groups.
        groups: usize,
    },
    /// Where the drones are before anything flies, at their take-off height (the
    /// pre-flight, `brswarm check`); no time passes (t = 0).
    TakeOff,
}

impl fmt::Display for FlightPhase {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Self::Trajectories => write!(f, "the trajectories"),
            Self::GoTo { groups: 1, .. } => write!(f, "the go_to to the starts (all at once)"),
            Self::GoTo { group, groups } => write!(f, "the go_to to the starts (group {} of {groups})", group + 1),
            Self::TakeOff => write!(f, "the take-off points"),
        }
    }
}

/// An unsafe plan: who, when, where.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlanSafetyError {
    /// Two drones closer than `game.safety_distance_m`; the closest approach of the
    /// closest such pair.
    #[error(
        "unsafe plan: {a} and {b} come within {distance_m:.3} m of each other at t = {t_s:.2} s of {phase} (game.safety_distance_m = {min_m} m)"
    )]
    TooClose {
        /// One agent's name.
        a: String,
        /// The other's.
        b: String,
        /// When, s from the start of `phase`.
        t_s: f64,
        /// Their centre distance then, m.
        distance_m: f64,
        /// The least allowed, m.
        min_m: f64,
        /// Which part of the flight.
        phase: FlightPhase,
    },
    /// A drone's centre outside the geofence (`[workspace]` shrunk by half the agent size).
    #[error(
        "unsafe plan: {agent} leaves the geofence at t = {t_s:.2} s of {phase}: ({:.3}, {:.3}, {:.3}) m is outside {}",
        position_m[0], position_m[1], position_m[2], fence_text(&fence_m[0], &fence_m[1])
    )]
    OutsideFence {
        /// The agent's name.
        agent: String,
        /// When, s from the start of `phase`.
        t_s: f64,
        /// Where, m.
        position_m: [f64; 3],
        /// The fence's minimum and maximum corners, m.
        fence_m: Box<[[f64; 3]; 2]>,
        /// Which part of the flight.
        phase: FlightPhase,
    },
    /// A drone's centre inside an obstacle inflated by half the agent size.
    #[error(
        "unsafe plan: {agent} enters obstacle {obstacle} (inflated by half scenario.agent_size_m) {depth_m:.3} m deep at t = {t_s:.2} s of {phase}, at ({:.3}, {:.3}, {:.3}) m",
        position_m[0], position_m[1], position_m[2]
    )]
    InObstacle {
        /// The agent's name.
        agent: String,
        /// The obstacle's index in `[[obstacles]]`.
        obstacle: usize,
        /// How deep inside the inflated box (distance to its nearest face), m; the
        /// deepest point of the first entry.
        depth_m: f64,
        /// When, s from the start of `phase`.
        t_s: f64,
        /// Where, m.
        position_m: [f64; 3],
        /// Which part of the flight.
        phase: FlightPhase,
    },
    /// Inputs that do not fit together (counts, non-finite numbers).
    #[error("plan check: {0}")]
    BadInput(String),
}

fn fence_text(min: &[f64; 3], max: &[f64; 3]) -> String {
    format!("[{:.3}, {:.3}, {:.3}] .. [{:.3}, {:.3}, {:.3}] m", min[0], min[1], min[2], max[0], max[1], max[2])
}

/// One straight `go_to` move of one agent, as the Crazyflie's high-level commander flies
/// it: along the line, rest to rest (7th-order smoothstep), in `duration_s`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GoToMove {
    /// The agent.
    pub agent: usize,
    /// From, m.
    pub from_m: Vector3<f64>,
    /// To, m.
    pub to_m: Vector3<f64>,
    /// Duration, s.
    pub duration_s: f64,
}

impl GoToMove {
    /// The move from `from_m` to `to_m` at `speed_mps` (m/s), at least [`MIN_GO_TO_S`] long.
    pub fn new(agent: usize, from_m: Vector3<f64>, to_m: Vector3<f64>, speed_mps: f64) -> Self {
        let d = (to_m - from_m).norm() / speed_mps;
        Self { agent, from_m, to_m, duration_s: if d.is_finite() { d.max(MIN_GO_TO_S) } else { MIN_GO_TO_S } }
    }

    /// Position at `t_s` s after the move started, m (at `to_m` after its end).
    pub fn position(&self, t_s: f64) -> Vector3<f64> {
        let tau = (t_s / self.duration_s).clamp(0.0, 1.0);
        let s = tau.powi(4) * (35.0 - 84.0 * tau + 70.0 * tau * tau - 20.0 * tau.powi(3));
        self.from_m + (self.to_m - self.from_m) * s
    }
}

/// The `go_to` phase: groups of moves flown one after the other (every move of a group
/// starts together; the next group starts when the longest has ended).
#[derive(Debug, Clone, PartialEq)]
pub struct GoToPlan {
    /// The groups, in flight order; together every agent exactly once.
    pub groups: Vec<Vec<GoToMove>>,
}

impl GoToPlan {
    /// How long group `g` takes, s.
    pub fn group_duration_s(&self, g: usize) -> f64 {
        self.groups.get(g).map_or(0.0, |moves| moves.iter().map(|m| m.duration_s).fold(0.0, f64::max))
    }
}

/// What a plan is checked against.
///
/// # Example
/// ```
/// use brswarm_bridge::{FlightPhase, PlanCheck, PlanSafetyError, min_snap};
/// use nalgebra::Vector3;
/// let check = PlanCheck::from_config(&brswarm_config::RunConfig::default()); // 0.25 m apart
/// let v = |x: f64, y: f64| Vector3::new(x, y, 0.5);
/// // Two drones swap through the same point at the same time: refused.
/// let a = min_snap(&[v(-1.0, 0.0), v(1.0, 0.0)], &[4.0]).unwrap();
/// let b = min_snap(&[v(1.0, 0.0), v(-1.0, 0.0)], &[4.0]).unwrap();
/// let names = ["cf1".to_string(), "cf2".to_string()];
/// match check.check_trajectories(&names, &[a.clone(), b]) {
///     Err(PlanSafetyError::TooClose { a, b, t_s, distance_m, phase: FlightPhase::Trajectories, .. }) => {
///         assert_eq!((a.as_str(), b.as_str()), ("cf1", "cf2"));
///         assert!((t_s - 2.0).abs() < 0.01 && distance_m < 0.01);
///     }
///     other => panic!("{other:?}"),
/// }
/// // The same swap with the second drone 0.5 m to the side: safe.
/// let c = min_snap(&[v(1.0, 0.5), v(-1.0, 0.5)], &[4.0]).unwrap();
/// assert!(check.check_trajectories(&names, &[a, c]).is_ok());
/// ```
#[derive(Debug, Clone, PartialEq)]
pub struct PlanCheck {
    /// Where centres may go: the bridge's geofence.
    pub geofence: Geofence,
    /// `[[obstacles]]` inflated by half `scenario.agent_size_m`, m.
    pub obstacles: Vec<Aabb>,
    /// Least centre distance between two drones, m (`game.safety_distance_m`).
    pub safety_distance_m: f64,
}

impl PlanCheck {
    /// The checks of a (validated) run config: the same geofence and inflated obstacles
    /// as the bridge ([`BridgeParams`](crate::BridgeParams)), `game.safety_distance_m`.
    pub fn from_config(config: &RunConfig) -> Self {
        let p = crate::BridgeParams::from_config(config);
        Self { geofence: p.limits.geofence, obstacles: p.obstacles, safety_distance_m: config.game.safety_distance_m }
    }

    /// Checks trajectories flown together from the same instant (each agent stays at
    /// its last point after its end), sampled at [`PLAN_CHECK_HZ`].
    pub fn check_trajectories(&self, names: &[String], trajectories: &[PiecewisePoly]) -> Result<(), PlanSafetyError> {
        if names.len() != trajectories.len() {
            return Err(PlanSafetyError::BadInput(format!(
                "{} names for {} trajectories",
                names.len(),
                trajectories.len()
            )));
        }
        let duration = trajectories.iter().map(|t| t.duration_s()).fold(0.0, f64::max);
        self.check_motion(FlightPhase::Trajectories, names, duration, |i, t| trajectories[i].position(t))
    }

    /// Checks where the drones are before the flight (`points`, m, e.g. their take-off
    /// points: where they sit, at the take-off height) as the flight's own points are
    /// checked: inside the geofence, out of the inflated obstacles, and
    /// `safety_distance_m` apart ([`FlightPhase::TakeOff`]).
    ///
    /// ```
    /// use brswarm_bridge::{PlanCheck, PlanSafetyError};
    /// use nalgebra::Vector3;
    /// let check = PlanCheck::from_config(&brswarm_config::RunConfig::default()); // 0.25 m apart
    /// let names = vec!["cf1".to_string(), "cf2".to_string()];
    /// let apart = [Vector3::new(0.0, 0.0, 0.3), Vector3::new(1.0, 0.0, 0.3)];
    /// assert!(check.check_points(&names, &apart).is_ok());
    /// let close = [Vector3::new(0.0, 0.0, 0.3), Vector3::new(0.1, 0.0, 0.3)];
    /// assert!(matches!(check.check_points(&names, &close), Err(PlanSafetyError::TooClose { .. })));
    /// ```
    pub fn check_points(&self, names: &[String], points: &[Vector3<f64>]) -> Result<(), PlanSafetyError> {
        if names.len() != points.len() {
            return Err(PlanSafetyError::BadInput(format!("{} names for {} points", names.len(), points.len())));
        }
        self.check_motion(FlightPhase::TakeOff, names, 0.0, |i, _| points[i])
    }

    /// Plans the `go_to` phase: every agent `i` from `from_m[i]` (its take-off point) to
    /// `to_m[i]` (its trajectory's first point) at `speed_mps` (m/s). All at once when
    /// that is safe; else in groups, flown one after the other, each as large as the
    /// checks allow (agents not in the flying group hover at their take-off point or
    /// their start). Errors with the conflict when even one agent alone cannot move
    /// safely (or the start or take-off points themselves conflict).
    pub fn plan_go_to(
        &self,
        names: &[String],
        from_m: &[Vector3<f64>],
        to_m: &[Vector3<f64>],
        speed_mps: f64,
    ) -> Result<GoToPlan, PlanSafetyError> {
        let n = names.len();
        if from_m.len() != n || to_m.len() != n {
            return Err(PlanSafetyError::BadInput(format!(
                "{n} names, {} take-off points, {} starts",
                from_m.len(),
                to_m.len()
            )));
        }
        if !(speed_mps.is_finite() && speed_mps > 0.0) {
            return Err(PlanSafetyError::BadInput(format!("go_to speed {speed_mps} m/s is not > 0")));
        }
        let moves: Vec<GoToMove> = (0..n).map(|i| GoToMove::new(i, from_m[i], to_m[i], speed_mps)).collect();
        let all: Vec<usize> = (0..n).collect();
        if self.check_group(names, &moves, &all, &[], 0, 1).is_ok() {
            return Ok(GoToPlan { groups: vec![moves] });
        }
        // Greedy: each group takes every pending agent that keeps the group safe.
        let mut done: Vec<usize> = Vec::new();
        let mut groups: Vec<Vec<usize>> = Vec::new();
        while done.len() < n {
            let pending: Vec<usize> = (0..n).filter(|i| !done.contains(i)).collect();
            let mut group: Vec<usize> = Vec::new();
            for &i in &pending {
                let mut trial = group.clone();
                trial.push(i);
                if self.check_group(names, &moves, &trial, &done, groups.len(), 0).is_ok() {
                    group = trial;
                }
            }
            if group.is_empty() {
                // Nobody can move alone: report why the first pending agent cannot.
                let groups_so_far = groups.len() + 1;
                return Err(match self.check_group(names, &moves, &pending[..1], &done, groups.len(), groups_so_far) {
                    Err(e) => e,
                    Ok(()) => PlanSafetyError::BadInput(format!("no go_to order found for {}", names[pending[0]])),
                });
            }
            done.extend(&group);
            groups.push(group);
        }
        Ok(GoToPlan { groups: groups.into_iter().map(|g| g.into_iter().map(|i| moves[i]).collect()).collect() })
    }

    /// Checks one group's moves (`flying`), the agents in `done` hovering at their
    /// starts and the others at their take-off points. `groups` 0: not known yet (shown
    /// as the group number).
    fn check_group(
        &self,
        names: &[String],
        moves: &[GoToMove],
        flying: &[usize],
        done: &[usize],
        group: usize,
        groups: usize,
    ) -> Result<(), PlanSafetyError> {
        let duration = flying.iter().map(|&i| moves[i].duration_s).fold(0.0, f64::max);
        let phase = FlightPhase::GoTo { group, groups: groups.max(group + 1) };
        self.check_motion(phase, names, duration, |i, t| {
            if flying.contains(&i) {
                moves[i].position(t)
            } else if done.contains(&i) {
                moves[i].to_m
            } else {
                moves[i].from_m
            }
        })
    }

    /// Samples `position(agent, t)` for every agent over `[0, duration_s]` at
    /// [`PLAN_CHECK_HZ`] (and at the end): fence and obstacles first (the first
    /// violation), then separation (the closest approach below the safety distance).
    fn check_motion(
        &self,
        phase: FlightPhase,
        names: &[String],
        duration_s: f64,
        position: impl Fn(usize, f64) -> Vector3<f64>,
    ) -> Result<(), PlanSafetyError> {
        let n = names.len();
        if !duration_s.is_finite() || duration_s > 24.0 * 3600.0 {
            return Err(PlanSafetyError::BadInput(format!("{phase} lasts {duration_s} s")));
        }
        let steps = (duration_s * PLAN_CHECK_HZ).ceil().max(0.0) as usize;
        let mut closest: Option<(usize, usize, f64, f64)> = None;
        let tol = PLAN_CHECK_TOLERANCE_M;
        let mut p = vec![Vector3::zeros(); n];
        for k in 0..=steps {
            let t = (k as f64 / PLAN_CHECK_HZ).min(duration_s);
            for (i, pi) in p.iter_mut().enumerate() {
                *pi = position(i, t);
                let fence = &self.geofence;
                let inside = pi.iter().all(|x| x.is_finite())
                    && (0..3).all(|a| pi[a] >= fence.min_m[a] - tol && pi[a] <= fence.max_m[a] + tol);
                if !inside {
                    return Err(PlanSafetyError::OutsideFence {
                        agent: names[i].clone(),
                        t_s: t,
                        position_m: (*pi).into(),
                        fence_m: Box::new([fence.min_m.into(), fence.max_m.into()]),
                        phase,
                    });
                }
                if let Some(o) = self.obstacles.iter().position(|b| b.inflated(-tol).contains_strictly(pi)) {
                    // Follow this entry to its deepest point.
                    let b = self.obstacles[o];
                    let (mut t_deep, mut deep, mut at) = (t, depth(pi, &b), *pi);
                    let mut k2 = k + 1;
                    while k2 <= steps {
                        let t2 = (k2 as f64 / PLAN_CHECK_HZ).min(duration_s);
                        let q = position(i, t2);
                        if !b.contains_strictly(&q) {
                            break;
                        }
                        if depth(&q, &b) > deep {
                            (t_deep, deep, at) = (t2, depth(&q, &b), q);
                        }
                        k2 += 1;
                    }
                    return Err(PlanSafetyError::InObstacle {
                        agent: names[i].clone(),
                        obstacle: o,
                        depth_m: deep,
                        t_s: t_deep,
                        position_m: at.into(),
                        phase,
                    });
                }
            }
            for i in 0..n {
                for j in i + 1..n {
                    let d = (p[i] - p[j]).norm();
                    if d < self.safety_distance_m && closest.is_none_or(|c| d < c.3) {
                        closest = Some((i, j, t, d));
                    }
                }
            }
        }
        match closest {
            Some((i, j, t_s, distance_m)) => Err(PlanSafetyError::TooClose {
                a: names[i].clone(),
                b: names[j].clone(),
                t_s,
                distance_m,
                min_m: self.safety_distance_m,
                phase,
            }),
            None => Ok(()),
        }
    }
}

/// Distance from `p` (inside `b`) to the nearest face of `b`, m.
fn depth(p: &Vector3<f64>, b: &Aabb) -> f64 {
    (0..3).map(|a| (p[a] - b.min[a]).min(b.max[a] - p[a])).fold(f64::INFINITY, f64::min)
}

#[cfg(test)]
mod tests;
