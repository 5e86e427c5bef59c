"""The Crazyflie firmware's high-level planner, in Python (no DDS, no I/O).

A transcription of what crazyflie-firmware 2025.02 does in `src/modules/src/planner.c`
and `src/modules/src/pptraj.c` (the parts the Crazyswarm2 services reach), for the
firmware-faithful stand-in (`crazyflie_model.py`):

- `takeoff` / `land` plan one 7th-order polynomial piece ("no jerk": position, velocity,
  acceleration and jerk fixed at both ends) from the planner's current position at rest
  to the same x, y at `height` at rest, over `duration`. `takeoff` is refused unless the
  planner is idle (`plan_takeoff` returns 1); `land` is refused only while landing.
- `go_to` plans one such piece from the current goal (position, velocity, acceleration;
  from the drone's state when the planner is idle) to `goal` at rest; `relative` adds the
  start position.
- trajectories are the uploaded pieces (8 coefficients per axis, local piece time),
  `timescale` stretches time (2 = half speed, `poly4d_stretchtime`), `reversed` flies
  them backwards, `relative` shifts them so they start at the current position.
- A landing, once its duration has passed, leaves the planner idle: the high-level
  commander then gives the null setpoint (motors off). Every other plan holds its last
  point (velocity and acceleration zero) until the next command.

Yaw is not modelled (always 0). Units: m, s, m/s, m/s^2.
"""

IDLE = "idle"
FLYING = "flying"
LANDING = "landing"

# Firmware limits: TRAJECTORY_MEMORY_SIZE 4096 B holds 31 poly4d pieces.
MAX_PIECES = 31
# A plan shorter than this is stretched to it (the firmware divides by the duration).
MIN_DURATION_S = 1e-3


def _solve(a, b):
    """x with a x = b (Gaussian elimination, partial pivoting; `a` is small and regular)."""
    n = len(b)
    m = [row[:] + [b[i]] for i, row in enumerate(a)]
    for col in range(n):
        piv = max(range(col, n), key=lambda r: abs(m[r][col]))
        m[col], m[piv] = m[piv], m[col]
        for r in range(col + 1, n):
            f = m[r][col] / m[col][col]
            for c in range(col, n + 1):
                m[r][c] -= f * m[col][c]
    x = [0.0] * n
    for r in range(n - 1, -1, -1):
        x[r] = (m[r][n] - sum(m[r][c] * x[c] for c in range(r + 1, n))) / m[r][r]
    return x


def _falling(i, k):
    """i (i-1) ... (i-k+1): the factor of t^(i-k) in the k-th derivative of t^i."""
    out = 1
    for j in range(k):
        out *= i - j
    return out


def no_jerk_piece(duration, p0, v0, a0, p1, v1, a1):
    """The 8 coefficients (local time, c_0 first) of the 7th-order polynomial from
    (p0, v0, a0, jerk 0) at t = 0 to (p1, v1, a1, jerk 0) at t = `duration` (one axis),
    as `piecewise_plan_7th_order_no_jerk` plans it."""
    t = max(duration, MIN_DURATION_S)
    # In normalised time s = t / T: derivatives scale by T^k.
    c = [p0, v0 * t, a0 * t * t / 2.0, 0.0]
    targets = [p1, v1 * t, a1 * t * t, 0.0]
    rows, rhs = [], []
    for k in range(4):
        rows.append([float(_falling(i, k)) for i in range(4, 8)])
        rhs.append(targets[k] - sum(_falling(i, k) * c[i] for i in range(k, 4)))
    c += _solve(rows, rhs)
    return [ci / t**i for i, ci in enumerate(c)]


def poly_eval(coeffs, t):
    """(position, velocity, acceleration) of one axis' polynomial at local time `t`."""
    p = v = a = 0.0
    for i, c in enumerate(coeffs):
        p += c * t**i
        if i >= 1:
            v += i * c * t ** (i - 1)
        if i >= 2:
            a += i * (i - 1) * c * t ** (i - 2)
    return p, v, a


class Piece:
    """One poly4d piece: `duration` (s) and 8 coefficients per axis (x, y, z; yaw ignored)."""

    def __init__(self, duration, px, py, pz):
        if not (duration > 0.0):
            raise ValueError(f"piece duration {duration} s: must be > 0")
        for axis in (px, py, pz):
            if len(axis) != 8:
                raise ValueError(f"a piece needs 8 coefficients per axis, got {len(axis)}")
        self.duration = float(duration)
        self.axes = ([float(c) for c in px], [float(c) for c in py], [float(c) for c in pz])

    def eval(self, t, stretch):
        """(pos, vel, acc) at local time `t` of the piece stretched by `stretch`."""
        u = t / stretch
        out = [poly_eval(axis, u) for axis in self.axes]
        return (
            [o[0] for o in out],
            [o[1] / stretch for o in out],
            [o[2] / stretch**2 for o in out],
        )


class Trajectory:
    """Pieces flown from `t_begin` (s), time stretched by `timescale`, maybe `reversed`,
    positions shifted by `shift` (m)."""

    def __init__(self, pieces, t_begin, timescale=1.0, reversed_=False, shift=(0.0, 0.0, 0.0)):
        if not pieces:
            raise ValueError("a trajectory needs at least one piece")
        if not (timescale > 0.0):
            raise ValueError(f"timescale {timescale}: must be > 0")
        self.pieces = pieces
        self.t_begin = t_begin
        self.timescale = timescale
        self.reversed = reversed_
        self.shift = list(shift)

    def total_s(self):
        """How long it is flown, s."""
        return sum(p.duration for p in self.pieces) * self.timescale

    def finished(self, t):
        return t - self.t_begin >= self.total_s()

    def eval(self, t):
        """(pos, vel, acc) at time `t`; after the end its last point at rest."""
        s = self.timescale
        tau = max(0.0, t - self.t_begin)
        order = list(reversed(self.pieces)) if self.reversed else self.pieces
        for piece in order:
            span = piece.duration * s
            if tau <= span:
                if self.reversed:
                    p, v, a = piece.eval(span - tau, s)
                    v = [-x for x in v]
                else:
                    p, v, a = piece.eval(tau, s)
                return [pi + si for pi, si in zip(p, self.shift)], v, a
            tau -= span
        end = order[-1]
        p, _, _ = end.eval(0.0 if self.reversed else end.duration * s, s)
        return [pi + si for pi, si in zip(p, self.shift)], [0.0] * 3, [0.0] * 3


def _one_piece(duration, t, p0, v0, a0, p1):
    d = max(duration, MIN_DURATION_S)
    axes = [no_jerk_piece(d, p0[k], v0[k], a0[k], p1[k], 0.0, 0.0) for k in range(3)]
    return Trajectory([Piece(d, *axes)], t)


class Planner:
    """The high-level planner of one drone (`struct planner`): idle, flying or landing."""

    def __init__(self):
        self.state = IDLE
        self.trajectory = None

    def stop(self):
        """`plan_stop`: idle (a low-level setpoint does this, `crtpCommanderHighLevelStop`)."""
        self.state = IDLE

    def current_goal(self, t):
        """`plan_current_goal`: (pos, vel, acc) or None when idle; a finished landing
        makes the planner idle (this call still returns its last point)."""
        if self.state == LANDING and self.trajectory.finished(t):
            self.state = IDLE
            return self.trajectory.eval(t)
        if self.state in (FLYING, LANDING):
            return self.trajectory.eval(t)
        return None

    def takeoff(self, t, pos, height, duration):
        """`plan_takeoff` from `pos` (at rest) to `height` (m, absolute). False: refused
        (the planner is not idle)."""
        if self.state != IDLE:
            return False
        self.trajectory = _one_piece(duration, t, pos, [0.0] * 3, [0.0] * 3, [pos[0], pos[1], height])
        self.state = FLYING
        return True

    def land(self, t, pos, height, duration):
        """`plan_land` from `pos` (at rest) down to `height` (m, absolute). False: refused
        (already landing)."""
        if self.state == LANDING:
            return False
        self.trajectory = _one_piece(duration, t, pos, [0.0] * 3, [0.0] * 3, [pos[0], pos[1], height])
        self.state = LANDING
        return True

    def go_to(self, t, relative, goal, duration, idle_pos, idle_vel):
        """`go_to` (`plan_go_to` / `plan_go_to_from`): from the current goal, or from
        (`idle_pos`, `idle_vel`, acceleration 0) when idle, to `goal` (m; added to the
        start with `relative`) at rest."""
        ev = self.current_goal(t) if self.state != IDLE else None
        if ev is None:
            ev = (list(idle_pos), list(idle_vel), [0.0] * 3)
        p0, v0, a0 = ev
        target = [g + (p0[k] if relative else 0.0) for k, g in enumerate(goal)]
        self.trajectory = _one_piece(duration, t, p0, v0, a0, target)
        self.state = FLYING
        return True

    def start_trajectory(self, t, pieces, timescale, reversed_, relative, start_from):
        """`plan_start_trajectory`: fly `pieces` from now; `relative` shifts them so they
        start at `start_from` (m)."""
        traj = Trajectory(pieces, t, timescale, reversed_)
        if relative:
            p0, _, _ = traj.eval(t)
            traj.shift = [s - p for s, p in zip(start_from, p0)]
        self.trajectory = traj
        self.state = FLYING
        return True
