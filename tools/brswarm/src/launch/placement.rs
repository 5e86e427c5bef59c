//! Which cores each planner process runs on.
//!
//! Under Gauss-Seidel (and wavefront) IBR one planner computes at a time — the others
//! sleep in their WaitSets — so every planner gets every core of `launch.cores`: its best
//! response runs its chunks on all of them (bit-identical for any thread count). Every
//! planner's main thread is on the first core, with the coordinator
//! ([`coordinator_cores`]): a round and its reply then pass between processes on one
//! core (≈ 1 µs) instead of waking a sleeping core (≈ 35–55 µs each way on the 2-core
//! VM, measured with a futex ping-pong); only the best response's own helper threads
//! wake on the other cores. Under Jacobi every planner
//! computes at once, so each gets its own share: one core each (round robin) when there
//! are at least as many agents as cores, else an equal block of cores.

use brswarm_config::RunConfig;
use brswarm_game::IbrOrder;

/// The cores of every planner, by agent: the main thread on `[0]`, one best-response
/// thread per core.
///
/// # Example
/// ```
/// use brswarm::launch::placement::planner_placement;
/// use brswarm_game::IbrOrder;
/// // Gauss-Seidel on 2 cores: every planner on both, main threads on the first
/// assert_eq!(planner_placement(IbrOrder::GaussSeidel, &[0, 1], 3), vec![vec![0, 1]; 3]);
/// // Jacobi: one core each, round robin
/// assert_eq!(planner_placement(IbrOrder::Jacobi, &[0, 1], 3), vec![vec![0], vec![1], vec![0]]);
/// // Jacobi with more cores than agents: a block each
/// assert_eq!(planner_placement(IbrOrder::Jacobi, &[2, 3, 4, 5, 6, 7], 2), vec![vec![2, 3, 4], vec![5, 6, 7]]);
/// ```
pub fn planner_placement(order: IbrOrder, cores: &[usize], agents: usize) -> Vec<Vec<usize>> {
    let c = cores.len();
    if c == 0 {
        return vec![Vec::new(); agents];
    }
    (0..agents)
        .map(|i| match order {
            IbrOrder::GaussSeidel | IbrOrder::Wavefront => cores.to_vec(),
            IbrOrder::Jacobi if agents >= c => vec![cores[i % c]],
            IbrOrder::Jacobi => cores[i * c / agents..(i + 1) * c / agents].to_vec(),
        })
        .collect()
}

/// The cores of the coordinator: the first core of the first planner (where every
/// Gauss-Seidel planner's main thread runs), none (unpinned) without planners.
///
/// # Example
/// ```
/// use brswarm::launch::placement::{coordinator_cores, planner_placement};
/// use brswarm_game::IbrOrder;
/// assert_eq!(coordinator_cores(&planner_placement(IbrOrder::GaussSeidel, &[2, 3], 4)), vec![2]);
/// ```
pub fn coordinator_cores(placement: &[Vec<usize>]) -> Vec<usize> {
    placement.first().and_then(|p| p.first()).map(|&c| vec![c]).unwrap_or_default()
}

/// The run's core assignment as the recorder records it (`core_assignment`):
/// `planner-<i>=<cores joined by +>`, comma separated, then the coordinator's.
///
/// # Example
/// ```
/// use brswarm::launch::placement::{describe, planner_placement};
/// use brswarm_game::IbrOrder;
/// let p = planner_placement(IbrOrder::GaussSeidel, &[0, 1], 2);
/// assert_eq!(describe(&p), "planner-0=0+1,planner-1=0+1,coordinator=0");
/// ```
pub fn describe(placement: &[Vec<usize>]) -> String {
    let join = |cores: &[usize]| cores.iter().map(ToString::to_string).collect::<Vec<_>>().join("+");
    let mut parts: Vec<String> =
        placement.iter().enumerate().map(|(i, c)| format!("planner-{i}={}", join(c))).collect();
    let coordinator = coordinator_cores(placement);
    if !coordinator.is_empty() {
        parts.push(format!("coordinator={}", join(&coordinator)));
    }
    parts.join(",")
}

/// The cores the planners of `config` may use: `launch.cores`, or every online core when
/// it is empty.
pub fn launch_cores(config: &RunConfig) -> Vec<usize> {
    if config.launch.cores.is_empty() {
        (0..std::thread::available_parallelism().map_or(1, |n| n.get())).collect()
    } else {
        config.launch.cores.clone()
    }
}

/// [`planner_placement`] of `config`'s IBR order over its [`launch_cores`].
pub fn config_placement(config: &RunConfig, agents: usize) -> Vec<Vec<usize>> {
    planner_placement(config.game.ibr_order, &launch_cores(config), agents)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_planner_gets_cores_from_the_list_only() {
        for order in IbrOrder::ALL {
            for cores in [vec![0], vec![0, 1], vec![3, 5, 7], (0..16).collect::<Vec<_>>()] {
                for agents in 1..=16 {
                    let p = planner_placement(order, &cores, agents);
                    assert_eq!(p.len(), agents);
                    for (i, mine) in p.iter().enumerate() {
                        assert!(!mine.is_empty(), "{order:?} {cores:?} agent {i}");
                        assert!(mine.iter().all(|c| cores.contains(c)));
                        let mut d = mine.clone();
                        d.dedup();
                        assert_eq!(d.len(), mine.len(), "no core twice");
                    }
                    if order == IbrOrder::Jacobi {
                        // disjoint blocks while there are enough cores
                        let used: usize = p.iter().map(Vec::len).sum();
                        assert!(used <= cores.len().max(agents));
                    } else {
                        assert!(p.iter().all(|m| m.len() == cores.len()), "Gauss-Seidel uses every core");
                    }
                }
            }
        }
        assert_eq!(planner_placement(IbrOrder::GaussSeidel, &[], 2), vec![Vec::<usize>::new(); 2]);
    }
}
