//! Which agents best-respond in which round of an IBR iteration.
//!
//! A round is a `respond_mask` (bit i: agent i answers, against the profile at the start
//! of the round). Gauss-Seidel plays one agent per round, Jacobi all agents in one round,
//! and [`IbrOrder::Wavefront`] the Gauss-Seidel order cut into rounds of agents that
//! cannot interact within the horizon ([`wavefront_rounds`]).

use nalgebra::Vector3;
use rand::seq::SliceRandom;

use crate::{IbrOrder, StreamKey};

/// Extra distance (m) on top of the reachable sets and the penalty radius before two
/// agents count as unable to interact (covers the f32 rounding of the kernel's rollout
/// and distance test, a few µm at lab scale).
pub const INTERACTION_MARGIN_M: f64 = 0.05;

/// The Gauss-Seidel order of iteration `iteration` of cycle `cycle`: a permutation of
/// `0..n` drawn from its own random stream.
///
/// # Example
/// ```
/// let o = brswarm_game::gauss_seidel_order(1, 0, 0, 4);
/// let mut s = o.clone();
/// s.sort();
/// assert_eq!(s, vec![0, 1, 2, 3]);
/// ```
pub fn gauss_seidel_order(seed: u64, cycle: u64, iteration: u32, n: usize) -> Vec<usize> {
    let mut order: Vec<usize> = (0..n).collect();
    order.shuffle(&mut StreamKey::order(seed, cycle, iteration).rng(0));
    order
}

/// The distance (m) below which two agents may interact within a plan: both reach at most
/// `speed_max_mps · horizon · dt_s` from where they are, and the collision penalty acts
/// within `collision_radius_m`; plus [`INTERACTION_MARGIN_M`].
///
/// # Example
/// ```
/// // 1 m/s over 10 steps of 0.2 s for both agents, 1 m penalty radius: 5.05 m
/// assert!((brswarm_game::ibr_schedule::interaction_distance_m(1.0, 10, 0.2, 1.0) - 5.05).abs() < 1e-12);
/// ```
pub fn interaction_distance_m(speed_max_mps: f64, horizon: usize, dt_s: f64, collision_radius_m: f64) -> f64 {
    2.0 * speed_max_mps * horizon as f64 * dt_s + collision_radius_m + INTERACTION_MARGIN_M
}

/// What an iteration's schedule depends on besides the order.
#[derive(Debug, Clone, Copy)]
pub struct ScheduleInput<'a> {
    /// Run seed.
    pub seed: u64,
    /// Cycle index.
    pub cycle: u64,
    /// IBR iteration from 0.
    pub iteration: u32,
    /// `active[i]` false: agent i is not asked (a failed planner).
    pub active: &'a [bool],
    /// Where the agents are (m), for [`IbrOrder::Wavefront`].
    pub positions: &'a [Vector3<f64>],
    /// [`interaction_distance_m`] of the game (m), for [`IbrOrder::Wavefront`].
    pub interaction_m: f64,
}

/// The rounds of one iteration, each a `respond_mask`, in the order they are played.
/// Only active agents are asked; no active agent: no round. Agents beyond 32 are never
/// asked (the game has at most 16).
///
/// - Jacobi: one round asking every active agent.
/// - Gauss-Seidel: one round per active agent in [`gauss_seidel_order`].
/// - Wavefront: [`wavefront_rounds`] of the Gauss-Seidel order.
///
/// # Example
/// ```
/// use brswarm_game::{IbrOrder, gauss_seidel_order};
/// use brswarm_game::ibr_schedule::{ScheduleInput, iteration_rounds};
/// use nalgebra::Vector3;
/// let positions = [Vector3::zeros(); 4];
/// let active = [true, true, false, true];
/// let s = ScheduleInput { seed: 1, cycle: 0, iteration: 0, active: &active, positions: &positions, interaction_m: 5.0 };
/// assert_eq!(iteration_rounds(IbrOrder::Jacobi, &s), vec![0b1011]);
/// let gs = iteration_rounds(IbrOrder::GaussSeidel, &s);
/// let order: Vec<u32> = gauss_seidel_order(1, 0, 0, 4).into_iter().filter(|&i| i != 2).map(|i| 1 << i).collect();
/// assert_eq!(gs, order);
/// // everyone within reach of everyone: the wavefront is Gauss-Seidel
/// assert_eq!(iteration_rounds(IbrOrder::Wavefront, &s), gs);
/// ```
pub fn iteration_rounds(order: IbrOrder, s: &ScheduleInput<'_>) -> Vec<u32> {
    let n = s.active.len().min(32);
    let bit = |i: usize| 1u32 << i;
    let gs = || -> Vec<usize> {
        gauss_seidel_order(s.seed, s.cycle, s.iteration, n).into_iter().filter(|&i| s.active[i]).collect()
    };
    match order {
        IbrOrder::Jacobi => {
            let mask = (0..n).filter(|&i| s.active[i]).fold(0, |m, i| m | bit(i));
            if mask == 0 { Vec::new() } else { vec![mask] }
        }
        IbrOrder::GaussSeidel => gs().into_iter().map(bit).collect(),
        IbrOrder::Wavefront => wavefront_rounds(&gs(), s.positions, s.interaction_m),
    }
}

/// The Gauss-Seidel `order` cut into wavefront rounds: each agent answers one round after
/// the latest earlier agent (in `order`) within `interaction_m` of it, or in the first
/// round if there is none. Agents of one round cannot interact within the horizon, so
/// each answers exactly what it would answer in sequential Gauss-Seidel in `order`: every
/// earlier agent it can interact with has updated, no later one has (the best response
/// ignores agents out of reach, see `Sampler`). Agents without a position are placed as
/// interacting with everyone.
///
/// # Example
/// ```
/// use brswarm_game::ibr_schedule::wavefront_rounds;
/// use nalgebra::Vector3;
/// // 0 and 2 are 10 m apart, 1 sits between them within 6 m of both
/// let p = [Vector3::new(0.0, 0.0, 0.0), Vector3::new(5.0, 0.0, 0.0), Vector3::new(10.0, 0.0, 0.0)];
/// assert_eq!(wavefront_rounds(&[0, 2, 1], &p, 6.0), vec![0b101, 0b010]);
/// assert_eq!(wavefront_rounds(&[0, 1, 2], &p, 6.0), vec![0b001, 0b010, 0b100]);
/// ```
pub fn wavefront_rounds(order: &[usize], positions: &[Vector3<f64>], interaction_m: f64) -> Vec<u32> {
    let interact = |a: usize, b: usize| match (positions.get(a), positions.get(b)) {
        (Some(p), Some(q)) => {
            let d = (p - q).norm();
            d.is_nan() || d <= interaction_m
        }
        _ => true,
    };
    let mut level = vec![0usize; order.len()];
    let mut rounds: Vec<u32> = Vec::new();
    for t in 0..order.len() {
        let l = (0..t).filter(|&s| interact(order[s], order[t])).map(|s| level[s] + 1).max().unwrap_or(0);
        level[t] = l;
        if rounds.len() <= l {
            rounds.resize(l + 1, 0);
        }
        if order[t] < 32 {
            rounds[l] |= 1 << order[t];
        }
    }
    rounds.retain(|&m| m != 0);
    rounds
}

/// The agents of a `respond_mask`, ascending.
///
/// # Example
/// ```
/// assert_eq!(brswarm_game::ibr_schedule::mask_agents(0b1010), vec![1, 3]);
/// ```
pub fn mask_agents(mask: u32) -> Vec<usize> {
    (0..32).filter(|i| mask & (1 << i) != 0).collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn input<'a>(active: &'a [bool], positions: &'a [Vector3<f64>], iteration: u32) -> ScheduleInput<'a> {
        ScheduleInput { seed: 3, cycle: 7, iteration, active, positions, interaction_m: 5.0 }
    }

    #[test]
    fn gauss_seidel_asks_every_active_agent_once_per_iteration() {
        let active = [true; 6];
        let p = [Vector3::zeros(); 6];
        for it in 0..10 {
            let rounds = iteration_rounds(IbrOrder::GaussSeidel, &input(&active, &p, it));
            assert_eq!(rounds.len(), 6);
            assert_eq!(rounds.iter().fold(0, |m, r| m | r), 0b11_1111);
            assert!(rounds.iter().all(|r| r.count_ones() == 1));
        }
        let a = iteration_rounds(IbrOrder::GaussSeidel, &input(&active, &p, 0));
        let b = iteration_rounds(IbrOrder::GaussSeidel, &input(&active, &p, 1));
        assert_ne!(a, b, "a new order each iteration");
    }

    #[test]
    fn nobody_active_means_no_round() {
        let p = [Vector3::zeros(); 3];
        for order in [IbrOrder::Jacobi, IbrOrder::GaussSeidel, IbrOrder::Wavefront] {
            assert!(iteration_rounds(order, &input(&[false; 3], &p, 0)).is_empty());
        }
    }

    #[test]
    fn gauss_seidel_orders_are_permutations_and_vary() {
        let distinct: std::collections::HashSet<Vec<usize>> =
            (0..10).map(|it| gauss_seidel_order(1, 0, it, 6)).collect();
        assert!(distinct.len() > 5);
    }

    #[test]
    fn two_far_clusters_answer_in_pairs() {
        // agents 0, 1 near the origin, 2, 3 twenty metres away: one of each cluster per round
        let p = [
            Vector3::new(0.0, 0.0, 1.0),
            Vector3::new(1.0, 0.0, 1.0),
            Vector3::new(20.0, 0.0, 1.0),
            Vector3::new(21.0, 0.0, 1.0),
        ];
        let active = [true; 4];
        for it in 0..8 {
            let rounds = iteration_rounds(IbrOrder::Wavefront, &input(&active, &p, it));
            assert_eq!(rounds.len(), 2, "{rounds:?}");
            for r in &rounds {
                assert_eq!(r.count_ones(), 2);
                assert_eq!((r & 0b0011).count_ones(), 1, "one of the near cluster: {r:b}");
            }
        }
    }

    proptest! {
        #[test]
        fn wavefront_rounds_respect_the_gauss_seidel_dependencies(
            xs in proptest::collection::vec((-10.0f64..10.0, -10.0f64..10.0), 1..12),
            seed in 0u64..1000,
            reach in 0.5f64..8.0,
        ) {
            let p: Vec<Vector3<f64>> = xs.iter().map(|&(x, y)| Vector3::new(x, y, 1.0)).collect();
            let n = p.len();
            let order = gauss_seidel_order(seed, 0, 0, n);
            let rounds = wavefront_rounds(&order, &p, reach);
            // every agent exactly once
            let mut all = 0u32;
            for r in &rounds {
                prop_assert_eq!(all & r, 0);
                all |= r;
            }
            prop_assert_eq!(all, (1u32 << n) - 1);
            let round_of = |i: usize| rounds.iter().position(|r| r & (1 << i) != 0).unwrap();
            for (s, &a) in order.iter().enumerate() {
                for &b in &order[s + 1..] {
                    if (p[a] - p[b]).norm() <= reach {
                        // b comes after a in Gauss-Seidel and may see a's update: a strictly earlier round
                        prop_assert!(round_of(a) < round_of(b));
                    }
                }
            }
            // agents sharing a round are out of each other's reach
            for r in &rounds {
                let m = mask_agents(*r);
                for (k, &a) in m.iter().enumerate() {
                    for &b in &m[k + 1..] {
                        prop_assert!((p[a] - p[b]).norm() > reach);
                    }
                }
            }
        }
    }
}
