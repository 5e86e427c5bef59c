//! The simulated drone's dynamics: step response, limits, lag, landing.

use super::*;

const RATE: f64 = 250.0;

fn params(lag_s: f64) -> SimDroneParams {
    SimDroneParams::new(lag_s, 4.0, 0.0, RATE, 0.0)
}

fn hover_at(x: f64) -> SimDrone {
    SimDrone::hovering(Vector3::new(x, 0.0, 0.5))
}

/// Steps `drone` for `seconds`, calling `each` after every step.
fn run(drone: &mut SimDrone, p: &SimDroneParams, seconds: f64, mut each: impl FnMut(&SimDrone)) {
    for _ in 0..(seconds * p.rate_hz).round() as usize {
        drone.step(p, Vector3::zeros());
        each(drone);
    }
}

#[test]
fn step_response_reaches_the_setpoint_with_little_overshoot() {
    let p = params(0.1);
    let mut d = hover_at(0.0);
    assert!(d.set_setpoint(Setpoint::hover(Vector3::new(0.5, 0.0, 0.5))));
    let mut peak: f64 = 0.0;
    let mut t_90 = None;
    let mut t = 0.0;
    run(&mut d, &p, 4.0, |d| {
        t += p.dt_s();
        peak = peak.max(d.position_m().x);
        if t_90.is_none() && d.position_m().x >= 0.45 {
            t_90 = Some(t);
        }
    });
    assert!((d.position_m() - Vector3::new(0.5, 0.0, 0.5)).norm() < 1e-3, "{:?}", d.position_m());
    assert!(d.velocity_m_s().norm() < 1e-3);
    let overshoot = (peak - 0.5) / 0.5;
    assert!(overshoot < 0.1, "overshoot {overshoot}");
    let t_90 = t_90.expect("reaches 90 %");
    assert!(t_90 > 0.4 && t_90 < 1.2, "90 % rise time {t_90} s");
}

#[test]
fn acceleration_and_speed_stay_within_their_limits() {
    let p = params(0.1);
    let mut d = hover_at(0.0);
    d.set_setpoint(Setpoint::hover(Vector3::new(8.0, -3.0, 2.0)));
    let mut v_prev = d.velocity_m_s();
    let (mut max_a, mut max_v, mut max_dv): (f64, f64, f64) = (0.0, 0.0, 0.0);
    run(&mut d, &p, 8.0, |d| {
        max_a = max_a.max(d.acceleration_m_s2().norm());
        max_v = max_v.max(d.velocity_m_s().norm());
        max_dv = max_dv.max((d.velocity_m_s() - v_prev).norm() / p.dt_s());
        v_prev = d.velocity_m_s();
    });
    assert!(max_a <= 4.0 + 1e-9, "acceleration {max_a}");
    assert!(max_a > 3.9, "the limit is reached on a long step: {max_a}");
    assert!(max_dv <= 4.0 + 1e-9, "velocity changed at {max_dv} m/s²");
    assert!(max_v <= SIM_MAX_SPEED_MPS + 1e-9, "speed {max_v}");
    assert!(max_v > 2.9, "the speed limit is reached on an 8.8 m step: {max_v}");
    assert!((d.position_m() - Vector3::new(8.0, -3.0, 2.0)).norm() < 0.01);
}

#[test]
fn the_first_order_lag_is_visible() {
    // A 1 m step saturates the commanded acceleration at 4 m/s² from the start, so the
    // achieved acceleration is 4·(1 − e^(−t/τ)).
    for lag in [0.05, 0.1, 0.2] {
        let p = params(lag);
        let mut d = hover_at(0.0);
        d.set_setpoint(Setpoint::hover(Vector3::new(1.0, 0.0, 0.5)));
        d.step(&p, Vector3::zeros());
        let first = d.acceleration_m_s2().x;
        let expected_first = 4.0 * (1.0 - (-p.dt_s() / lag).exp());
        assert!((first - expected_first).abs() < 1e-9, "lag {lag}: {first} after one step");
        let steps = (lag * RATE).round() as usize - 1;
        run(&mut d, &p, steps as f64 / RATE, |_| {});
        let t = (steps + 1) as f64 / RATE; // ≈ τ
        let at_tau = d.acceleration_m_s2().x;
        let expected = 4.0 * (1.0 - (-t / lag).exp());
        assert!((at_tau - expected).abs() < 1e-9, "lag {lag}: {at_tau} m/s² after {t} s, expected {expected}");
        assert!((at_tau / 4.0 - 0.632).abs() < 0.05, "lag {lag}: {at_tau} m/s² is not ≈ 63 % after τ");
    }
    // Without lag the limit is reached at once.
    let p = params(0.0);
    let mut d = hover_at(0.0);
    d.set_setpoint(Setpoint::hover(Vector3::new(1.0, 0.0, 0.5)));
    d.step(&p, Vector3::zeros());
    assert!((d.acceleration_m_s2().x - 4.0).abs() < 1e-12);
}

#[test]
fn a_moving_reference_is_tracked_closely_with_feed_forward() {
    // 1 m/s along y, streamed at 50 Hz and held between setpoints (as the firmware does).
    let p = params(0.1);
    let mut d = hover_at(0.0);
    let mut worst_after_transient: f64 = 0.0;
    for k in 0..250 {
        let t = k as f64 * 0.02;
        let v = (t / 0.5).min(1.0); // ramp up over 0.5 s
        let y = if t < 0.5 { t * t } else { 0.25 + (t - 0.5) };
        let a = if t < 0.5 { 2.0 } else { 0.0 };
        d.set_setpoint(Setpoint {
            position_m: Vector3::new(0.0, y, 0.5),
            velocity_m_s: Vector3::new(0.0, v, 0.0),
            acceleration_m_s2: Vector3::new(0.0, a, 0.0),
        });
        run(&mut d, &p, 0.02, |_| {});
        if t > 2.0 {
            let y_ref_now = 0.25 + (t + 0.02 - 0.5);
            worst_after_transient = worst_after_transient.max((d.position_m().y - y_ref_now).abs());
        }
    }
    // The zero-order hold lags by up to one setpoint period (2 cm at 1 m/s).
    assert!(worst_after_transient < 0.03, "tracking error {worst_after_transient} m");
}

#[test]
fn landing_descends_at_half_a_metre_per_second_and_stays_down() {
    let p = params(0.1);
    let mut d = SimDrone::hovering(Vector3::new(0.3, 0.2, 1.2));
    d.land();
    assert_eq!(d.phase(), DronePhase::Landing);
    let mut max_descent: f64 = 0.0;
    let mut t = 0.0;
    run(&mut d, &p, 5.0, |d| {
        max_descent = max_descent.max(-d.velocity_m_s().z);
        if d.phase() == DronePhase::Landing {
            t += p.dt_s();
        }
    });
    assert!(max_descent <= LAND_SPEED_MPS + 1e-12, "descended at {max_descent} m/s");
    assert_eq!(d.phase(), DronePhase::Landed);
    assert!(t > 1.2 / LAND_SPEED_MPS - 0.1 && t < 1.2 / LAND_SPEED_MPS + 1.0, "landing took {t} s");
    assert_eq!(d.position_m().z, 0.0);
    assert!((d.position_m().xy() - Vector3::new(0.3, 0.2, 0.0).xy()).norm() < 0.01);
    assert!(!d.set_setpoint(Setpoint::hover(Vector3::new(0.0, 0.0, 1.0))), "a landed drone takes no setpoint");
    let before = d.position_m();
    run(&mut d, &p, 1.0, |_| {});
    assert_eq!(d.position_m(), before);
    assert_eq!(d.velocity_m_s(), Vector3::zeros());
}

#[test]
fn the_floor_is_never_crossed() {
    let p = SimDroneParams::new(0.1, 4.0, 0.0, RATE, 0.2);
    let mut d = SimDrone::hovering(Vector3::new(0.0, 0.0, 0.5));
    d.set_setpoint(Setpoint {
        position_m: Vector3::new(0.0, 0.0, -3.0),
        velocity_m_s: Vector3::new(0.0, 0.0, -2.0),
        acceleration_m_s2: Vector3::zeros(),
    });
    let mut lowest = f64::INFINITY;
    run(&mut d, &p, 3.0, |d| lowest = lowest.min(d.position_m().z));
    assert_eq!(lowest, 0.2);
    assert_eq!(d.phase(), DronePhase::Flying, "touching the floor is not landing");
}

#[test]
fn take_off_climbs_to_the_height_then_flies() {
    let p = params(0.1);
    let mut d = SimDrone::landed(Vector3::new(1.0, 1.0, 0.0));
    d.takeoff(0.8);
    assert_eq!(d.phase(), DronePhase::TakingOff);
    let mut max_climb: f64 = 0.0;
    run(&mut d, &p, 4.0, |d| max_climb = max_climb.max(d.velocity_m_s().z));
    assert!(max_climb <= LAND_SPEED_MPS + 1e-12);
    assert_eq!(d.phase(), DronePhase::Flying);
    assert!((d.position_m() - Vector3::new(1.0, 1.0, 0.8)).norm() < 0.02, "{:?}", d.position_m());
    d.takeoff(2.0);
    assert_eq!(d.phase(), DronePhase::Flying, "takeoff in the air does nothing");
}

#[test]
fn non_finite_inputs_are_ignored() {
    let p = params(0.1);
    let mut d = hover_at(0.0);
    assert!(!d.set_setpoint(Setpoint::hover(Vector3::new(f64::NAN, 0.0, 0.5))));
    d.step(&p, Vector3::new(f64::INFINITY, 0.0, 0.0));
    assert!(d.position_m().iter().all(|x| x.is_finite()));
    d.takeoff(f64::NAN);
    assert_eq!(d.phase(), DronePhase::Flying);
}

#[test]
fn gains_follow_the_lag_and_keep_the_loop_stable() {
    for lag in [0.0, 0.02, 0.1, 0.3, 1.0] {
        let p = params(lag);
        // Routh–Hurwitz for τs³ + s² + k_d s + k_p: k_d > τ k_p.
        assert!(p.kd() > lag * p.kp() * 3.0, "lag {lag}: kd {} kp {}", p.kd(), p.kp());
        let mut d = hover_at(0.0);
        d.set_setpoint(Setpoint::hover(Vector3::new(0.2, 0.0, 0.5)));
        run(&mut d, &p, 20.0, |_| {});
        assert!((d.position_m().x - 0.2).abs() < 1e-3, "lag {lag}: ends at {}", d.position_m().x);
    }
}
