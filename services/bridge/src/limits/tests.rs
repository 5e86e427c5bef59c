//! Clamping: inside the fence, within the limits, never a panic.

use super::*;
use brswarm_game::Aabb;
use proptest::prelude::*;

fn lab() -> SetpointLimits {
    let bounds = Aabb::new(Vector3::new(-2.1, -2.7, 0.0), Vector3::new(2.1, 2.7, 2.0));
    SetpointLimits { geofence: Geofence::new(Some(bounds), Some(0.0), 0.5), max_speed_mps: 1.5, max_accel_mps2: 3.0 }
}

#[test]
fn a_setpoint_inside_the_limits_is_unchanged() {
    let s = Setpoint {
        position_m: Vector3::new(1.0, -1.0, 1.0),
        velocity_m_s: Vector3::new(1.0, 1.0, 0.0),
        acceleration_m_s2: Vector3::new(0.0, 2.0, -2.0),
    };
    assert_eq!(lab().clamp(&s), (s, 0));
}

#[test]
fn outside_the_fence_the_position_is_clamped_and_outward_motion_removed() {
    let s = Setpoint {
        position_m: Vector3::new(2.5, 0.0, 1.0),
        velocity_m_s: Vector3::new(1.0, 0.5, 0.0),
        acceleration_m_s2: Vector3::new(-1.0, 0.0, 0.0),
    };
    let (c, flags) = lab().clamp(&s);
    assert_eq!(c.position_m, Vector3::new(1.85, 0.0, 1.0));
    assert_eq!(c.velocity_m_s, Vector3::new(0.0, 0.5, 0.0), "no velocity through the wall");
    assert_eq!(c.acceleration_m_s2, s.acceleration_m_s2, "inward acceleration is kept");
    assert_eq!(flags, BridgeSetpoints::CLAMP_POSITION | BridgeSetpoints::CLAMP_VELOCITY);
}

#[test]
fn speed_and_acceleration_are_scaled_keeping_direction() {
    let s = Setpoint {
        position_m: Vector3::new(0.0, 0.0, 1.0),
        velocity_m_s: Vector3::new(3.0, 4.0, 0.0),
        acceleration_m_s2: Vector3::new(0.0, 0.0, 6.0),
    };
    let (c, flags) = lab().clamp(&s);
    assert!((c.velocity_m_s - Vector3::new(0.9, 1.2, 0.0)).norm() < 1e-12);
    assert!((c.acceleration_m_s2 - Vector3::new(0.0, 0.0, 3.0)).norm() < 1e-12);
    assert_eq!(flags, BridgeSetpoints::CLAMP_VELOCITY | BridgeSetpoints::CLAMP_ACCELERATION);
}

#[test]
fn non_finite_values_become_safe() {
    let s = Setpoint {
        position_m: Vector3::new(f64::NAN, f64::INFINITY, f64::NEG_INFINITY),
        velocity_m_s: Vector3::new(f64::NAN, 0.0, 0.0),
        acceleration_m_s2: Vector3::new(1e300, 1e300, 0.0),
    };
    let (c, flags) = lab().clamp(&s);
    assert_eq!(c.position_m, Vector3::new(0.0, 0.0, 0.25));
    assert_eq!(c.velocity_m_s, Vector3::zeros());
    assert!(c.is_finite() && c.acceleration_m_s2.norm() <= 3.0);
    assert_eq!(flags, 0b111);
}

fn any_f64() -> impl Strategy<Value = f64> {
    prop_oneof![
        4 => -10.0..10.0f64,
        1 => any::<f64>(),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

fn any_v3() -> impl Strategy<Value = Vector3<f64>> {
    (any_f64(), any_f64(), any_f64()).prop_map(|(x, y, z)| Vector3::new(x, y, z))
}

fn any_limits() -> impl Strategy<Value = SetpointLimits> {
    (any_v3(), any_v3(), proptest::option::of(any_f64()), any_f64(), any_f64(), any_f64(), any::<bool>()).prop_map(
        |(a, b, floor, size, speed, accel, bounded)| {
            let bounds = bounded.then(|| Aabb::new(a.inf(&b), a.sup(&b)));
            SetpointLimits { geofence: Geofence::new(bounds, floor, size), max_speed_mps: speed, max_accel_mps2: accel }
        },
    )
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 2000, ..ProptestConfig::default() })]

    #[test]
    fn clamped_setpoints_are_finite_inside_and_within_limits(limits in any_limits(), p in any_v3(), v in any_v3(), a in any_v3()) {
        let (c, flags) = limits.clamp(&Setpoint { position_m: p, velocity_m_s: v, acceleration_m_s2: a });
        prop_assert!(c.is_finite(), "{c:?}");
        let fence = limits.geofence;
        prop_assert!(fence.contains(&c.position_m), "{c:?} outside {fence:?}");
        let lim = |x: f64| if x.is_finite() { x.max(0.0) } else { 0.0 };
        prop_assert!(c.velocity_m_s.norm() <= lim(limits.max_speed_mps));
        prop_assert!(c.acceleration_m_s2.norm() <= lim(limits.max_accel_mps2));
        prop_assert!(flags & !0b111 == 0);
        // clamping is idempotent
        prop_assert_eq!(limits.clamp(&c), (c, 0));
    }
}
