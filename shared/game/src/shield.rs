//! The obstacle shield: a safety filter on executed motion.
//!
//! The expected action sequence of π* is a weighted *mean* of sampled sequences, and a
//! mean of paths that pass an obstacle on both sides can graze its corner even though
//! every heavily weighted sample stays clear. Executed steps therefore pass through
//! this filter (as setpoints pass the bridge's geofence): a step that would end inside
//! an obstacle (inflated by half the agent size) is cut at the face it enters through,
//! keeping its motion along that face. Interventions are counted and reported.

use nalgebra::Vector3;

use crate::Aabb;

/// Gap kept between a shielded position and the obstacle face (m).
pub const SHIELD_GAP_M: f64 = 1e-6;

/// The end of the step `from → to` (m) kept outside every box in `inflated`; `None`
/// when `to` is already outside all of them. Tried against up to 4 boxes in turn;
/// when sliding along one face ends inside another, the agent stays at `from`.
///
/// # Example
/// ```
/// use brswarm_game::{Aabb, shield::shield};
/// use nalgebra::Vector3;
/// let b = Aabb::new(Vector3::new(0.0, 0.0, 0.0), Vector3::new(1.0, 1.0, 1.0));
/// // A step from x = −0.5 into the box is cut at the face x = 0; y and z motion stay.
/// let q = shield(Vector3::new(-0.5, 0.2, 0.2), Vector3::new(0.1, 0.3, 0.2), &[b]).unwrap();
/// assert!(q.x < 0.0 && (q.y - 0.3).abs() < 1e-12);
/// assert!(shield(Vector3::new(-0.5, 0.2, 0.2), Vector3::new(-0.1, 0.2, 0.2), &[b]).is_none());
/// ```
pub fn shield(from: Vector3<f64>, to: Vector3<f64>, inflated: &[Aabb]) -> Option<Vector3<f64>> {
    let mut q = to;
    let mut changed = false;
    for _ in 0..4 {
        let Some(b) = inflated.iter().find(|b| b.contains_strictly(&q)) else {
            return changed.then_some(q);
        };
        changed = true;
        q = cut_at_entry_face(from, q, b);
    }
    if inflated.iter().any(|b| b.contains_strictly(&q)) { Some(from) } else { Some(q) }
}

/// Moves `q` (inside `b`) onto the face of `b` that the segment `p → q` enters through.
fn cut_at_entry_face(p: Vector3<f64>, q: Vector3<f64>, b: &Aabb) -> Vector3<f64> {
    let d = q - p;
    // Slab method: the entry face is the axis whose near plane is crossed last.
    let mut best: Option<(f64, usize, f64)> = None;
    for a in 0..3 {
        if d[a] == 0.0 {
            continue;
        }
        let plane = if d[a] > 0.0 { b.min[a] } else { b.max[a] };
        let t = (plane - p[a]) / d[a];
        if best.is_none_or(|(bt, _, _)| t > bt) {
            best = Some((t, a, plane));
        }
    }
    let mut out = q;
    match best {
        Some((_, a, plane)) => out[a] = plane - d[a].signum() * SHIELD_GAP_M,
        None => {
            // `p` itself is inside (no motion): push out through the nearest face.
            let (a, lo) = (0..3)
                .flat_map(|a| [(a, true), (a, false)])
                .min_by(|x, y| depth(q, b, *x).total_cmp(&depth(q, b, *y)))
                .expect("three axes");
            out[a] = if lo { b.min[a] - SHIELD_GAP_M } else { b.max[a] + SHIELD_GAP_M };
        }
    }
    out
}

fn depth(q: Vector3<f64>, b: &Aabb, (a, lo): (usize, bool)) -> f64 {
    if lo { q[a] - b.min[a] } else { b.max[a] - q[a] }
}

#[cfg(test)]
mod tests {
    use super::*;
    use proptest::prelude::*;

    fn v3() -> impl Strategy<Value = Vector3<f64>> {
        (-2.0..2.0f64, -2.0..2.0f64, -2.0..2.0f64).prop_map(|(x, y, z)| Vector3::new(x, y, z))
    }

    proptest! {
        #[test]
        fn shielded_steps_end_outside_every_box(from in v3(), step in v3(), c1 in v3(), c2 in v3()) {
            let boxes = [
                Aabb::new(c1, c1 + Vector3::new(0.5, 0.7, 0.4)),
                Aabb::new(c2, c2 + Vector3::new(0.3, 0.3, 0.9)),
            ];
            prop_assume!(!boxes.iter().any(|b| b.contains(&from)));
            let to = from + step * 0.2;
            let end = shield(from, to, &boxes).unwrap_or(to);
            prop_assert!(!boxes.iter().any(|b| b.contains_strictly(&end)), "{end:?}");
            // never longer than the step asked for, per axis
            for a in 0..3 {
                prop_assert!((end[a] - from[a]).abs() <= (to[a] - from[a]).abs() + 1e-6);
            }
        }
    }
}
