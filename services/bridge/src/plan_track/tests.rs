//! Reading one agent's plan: the snapshot point, the knots, bad plans.

use super::*;

fn plan(h: usize, v: [f64; 3], from: [f64; 3], dt: f64) -> Plan {
    let mut plan = Plan { n_agents: 2, horizon: h as u32, ..Plan::ZERO };
    for k in 0..h {
        plan.actions[1].actions[k] = v;
        let t = dt * (k + 1) as f64;
        plan.trajectories[1].points[k] = [from[0] + v[0] * t, from[1] + v[1] * t, from[2] + v[2] * t];
    }
    plan
}

#[test]
fn the_snapshot_position_is_recovered_and_knots_are_timed() {
    let p = plan(10, [0.5, -0.5, 0.1], [1.0, 2.0, 0.3], 0.2);
    let track = PlanTrack::from_plan(&p, 1, 0.2, 3.0).expect("usable");
    assert_eq!(track.len(), 11);
    assert!((track.points[0] - Vector3::new(1.0, 2.0, 0.3)).norm() < 1e-12);
    assert!((track.knot_time_s(10) - 5.0).abs() < 1e-12);
    let k = track.knot(4);
    assert!((k.velocity_m_s - Vector3::new(0.5, -0.5, 0.1)).norm() < 1e-12);
    assert!(k.acceleration_m_s2.norm() < 1e-9);
    assert_eq!(track.knot(10), Setpoint::hover(track.points[10]), "the plan ends in a stop");
    assert_eq!(track.knot(99), track.knot(10));
    assert!((track.knot(0).velocity_m_s - Vector3::new(0.5, -0.5, 0.1)).norm() < 1e-12);
}

#[test]
fn unusable_plans_are_errors() {
    let good = plan(10, [0.5, 0.0, 0.0], [0.0, 0.0, 0.3], 0.2);
    assert_eq!(PlanTrack::from_plan(&good, 2, 0.2, 0.0), Err(PlanError::MissingAgent { agent: 2, n_agents: 2 }));
    assert_eq!(PlanTrack::from_plan(&good, 16, 0.2, 0.0), Err(PlanError::MissingAgent { agent: 16, n_agents: 2 }));
    let empty = Plan { horizon: 0, ..good };
    assert_eq!(PlanTrack::from_plan(&empty, 1, 0.2, 0.0), Err(PlanError::EmptyHorizon { agent: 1 }));
    let mut nan = good;
    nan.trajectories[1].points[3][1] = f64::NAN;
    assert_eq!(PlanTrack::from_plan(&nan, 1, 0.2, 0.0), Err(PlanError::NonFinite { agent: 1, step: 4 }));
    let mut bad_action = good;
    bad_action.actions[1].actions[0][0] = f64::INFINITY;
    assert_eq!(PlanTrack::from_plan(&bad_action, 1, 0.2, 0.0), Err(PlanError::NonFinite { agent: 1, step: 0 }));
    assert!(matches!(PlanTrack::from_plan(&good, 1, 0.0, 0.0), Err(PlanError::BadTiming { .. })));
    assert!(matches!(PlanTrack::from_plan(&good, 1, 0.2, f64::NAN), Err(PlanError::BadTiming { .. })));
    // a horizon beyond MAX_HORIZON is read as MAX_HORIZON, not out of bounds
    let long = Plan { horizon: 1000, n_agents: 1000, ..good };
    assert_eq!(PlanTrack::from_plan(&long, 1, 0.2, 0.0).map(|t| t.len()), Ok(brswarm_msgs::MAX_HORIZON + 1));
}
