//! A scripted intruder crossing a 4-agent swap (issue #13, "Uncontrolled agents"): with the
//! intruder predicted, no agent comes within the safety distance of it and every agent
//! still reaches its goal; ignored, the same intruder runs into the swap.

use brswarm_game::{Game, GameParams, Scenario, ScriptedPath, UncontrolledModel, UncontrolledSpec};
use nalgebra::Vector3;

/// The swap of 4 agents on a 4 m circle, and an intruder flying straight through its
/// centre at 0.9 m/s from (−1.6, −1.6) to (3, 3) at the agents' height: it is at the
/// centre at 2.5 s, when the agents, left to themselves, crowd there.
fn crossing(model: UncontrolledModel) -> Game {
    let mut s = Scenario::swap(4, 4.0, 0.3, 0.1, 4096);
    s.uncontrolled.push(UncontrolledSpec {
        name: "intruder".into(),
        model,
        candidate_goals_m: vec![
            Vector3::new(3.0, 3.0, 0.3),
            Vector3::new(-3.0, 3.0, 0.3),
            Vector3::new(3.0, -3.0, 0.3),
            Vector3::new(-3.0, -3.0, 0.3),
        ],
        path: Some(ScriptedPath {
            waypoints_m: vec![Vector3::new(-1.6, -1.6, 0.3), Vector3::new(3.0, 3.0, 0.3)],
            speed_mps: 0.9,
            start_s: 0.0,
        }),
    });
    let params = GameParams { steps: 70, ..GameParams::default() };
    Game::new(s, params).expect("valid game")
}

#[test]
fn a_predicted_intruder_is_avoided_and_every_agent_arrives() {
    let safety = GameParams::default().safety_distance_m;
    for model in [UncontrolledModel::ConstantVelocity, UncontrolledModel::BoundedRational] {
        let r = crossing(model).run_episode(3, |_| {});
        let m = &r.metrics;
        let d = m.min_separation_uncontrolled_m.expect("a body");
        println!("{model:?}: min agent-intruder {d:.3} m, min sep {:.3} m", m.min_separation_m);
        assert!(d > safety, "{model:?}: an agent came within {d:.3} m of the intruder");
        assert_eq!(m.uncontrolled_violations, 0, "{model:?}");
        assert_eq!(m.collisions, 0, "{model:?}: min separation {:.3}", m.min_separation_m);
        for (i, a) in m.agents.iter().enumerate() {
            assert!(a.reached_goal, "{model:?}: agent {i} did not reach its goal: {a:?}");
        }
        // the intruder really crossed the swap: it ended at its last waypoint
        let end = r.uncontrolled_states.last().expect("states")[0];
        assert!((end - Vector3::new(3.0, 3.0, 0.3)).norm() < 1e-9, "{end:?}");
    }
}

#[test]
fn an_ignored_intruder_comes_closer() {
    let ignored = crossing(UncontrolledModel::Ignored).run_episode(3, |_| {});
    let predicted = crossing(UncontrolledModel::ConstantVelocity).run_episode(3, |_| {});
    let (i, p) = (
        ignored.metrics.min_separation_uncontrolled_m.expect("a body"),
        predicted.metrics.min_separation_uncontrolled_m.expect("a body"),
    );
    println!("ignored {i:.3} m, predicted {p:.3} m");
    assert!(i < p, "ignored {i:.3} m, predicted {p:.3} m");
    assert!(i < 0.6, "the intruder crosses the swap's paths: ignored it comes to {i:.3} m");
}
