//! Which agents best-respond in which round of an IBR iteration.

use brswarm_game::{IbrOrder, gauss_seidel_order};

/// The rounds of iteration `iteration` of cycle `cycle`, each as a `respond_mask` (bit i:
/// agent i answers). Only agents with `active[i]` are asked.
///
/// - Jacobi: one round asking every active agent (they answer in parallel).
/// - Gauss-Seidel: one round per active agent, in the random order
///   [`gauss_seidel_order`]`(seed, cycle, iteration, n)` drawn anew each iteration (the
///   same order the offline `Game::ibr` uses).
///
/// No active agent: no round.
///
/// # Example
/// ```
/// use brswarm_coordinator::round_schedule::iteration_rounds;
/// use brswarm_game::{IbrOrder, gauss_seidel_order};
/// let active = [true, true, false, true];
/// assert_eq!(iteration_rounds(IbrOrder::Jacobi, 1, 0, 0, &active), vec![0b1011]);
/// let gs = iteration_rounds(IbrOrder::GaussSeidel, 1, 0, 0, &active);
/// let order: Vec<u32> = gauss_seidel_order(1, 0, 0, 4).into_iter().filter(|&i| i != 2).map(|i| 1 << i).collect();
/// assert_eq!(gs, order);
/// ```
pub fn iteration_rounds(order: IbrOrder, seed: u64, cycle: u64, iteration: u32, active: &[bool]) -> Vec<u32> {
    let n = active.len().min(32);
    let bit = |i: usize| 1u32 << i;
    match order {
        IbrOrder::Jacobi => {
            let mask = (0..n).filter(|&i| active[i]).fold(0, |m, i| m | bit(i));
            if mask == 0 { Vec::new() } else { vec![mask] }
        }
        IbrOrder::GaussSeidel => {
            gauss_seidel_order(seed, cycle, iteration, n).into_iter().filter(|&i| active[i]).map(bit).collect()
        }
    }
}

/// The agents of a `respond_mask`, ascending.
///
/// # Example
/// ```
/// assert_eq!(brswarm_coordinator::round_schedule::mask_agents(0b1010), vec![1, 3]);
/// ```
pub fn mask_agents(mask: u32) -> Vec<usize> {
    (0..32).filter(|i| mask & (1 << i) != 0).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gauss_seidel_asks_every_active_agent_once_per_iteration() {
        let active = [true; 6];
        for it in 0..10 {
            let rounds = iteration_rounds(IbrOrder::GaussSeidel, 3, 7, it, &active);
            assert_eq!(rounds.len(), 6);
            assert_eq!(rounds.iter().fold(0, |m, r| m | r), 0b11_1111);
            assert!(rounds.iter().all(|r| r.count_ones() == 1));
        }
        let a = iteration_rounds(IbrOrder::GaussSeidel, 3, 7, 0, &active);
        let b = iteration_rounds(IbrOrder::GaussSeidel, 3, 7, 1, &active);
        assert_ne!(a, b, "a new order each iteration");
    }

    #[test]
    fn nobody_active_means_no_round() {
        assert!(iteration_rounds(IbrOrder::Jacobi, 1, 0, 0, &[false; 3]).is_empty());
        assert!(iteration_rounds(IbrOrder::GaussSeidel, 1, 0, 0, &[false; 3]).is_empty());
    }
}
