//! `/poses` messages to frames: body names as they appear, NaN orientation = position only.

use brswarm_ros2::NamedPoseArray;
use nalgebra::Vector3;

use crate::{BodySample, Frame};

/// Longest plausible delay between a `/poses` header stamp and its arrival, ns (0.5 s):
/// beyond it (or with a stamp in the future) the clocks are not comparable (e.g. the
/// publisher runs on sim time) and the receive time is the capture time.
pub const MAX_STAMP_AGE_NS: u64 = 500_000_000;

/// Turns `motion_capture_tracking_interfaces/NamedPoseArray` messages into [`Frame`]s.
///
/// Bodies are indexed by name in order of first appearance (the message lists only the
/// bodies the mocap tracks now, so a body missing from a message is untracked in that
/// frame). A pose counts as tracked when its position is finite; its orientation is not
/// used (NaN = the mocap tracks position only, as motion_capture_tracking documents).
/// The capture time is the arrival time minus the header stamp's age, when the stamp
/// is a plausible wall-clock time (see [`MAX_STAMP_AGE_NS`]).
///
/// # Example
/// ```
/// use brswarm_mocap::{Frame, PoseNames};
/// use brswarm_ros2::{NamedPose, NamedPoseArray, Pose, Point, Quaternion};
/// let nan = Quaternion { x: f64::NAN, y: f64::NAN, z: f64::NAN, w: f64::NAN };
/// let pose = |name: &str, x| NamedPose {
///     name: name.into(),
///     pose: Pose { position: Point { x, y: 0.0, z: 0.3 }, orientation: nan },
/// };
/// let mut names = PoseNames::default();
/// let mut frame = Frame::default();
/// let msg = NamedPoseArray { poses: vec![pose("cf2", 1.0), pose("cf1", -1.0)], ..Default::default() };
/// names.fill(&msg, 5_000, 0, &mut frame);
/// assert_eq!(names.names(), ["cf2".to_string(), "cf1".to_string()]);
/// assert!(frame.bodies.iter().all(|b| b.tracked)); // NaN orientation: position only
/// assert_eq!(frame.bodies[1].position_m.x, -1.0);
/// ```
#[derive(Debug, Clone, Default)]
pub struct PoseNames {
    names: Vec<String>,
    number: u64,
    rejected: u64,
}

impl PoseNames {
    /// Body names seen so far, by body index.
    pub fn names(&self) -> &[String] {
        &self.names
    }

    /// Poses rejected so far (non-finite positions, empty names).
    pub fn rejected(&self) -> u64 {
        self.rejected
    }

    /// Writes `msg`, received at `recv_mono_ns` (`CLOCK_MONOTONIC`) = `recv_wall_ns`
    /// (ns since the Unix epoch; 0 = unknown), into `frame`.
    pub fn fill(&mut self, msg: &NamedPoseArray, recv_mono_ns: u64, recv_wall_ns: u64, frame: &mut Frame) {
        frame.number = self.number;
        self.number += 1;
        let stamp = msg.header.stamp;
        let stamp_ns = u64::try_from(stamp.sec).ok().map(|s| s * 1_000_000_000 + u64::from(stamp.nanosec));
        let age = stamp_ns.and_then(|s| recv_wall_ns.checked_sub(s)).filter(|a| *a <= MAX_STAMP_AGE_NS);
        frame.capture_mono_ns = recv_mono_ns.saturating_sub(if recv_wall_ns > 0 { age.unwrap_or(0) } else { 0 });
        frame.bodies.clear();
        for pose in &msg.poses {
            if pose.name.is_empty() {
                self.rejected += 1;
                continue;
            }
            let body = match self.names.iter().position(|n| *n == pose.name) {
                Some(i) => i,
                None => {
                    self.names.push(pose.name.clone());
                    self.names.len() - 1
                }
            };
            let p = Vector3::new(pose.pose.position.x, pose.pose.position.y, pose.pose.position.z);
            let tracked = p.iter().all(|x| x.is_finite());
            if !tracked {
                self.rejected += 1;
            }
            frame.bodies.push(BodySample { body, position_m: if tracked { p } else { Vector3::zeros() }, tracked });
        }
    }
}

#[cfg(test)]
mod tests {
    use brswarm_ros2::{Header, NamedPose, Point, Pose, Time};

    use super::*;

    fn msg(stamp_ns: u64, poses: &[(&str, [f64; 3])]) -> NamedPoseArray {
        NamedPoseArray {
            header: Header {
                stamp: Time { sec: (stamp_ns / 1_000_000_000) as i32, nanosec: (stamp_ns % 1_000_000_000) as u32 },
                frame_id: "world".into(),
            },
            poses: poses
                .iter()
                .map(|(n, p)| NamedPose {
                    name: n.to_string(),
                    pose: Pose { position: Point { x: p[0], y: p[1], z: p[2] }, ..Pose::default() },
                })
                .collect(),
        }
    }

    #[test]
    fn names_stay_put_missing_bodies_are_left_out_and_bad_positions_untracked() {
        let mut n = PoseNames::default();
        let mut f = Frame::default();
        n.fill(&msg(0, &[("cf1", [1.0, 2.0, 3.0]), ("cf2", [0.0; 3])]), 10, 0, &mut f);
        n.fill(&msg(0, &[("cf3", [f64::NAN, 0.0, 0.0]), ("cf2", [4.0, 5.0, 6.0]), ("", [0.0; 3])]), 20, 0, &mut f);
        assert_eq!(n.names(), ["cf1", "cf2", "cf3"]);
        assert_eq!(f.number, 1);
        assert_eq!(f.bodies.len(), 2);
        assert_eq!((f.bodies[0].body, f.bodies[0].tracked), (2, false));
        assert_eq!((f.bodies[1].body, f.bodies[1].tracked), (1, true));
        assert_eq!(f.bodies[1].position_m, Vector3::new(4.0, 5.0, 6.0));
        assert_eq!(n.rejected(), 2);
    }

    #[test]
    fn a_plausible_stamp_removes_the_latency_an_implausible_one_is_ignored() {
        let mut n = PoseNames::default();
        let mut f = Frame::default();
        let wall = 1_700_000_000_000_000_000u64;
        n.fill(&msg(wall - 3_000_000, &[]), 1_000_000_000, wall, &mut f);
        assert_eq!(f.capture_mono_ns, 997_000_000, "3 ms old");
        n.fill(&msg(wall + 3_000_000, &[]), 1_000_000_000, wall, &mut f);
        assert_eq!(f.capture_mono_ns, 1_000_000_000, "a stamp from the future");
        n.fill(&msg(12_000_000_000, &[]), 1_000_000_000, wall, &mut f);
        assert_eq!(f.capture_mono_ns, 1_000_000_000, "sim time");
    }
}
