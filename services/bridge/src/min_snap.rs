//! Minimum-snap piecewise polynomials through waypoints (plan-then-fly), as the
//! Crazyflie's high-level commander flies them: degree 7, 8 coefficients per axis.

use nalgebra::{DMatrix, DVector, Vector3};

/// Coefficients per axis and piece (degree 7).
pub const COEFFS: usize = 8;
/// Most pieces one Crazyflie trajectory memory holds (4 KiB / 132 bytes per piece).
pub const MAX_PIECES: usize = 31;

/// One piece: `duration_s` long, per axis x, y, z, yaw the coefficients `c_0..c_7` of
/// `p(t) = Σ c_k t^k` in the piece's local time `t ∈ [0, duration_s]` (m, rad).
#[derive(Debug, Clone, PartialEq)]
pub struct PolyPiece {
    /// Duration, s.
    pub duration_s: f64,
    /// `[x, y, z, yaw]` coefficients, `c_0` first.
    pub coeffs: [[f64; COEFFS]; 4],
}

/// A piecewise polynomial trajectory (Crazyswarm's `uav_trajectory`).
#[derive(Debug, Clone, PartialEq)]
pub struct PiecewisePoly {
    /// The pieces, in flight order.
    pub pieces: Vec<PolyPiece>,
}

/// Why a trajectory could not be made or flown.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TrajectoryError {
    /// Fewer than 2 waypoints.
    #[error("a trajectory needs at least 2 waypoints, got {got}")]
    TooFewWaypoints {
        /// Waypoints given.
        got: usize,
    },
    /// Durations do not match the waypoints (one per gap).
    #[error("{durations} durations for {waypoints} waypoints (need one per gap)")]
    DurationCount {
        /// Durations given.
        durations: usize,
        /// Waypoints given.
        waypoints: usize,
    },
    /// A piece duration is not a positive finite number.
    #[error("piece {piece}: duration {value} s is not > 0")]
    BadDuration {
        /// Piece index.
        piece: usize,
        /// The value.
        value: f64,
    },
    /// A waypoint is NaN or infinite.
    #[error("waypoint {index} is not finite")]
    NonFinite {
        /// Waypoint index.
        index: usize,
    },
    /// The linear system could not be solved.
    #[error("the minimum-snap system is singular ({pieces} pieces)")]
    Singular {
        /// Pieces.
        pieces: usize,
    },
    /// Too many pieces for the Crazyflie's trajectory memory.
    #[error("{pieces} pieces exceed the Crazyflie's trajectory memory ({max}); use longer pieces")]
    TooManyPieces {
        /// Pieces.
        pieces: usize,
        /// The limit, [`MAX_PIECES`].
        max: usize,
    },
    /// The trajectory is faster than a limit.
    #[error(
        "{what} reaches {value:.3} at t = {t_s:.2} s, above the limit {limit:.3}; fly it with timescale >= {timescale:.2}"
    )]
    LimitExceeded {
        /// `"speed (m/s)"` or `"acceleration (m/s²)"`.
        what: &'static str,
        /// The peak, m/s or m/s².
        value: f64,
        /// The limit.
        limit: f64,
        /// When, s from the start.
        t_s: f64,
        /// The smallest `start_trajectory` timescale that respects both limits.
        timescale: f64,
    },
}

/// Peaks of a trajectory (sampled).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Peaks {
    /// Highest speed, m/s, and when (s).
    pub speed_mps: (f64, f64),
    /// Highest acceleration magnitude, m/s², and when (s).
    pub accel_mps2: (f64, f64),
}

/// `d^k/dt^k t^j` = j!/(j-k)! t^(j-k).
fn basis(t: f64, k: usize) -> [f64; COEFFS] {
    let mut row = [0.0; COEFFS];
    for (j, r) in row.iter_mut().enumerate().skip(k) {
        let falling: f64 = ((j - k + 1)..=j).map(|x| x as f64).product();
        *r = falling * t.powi((j - k) as i32);
    }
    row
}

/// The polynomial `c` or its `k`-th derivative at `t`.
pub fn poly_eval(c: &[f64; COEFFS], t: f64, k: usize) -> f64 {
    basis(t, k).iter().zip(c).map(|(b, c)| b * c).sum()
}

/// The minimum-snap trajectory through `waypoints` (m), piece `i` from `waypoints[i]` to
/// `waypoints[i + 1]` in `durations_s[i]` (s), at rest (zero velocity, acceleration and
/// jerk) at both ends; yaw stays 0.
///
/// Minimising ∫ |d⁴p/dt⁴|² over piecewise polynomials with fixed waypoints gives
/// degree-7 pieces whose derivatives 1–6 are continuous at every interior waypoint
/// (the Euler–Lagrange conditions), so the 8 coefficients per piece and axis are the
/// solution of one square linear system (8 · pieces unknowns, nalgebra LU).
///
/// # Example
/// ```
/// use brswarm_bridge::min_snap;
/// use nalgebra::Vector3;
/// let w = [Vector3::new(0.0, 0.0, 0.5), Vector3::new(1.0, 0.0, 0.5), Vector3::new(1.0, 1.0, 0.5)];
/// let traj = min_snap(&w, &[2.0, 2.0]).unwrap();
/// assert!((traj.position(2.0) - w[1]).norm() < 1e-9);
/// assert!(traj.velocity(0.0).norm() < 1e-12);
/// assert_eq!(traj.duration_s(), 4.0);
/// ```
pub fn min_snap(waypoints: &[Vector3<f64>], durations_s: &[f64]) -> Result<PiecewisePoly, TrajectoryError> {
    let m = waypoints.len();
    if m < 2 {
        return Err(TrajectoryError::TooFewWaypoints { got: m });
    }
    let n = m - 1;
    if durations_s.len() != n {
        return Err(TrajectoryError::DurationCount { durations: durations_s.len(), waypoints: m });
    }
    if let Some((piece, &value)) = durations_s.iter().enumerate().find(|(_, d)| !(d.is_finite() && **d > 0.0)) {
        return Err(TrajectoryError::BadDuration { piece, value });
    }
    if let Some(index) = waypoints.iter().position(|w| !w.iter().all(|x| x.is_finite())) {
        return Err(TrajectoryError::NonFinite { index });
    }
    let size = COEFFS * n;
    let mut a = DMatrix::<f64>::zeros(size, size);
    let mut b = DMatrix::<f64>::zeros(size, 3);
    let mut row = 0;
    let put = |a: &mut DMatrix<f64>, piece: usize, coeffs: [f64; COEFFS], sign: f64, r: usize| {
        for (j, c) in coeffs.iter().enumerate() {
            a[(r, piece * COEFFS + j)] += sign * c;
        }
    };
    // Start: position and derivatives 1..3 (at rest).
    for k in 0..4 {
        put(&mut a, 0, basis(0.0, k), 1.0, row);
        if k == 0 {
            for axis in 0..3 {
                b[(row, axis)] = waypoints[0][axis];
            }
        }
        row += 1;
    }
    // End: derivatives 1..3 (the end position is a piece end below).
    for k in 1..4 {
        put(&mut a, n - 1, basis(durations_s[n - 1], k), 1.0, row);
        row += 1;
    }
    for i in 0..n {
        // Piece i ends at waypoint i + 1.
        put(&mut a, i, basis(durations_s[i], 0), 1.0, row);
        for axis in 0..3 {
            b[(row, axis)] = waypoints[i + 1][axis];
        }
        row += 1;
        if i > 0 {
            // Piece i starts at waypoint i.
            put(&mut a, i, basis(0.0, 0), 1.0, row);
            for axis in 0..3 {
                b[(row, axis)] = waypoints[i][axis];
            }
            row += 1;
            // Derivatives 1..6 continuous at the knot.
            for k in 1..=6 {
                put(&mut a, i - 1, basis(durations_s[i - 1], k), 1.0, row);
                put(&mut a, i, basis(0.0, k), -1.0, row);
                row += 1;
            }
        }
    }
    debug_assert_eq!(row, size);
    let x = a.lu().solve(&b).ok_or(TrajectoryError::Singular { pieces: n })?;
    if !x.iter().all(|v| v.is_finite()) {
        return Err(TrajectoryError::Singular { pieces: n });
    }
    let pieces = (0..n)
        .map(|i| {
            let mut coeffs = [[0.0; COEFFS]; 4];
            for (axis, c) in coeffs.iter_mut().enumerate().take(3) {
                for (j, v) in c.iter_mut().enumerate() {
                    *v = x[(i * COEFFS + j, axis)];
                }
            }
            PolyPiece { duration_s: durations_s[i], coeffs }
        })
        .collect();
    let _ = DVector::<f64>::zeros(0);
    Ok(PiecewisePoly { pieces })
}

impl PiecewisePoly {
    /// Total duration, s.
    pub fn duration_s(&self) -> f64 {
        self.pieces.iter().map(|p| p.duration_s).sum()
    }

    /// The piece and local time of `t_s` (clamped into the trajectory).
    fn locate(&self, t_s: f64) -> (&PolyPiece, f64) {
        let mut t = t_s.max(0.0);
        for (i, p) in self.pieces.iter().enumerate() {
            if t <= p.duration_s || i + 1 == self.pieces.len() {
                return (p, t.min(p.duration_s));
            }
            t -= p.duration_s;
        }
        unreachable!("a PiecewisePoly has at least one piece")
    }

    /// The `k`-th derivative of the position at `t_s` (s from the start), m/s^k.
    pub fn derivative(&self, t_s: f64, k: usize) -> Vector3<f64> {
        let (p, t) = self.locate(t_s);
        Vector3::new(poly_eval(&p.coeffs[0], t, k), poly_eval(&p.coeffs[1], t, k), poly_eval(&p.coeffs[2], t, k))
    }

    /// Position at `t_s`, m.
    pub fn position(&self, t_s: f64) -> Vector3<f64> {
        self.derivative(t_s, 0)
    }

    /// Velocity at `t_s`, m/s.
    pub fn velocity(&self, t_s: f64) -> Vector3<f64> {
        self.derivative(t_s, 1)
    }

    /// Peak speed and acceleration, sampled `per_piece` times per piece (and at the ends).
    pub fn peaks(&self, per_piece: usize) -> Peaks {
        let mut peaks = Peaks { speed_mps: (0.0, 0.0), accel_mps2: (0.0, 0.0) };
        let mut t0 = 0.0;
        for p in &self.pieces {
            for s in 0..=per_piece.max(1) {
                let t = p.duration_s * s as f64 / per_piece.max(1) as f64;
                let v = Vector3::new(
                    poly_eval(&p.coeffs[0], t, 1),
                    poly_eval(&p.coeffs[1], t, 1),
                    poly_eval(&p.coeffs[2], t, 1),
                )
                .norm();
                let a = Vector3::new(
                    poly_eval(&p.coeffs[0], t, 2),
                    poly_eval(&p.coeffs[1], t, 2),
                    poly_eval(&p.coeffs[2], t, 2),
                )
                .norm();
                if v > peaks.speed_mps.0 {
                    peaks.speed_mps = (v, t0 + t);
                }
                if a > peaks.accel_mps2.0 {
                    peaks.accel_mps2 = (a, t0 + t);
                }
            }
            t0 += p.duration_s;
        }
        peaks
    }

    /// Checks the sampled peaks (100 samples per piece) against `max_speed_mps` and
    /// `max_accel_mps2`; the error says the smallest timescale that would respect both
    /// (time stretched by s divides speeds by s and accelerations by s²).
    pub fn check_limits(&self, max_speed_mps: f64, max_accel_mps2: f64) -> Result<Peaks, TrajectoryError> {
        let peaks = self.peaks(100);
        let timescale = (peaks.speed_mps.0 / max_speed_mps).max((peaks.accel_mps2.0 / max_accel_mps2).sqrt()).max(1.0);
        if peaks.speed_mps.0 > max_speed_mps {
            return Err(TrajectoryError::LimitExceeded {
                what: "speed (m/s)",
                value: peaks.speed_mps.0,
                limit: max_speed_mps,
                t_s: peaks.speed_mps.1,
                timescale,
            });
        }
        if peaks.accel_mps2.0 > max_accel_mps2 {
            return Err(TrajectoryError::LimitExceeded {
                what: "acceleration (m/s²)",
                value: peaks.accel_mps2.0,
                limit: max_accel_mps2,
                t_s: peaks.accel_mps2.1,
                timescale,
            });
        }
        Ok(peaks)
    }
}

/// Waypoints every `dt_s` (a sim's executed states) thinned to pieces of at least
/// `piece_s` (whole steps; the last piece takes the remainder, merged into the previous
/// one when shorter than half a piece). Returns the kept waypoints and the durations.
pub fn thin_waypoints(points: &[Vector3<f64>], dt_s: f64, piece_s: f64) -> (Vec<Vector3<f64>>, Vec<f64>) {
    let step = ((piece_s / dt_s).ceil() as usize).max(1);
    let mut idx: Vec<usize> = (0..points.len()).step_by(step).collect();
    let last = points.len().saturating_sub(1);
    if idx.last() != Some(&last) {
        if idx.len() >= 2 && last - idx[idx.len() - 1] < step.div_ceil(2) {
            idx.pop();
        }
        idx.push(last);
    }
    let kept = idx.iter().map(|&i| points[i]).collect();
    let durations = idx.windows(2).map(|w| (w[1] - w[0]) as f64 * dt_s).collect();
    (kept, durations)
}

#[cfg(test)]
mod tests;
