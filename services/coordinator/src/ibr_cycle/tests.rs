//! The IBR state machine against the offline `Game::ibr`, and its deadline bookkeeping.

use brswarm_game::{GameParams, IbrOrder, Scenario};

use super::*;
use crate::round_schedule::mask_agents;

const MS: u64 = 1_000_000;

fn game(n: usize, order: IbrOrder, damping: f64, samples: usize) -> Game {
    let mut params = GameParams::default();
    params.ibr.order = order;
    params.ibr.damping = damping;
    Game::new(Scenario::swap(n, 6.0, 0.3, 0.1, samples), params).expect("valid game")
}

fn start(game: &Game) -> (Vec<Vector3<f64>>, Profile) {
    let positions: Vec<_> = game.scenario.agents.iter().map(|a| a.start).collect();
    let goals: Vec<_> = game.scenario.agents.iter().map(|a| a.goal).collect();
    let profile = Profile::straight_to_goals(&positions, &goals, 10, 0.2, 1.0);
    (positions, profile)
}

fn cycle_of(game: &Game, cycle: u64, budget: CycleBudget) -> IbrCycle {
    let (positions, profile) = start(game);
    let n = positions.len();
    IbrCycle::new(game, cycle, 7, budget, positions, profile, vec![true; n])
}

/// Plays a cycle in which every asked planner answers `reply_ns` after the round (or never,
/// for agents in `silent`), on a simulated clock; returns the outcome.
fn play(game: &Game, mut cycle: IbrCycle, reply_ns: u64, silent: u32) -> CycleOutcome {
    let mut now = cycle.budget().start_ns();
    while let Some(round) = cycle.next_round(now, |_| None) {
        let profile = cycle.profile().clone();
        for i in mask_agents(round.mask) {
            if silent & (1 << i) != 0 {
                continue;
            }
            let key = cycle.stream_key(i, round.iteration);
            let br = game.best_response(i, cycle.positions()[i], &profile, key);
            let stamp = now + reply_ns;
            let outcome = cycle.on_reply(i, cycle.cycle(), round.iteration, &br.actions, 5, stamp);
            let expected = if stamp > round.deadline_ns { ReplyOutcome::Late } else { ReplyOutcome::Accepted };
            assert_eq!(outcome, expected);
        }
        now += reply_ns.min(round.deadline_ns - now);
        if cycle.open_deadline_ns().is_some() {
            now = round.deadline_ns;
            cycle.expire(now);
        }
    }
    cycle.finish(now)
}

#[test]
fn without_deadline_misses_a_cycle_is_exactly_offline_ibr() {
    for (order, damping) in
        [(IbrOrder::GaussSeidel, 0.0), (IbrOrder::Jacobi, 0.0), (IbrOrder::Jacobi, 0.5), (IbrOrder::Wavefront, 0.0)]
    {
        let g = game(4, order, damping, 2000);
        let (positions, initial) = start(&g);
        let offline = g.ibr(&positions, initial, 3, 7);
        let budget = CycleBudget::new(0, 10_000 * MS, 1_000 * MS);
        let stack = play(&g, cycle_of(&g, 3, budget), MS, 0);
        assert_eq!(stack.profile, offline.profile, "{order:?} d={damping}");
        assert_eq!(stack.iterations as usize, offline.iterations, "{order:?}");
        let stop = if offline.converged() { StopReason::Converged } else { StopReason::IterationLimit };
        assert_eq!(stack.stop, stop);
        assert_eq!(stack.rounds as usize, offline.rounds);
        match order {
            IbrOrder::Jacobi => assert_eq!(offline.rounds, offline.iterations),
            IbrOrder::GaussSeidel => assert_eq!(offline.rounds, 4 * offline.iterations),
            IbrOrder::Wavefront => assert!(offline.rounds < 4 * offline.iterations, "opposite agents pair up"),
        }
        assert_eq!(stack.late_rounds, vec![0; 4]);
        assert_eq!(stack.compute_us, vec![5 * offline.iterations as u32; 4]);
        let last = offline.history.last().expect("one iteration").max_change_m;
        assert!((stack.max_move_m - last).abs() < 1e-12);
    }
}

#[test]
fn a_silent_planner_keeps_its_plan_and_is_late_every_round() {
    let g = game(3, IbrOrder::GaussSeidel, 0.0, 500);
    let budget = CycleBudget::new(0, 90 * MS, 5 * MS);
    let initial = start(&g).1;
    let out = play(&g, cycle_of(&g, 0, budget), MS, 0b010);
    assert_eq!(out.profile.actions[1], initial.actions[1], "agent 1 kept its start plan");
    assert_eq!(out.late_rounds[1], out.iterations, "one late round per iteration");
    assert_eq!(out.late_rounds[0] + out.late_rounds[2], 0);
    assert_ne!(out.stop, StopReason::Converged, "no convergence while someone is late");
}

#[test]
fn late_and_stale_replies_are_discarded() {
    let g = game(2, IbrOrder::Jacobi, 0.0, 500);
    let budget = CycleBudget::new(0, 90 * MS, 10 * MS);
    let mut c = cycle_of(&g, 4, budget);
    let initial = c.profile().clone();
    let round = c.next_round(0, |_| None).expect("a round");
    assert_eq!(round.deadline_ns, 10 * MS);
    let actions = vec![Vector3::new(0.0, 0.5, 0.0); 10];
    // stamped after the deadline: late, even if read before expire()
    assert_eq!(c.on_reply(0, 4, 0, &actions, 1, 11 * MS), ReplyOutcome::Late);
    // another cycle's or another iteration's reply: stale
    assert_eq!(c.on_reply(1, 3, 0, &actions, 1, MS), ReplyOutcome::Stale);
    assert_eq!(c.on_reply(1, 4, 1, &actions, 1, MS), ReplyOutcome::Stale);
    // wrong horizon or NaN: invalid, the agent stays pending
    assert_eq!(c.on_reply(1, 4, 0, &actions[..9], 1, MS), ReplyOutcome::Invalid);
    let mut bad = actions.clone();
    bad[3].x = f64::NAN;
    assert_eq!(c.on_reply(1, 4, 0, &bad, 1, MS), ReplyOutcome::Invalid);
    assert_eq!(c.on_reply(1, 4, 0, &actions, 1, 2 * MS), ReplyOutcome::Accepted);
    assert_eq!(c.on_reply(1, 4, 0, &actions, 1, 2 * MS), ReplyOutcome::Stale, "answered already");
    assert_eq!(c.pending_mask(), 0b01);
    assert_eq!(c.expire(9 * MS), 0, "not yet");
    assert_eq!(c.expire(10 * MS), 0b01);
    // the late agent's answer arriving now is stale
    assert_eq!(c.on_reply(0, 4, 0, &actions, 1, 12 * MS), ReplyOutcome::Stale);
    let out = c.finish(12 * MS);
    assert_eq!(out.profile.actions[0], initial.actions[0]);
    assert_eq!(out.profile.actions[1], actions);
    assert_eq!(out.late_rounds, vec![1, 0]);
    assert_eq!((out.iterations, out.rounds), (1, 1));
    assert!(out.round_durations.is_empty(), "an incomplete round has no duration");
}

#[test]
fn the_budget_caps_deadlines_and_stops_ibr() {
    let g = game(2, IbrOrder::GaussSeidel, 0.0, 500);
    let budget = CycleBudget::new(100 * MS, 20 * MS, 8 * MS);
    // every planner needs 6 ms: rounds at 100, 106, 112, then 118 has 2 ms left (capped)
    let out = play(&g, cycle_of(&g, 0, budget), 6 * MS, 0);
    assert_eq!(out.stop, StopReason::BudgetExhausted);
    assert_eq!(out.rounds, 4);
    assert_eq!(out.iterations, 2);
    assert_eq!(out.late_rounds.iter().sum::<u32>(), 1, "the capped round is late");

    // with the round time known, the fourth round is not started
    let mut c = cycle_of(&g, 0, budget);
    let mut now = 100 * MS;
    let predict = |_| Some(6 * MS);
    while let Some(r) = c.next_round(now, predict) {
        now += 6 * MS;
        let i = mask_agents(r.mask)[0];
        assert_eq!(c.on_reply(i, 0, r.iteration, &[Vector3::zeros(); 10], 1, now), ReplyOutcome::Accepted);
    }
    let out = c.finish(now);
    assert_eq!((out.stop, out.rounds, out.iterations), (StopReason::BudgetExhausted, 3, 2));
    assert_eq!(out.late_rounds, vec![0, 0]);
    assert_eq!(out.round_durations.len(), 3);
    assert!(out.round_durations.iter().all(|&(mask, ns)| mask.count_ones() == 1 && ns == 6 * MS));
}

#[test]
fn a_failed_agent_holds_and_is_not_asked() {
    let g = game(3, IbrOrder::GaussSeidel, 0.0, 500);
    let budget = CycleBudget::new(0, 90 * MS, 10 * MS);
    let mut c = cycle_of(&g, 0, budget);
    c.fail_agent(2);
    let mut asked = 0;
    let mut now = 0;
    while let Some(r) = c.next_round(now, |_| None) {
        asked |= r.mask;
        now += MS;
        let i = mask_agents(r.mask)[0];
        c.on_reply(i, 0, r.iteration, &[Vector3::new(0.1, 0.0, 0.0); 10], 1, now);
        if r.iteration == 1 && i == 0 {
            c.fail_agent(1); // dies mid-cycle: the queue forgets it
        }
    }
    assert_eq!(asked & 0b100, 0);
    let out = c.finish(now);
    let p2 = start(&g).0[2];
    assert!(out.profile.trajectories[2].iter().all(|p| *p == p2));
    assert!(out.profile.actions[1].iter().all(|a| *a == Vector3::zeros()));
    assert_eq!(out.late_rounds, vec![0, 0, 0]);

    // everybody failed: the cycle aborts
    let mut c = cycle_of(&g, 0, budget);
    for i in 0..3 {
        c.fail_agent(i);
    }
    assert!(c.next_round(0, |_| None).is_none());
    assert_eq!(c.finish(0).stop, StopReason::Aborted);
}

#[test]
fn a_mid_round_failure_closes_the_round_it_was_awaited_in() {
    let g = game(2, IbrOrder::Jacobi, 0.0, 500);
    let mut c = cycle_of(&g, 0, CycleBudget::new(0, 90 * MS, 10 * MS));
    let r = c.next_round(0, |_| None).expect("round");
    assert_eq!(c.on_reply(0, 0, r.iteration, &[Vector3::zeros(); 10], 1, MS), ReplyOutcome::Accepted);
    c.fail_agent(1);
    assert_eq!(c.open_deadline_ns(), None);
    let next = c.next_round(2 * MS, |_| None).expect("next iteration");
    assert_eq!(next.mask, 0b01);
    assert_eq!(next.iteration, 1);
}
