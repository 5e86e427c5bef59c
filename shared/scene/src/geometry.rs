//! Scene primitives in the `world` frame (metres).

use brswarm_game::Aabb;
use foxglove::messages::{
    Color, CubePrimitive, LinePrimitive, Point3, Pose, Quaternion, SpherePrimitive, Vector3, line_primitive,
};

/// A point from `[x, y, z]` metres.
pub(crate) fn point(p: [f64; 3]) -> Point3 {
    Point3 { x: p[0], y: p[1], z: p[2] }
}

/// The pose at `p` with identity orientation.
pub(crate) fn pose_at(p: [f64; 3]) -> Pose {
    Pose {
        position: Some(Vector3 { x: p[0], y: p[1], z: p[2] }),
        orientation: Some(Quaternion { x: 0.0, y: 0.0, z: 0.0, w: 1.0 }),
    }
}

/// A cube centred at `centre` with edge lengths `size` (m).
pub(crate) fn cube(centre: [f64; 3], size: [f64; 3], color: Color) -> CubePrimitive {
    CubePrimitive {
        pose: Some(pose_at(centre)),
        size: Some(Vector3 { x: size[0], y: size[1], z: size[2] }),
        color: Some(color),
    }
}

/// The solid cube of an axis-aligned box.
pub(crate) fn box_cube(b: &Aabb, color: Color) -> CubePrimitive {
    let c = (b.min + b.max) / 2.0;
    let s = b.max - b.min;
    cube([c.x, c.y, c.z], [s.x, s.y, s.z], color)
}

/// A sphere of `diameter` (m) at `centre`.
pub(crate) fn sphere(centre: [f64; 3], diameter: f64, color: Color) -> SpherePrimitive {
    SpherePrimitive {
        pose: Some(pose_at(centre)),
        size: Some(Vector3 { x: diameter, y: diameter, z: diameter }),
        color: Some(color),
    }
}

/// A polyline through `points`, `thickness` in pixels (scale invariant).
pub(crate) fn strip(points: impl IntoIterator<Item = [f64; 3]>, thickness: f64, color: Color) -> LinePrimitive {
    LinePrimitive {
        r#type: line_primitive::Type::LineStrip as i32,
        pose: Some(pose_at([0.0; 3])),
        thickness,
        scale_invariant: true,
        points: points.into_iter().map(point).collect(),
        color: Some(color),
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

/// The 12 edges of a box as a line list.
pub(crate) fn box_edges(b: &Aabb, thickness: f64, color: Color) -> LinePrimitive {
    let (lo, hi) = (b.min, b.max);
    let corner = |i: usize| {
        [
            if i & 1 == 0 { lo.x } else { hi.x },
            if i & 2 == 0 { lo.y } else { hi.y },
            if i & 4 == 0 { lo.z } else { hi.z },
        ]
    };
    let mut points = Vec::with_capacity(24);
    for i in 0..8usize {
        for bit in [1usize, 2, 4] {
            if i & bit == 0 {
                points.push(point(corner(i)));
                points.push(point(corner(i | bit)));
            }
        }
    }
    LinePrimitive {
        r#type: line_primitive::Type::LineList as i32,
        pose: Some(pose_at([0.0; 3])),
        thickness,
        scale_invariant: true,
        points,
        color: Some(color),
        colors: Vec::new(),
        indices: Vec::new(),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn unit_box() -> Aabb {
        Aabb::new([0.0, 0.0, 0.0].into(), [1.0, 2.0, 3.0].into())
    }

    #[test]
    fn a_box_has_twelve_distinct_edges_of_the_right_lengths() {
        let e = box_edges(&unit_box(), 1.0, crate::color::grey(0.5, 1.0));
        assert_eq!(e.points.len(), 24);
        let mut lengths: Vec<f64> = e
            .points
            .chunks(2)
            .map(|p| ((p[0].x - p[1].x).powi(2) + (p[0].y - p[1].y).powi(2) + (p[0].z - p[1].z).powi(2)).sqrt())
            .collect();
        lengths.sort_by(f64::total_cmp);
        assert_eq!(lengths, [1.0, 1.0, 1.0, 1.0, 2.0, 2.0, 2.0, 2.0, 3.0, 3.0, 3.0, 3.0]);
    }
}
