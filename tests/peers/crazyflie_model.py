"""One simulated Crazyflie as its firmware behaves behind Crazyswarm2 (no DDS, no I/O).

The firmware facts, each from crazyflie-firmware 2025.02 (`src/modules/src/...`):

- **Commander priorities** (`commander.c`, `commander.h`): a low-level setpoint
  (`cmd_full_state`, priority CRTP = 2) always wins and stops the high-level planner
  (`crtpCommanderHighLevelStop`); the high-level commander's setpoints (priority 1) count
  only once `notify_setpoints_stop` relaxed the priority to 1 (`commanderRelaxPriority`).
  Its `remain_valid_millisecs` is ignored ("an artifact of the old pull-based high-level
  commander architecture", `crtp_commander.c`): from the notify on, the high-level
  commander is in charge, and while its planner is idle (stopped by the stream) it gives
  the **null setpoint, motors off**, until the next high-level command (`go_to`, `land`,
  `takeoff`, trajectory). A high-level command sent while the stream still has priority
  is planned but not flown (its setpoints lose to the stale stream).
- **Supervisor** (`supervisor.c`, `supervisor_state_machine.c`): a flying drone whose
  active setpoint is older than `COMMANDER_WDT_TIMEOUT_STABILIZE` = 500 ms levels out
  (`supervisorStateWarningLevelOut`: x/y control off, roll = pitch = 0, so it slides on
  with the velocity it had; "Keep Z as it is": z keeps following the last setpoint's z
  fields); older than `COMMANDER_WDT_TIMEOUT_SHUTDOWN` = 2000 ms: motors off (free
  fall) and **locked** (`supervisorStateExceptFreeFall` -> `Locked`, reboot required). A
  new setpoint within 0.5–2 s ends the level-out. The high-level commander refreshes
  its setpoint every tick (100 Hz), so it is never subject to the watchdog. A drone on
  the floor auto-arms: a full-state setpoint lifts it (`AUTO_ARMING`, `ReadyToFly` ->
  `Flying`).
- **Emergency** (Crazyswarm2's `emergency` -> `emergencyStop` -> the
  `SUPERVISOR_CB_EMERGENCY_STOP` condition): motors off, locked; every later command is
  ignored (`crtpCommanderBlock`, `EBUSY`).
- **Group masks** (`crtp_commander_high_level.c`, `isInGroup`): a high-level command
  is obeyed when its mask is 0 (all) or shares a bit with the drone's `group_mask`
  (default 0: in no group). `notify_setpoints_stop` and low-level setpoints have no
  group.
- **Battery** (`hal/src/pm_stm32f4.c`, `platform_defaults_cf2.h`): the firmware's
  `LiPoTypicalChargeCurve` (3.00 V empty ... 4.10 V at 90 %, 4.2 V full); below
  `DEFAULT_BAT_LOW_VOLTAGE` = 3.2 V for 5 s the power state is LOW_POWER, below
  `DEFAULT_BAT_CRITICAL_LOW_VOLTAGE` = 3.0 V for another 5 s the system shuts down
  (motors off: it falls). Our drain: full to empty in `drain_s` of motor time (default
  420 s: Bitcraze's 7 min flight time of the Crazyflie 2.1 with its 250 mAh battery),
  0.25 V sag while the motors run (our estimate), no drain with the motors off.

What is ours, not the firmware's: the flight dynamics. A position/velocity controller
with feed-forward (Mellinger/PID in spirit): commanded acceleration = a_ref +
kp (p_ref - p) + kd (v_ref - v), kp = OMEGA^2, kd = 2 ZETA OMEGA (OMEGA = 12 rad/s,
critically damped: a step's 63 % in ~0.18 s), horizontal acceleration limited to
A_MAX_XY, vertical to [-g, A_MAX_UP], reached through a first-order lag of TAU_ACT (the
attitude loop). Motors off: free fall (gravity only, no drag). The floor stops a drone
(velocity 0, no bounce); a touch-down is an event with its vertical speed. Yaw, drag,
ground effect, the estimator (we fly on the true state, or a drifting one with
`drift_m_s`), the tumble check, the pre-flight and landing timeouts (no effect with auto
arming) are not modelled.
"""

import math

from crazyflie_planner import MAX_PIECES, Piece, Planner

G = 9.81
OMEGA = 12.0  # rad/s
ZETA = 1.0
KP = OMEGA * OMEGA
KD = 2.0 * ZETA * OMEGA
A_MAX_XY = 0.8 * G  # m/s^2 (a ~39 degree tilt)
A_MAX_UP = 0.9 * G  # m/s^2 above hover (thrust-to-weight ~1.9)
TAU_ACT = 0.03  # s

WDT_LEVEL_OUT_S = 0.5  # COMMANDER_WDT_TIMEOUT_STABILIZE
WDT_SHUTDOWN_S = 2.0  # COMMANDER_WDT_TIMEOUT_SHUTDOWN
IS_FLYING_HYSTERESIS_S = 2.0  # IS_FLYING_HYSTERESIS_THRESHOLD

PRIORITY_DISABLE = 0
PRIORITY_HIGHLEVEL = 1
PRIORITY_CRTP = 2

# LiPoTypicalChargeCurve (pm_stm32f4.c): volts at 0 %, 10 %, ... 90 %; 4.2 V at 100 %.
CHARGE_CURVE_V = [3.00, 3.78, 3.83, 3.87, 3.89, 3.92, 3.96, 4.00, 4.04, 4.10, 4.20]
BAT_LOW_V = 3.2
BAT_CRITICAL_V = 3.0
BAT_LOW_FOR_S = 5.0
SAG_V = 0.25
DRAIN_S = 420.0

PM_BATTERY = 0
PM_LOW_POWER = 3
PM_SHUTDOWN = 4

# Status.supervisor_info bits (crazyflie_interfaces/msg/Status.msg, supervisor.c)
CAN_BE_ARMED, IS_ARMED, AUTO_ARM, CAN_FLY, IS_FLYING, IS_TUMBLED, IS_LOCKED = 1, 2, 4, 8, 16, 32, 64

# Truth modes
FLOOR = "floor"
LOW_LEVEL = "low-level"
HIGH_LEVEL = "high-level"
LEVEL_OUT = "level-out"
FREE_FALL = "free-fall"
EMERGENCY = "emergency"
LANDED = "landed"

AIRBORNE_ABOVE_M = 0.005


def charge_to_volts(soc):
    """Resting voltage at state of charge `soc` (0..1) on the firmware's curve."""
    x = min(max(soc, 0.0), 1.0) * 10.0
    i = min(int(x), 9)
    return CHARGE_CURVE_V[i] + (CHARGE_CURVE_V[i + 1] - CHARGE_CURVE_V[i]) * (x - i)


def volts_to_charge(volts):
    """The state of charge (0..1) whose resting voltage is `volts` (clamped)."""
    if volts <= CHARGE_CURVE_V[0]:
        return 0.0
    for i in range(10):
        lo, hi = CHARGE_CURVE_V[i], CHARGE_CURVE_V[i + 1]
        if volts <= hi:
            return (i + (volts - lo) / (hi - lo)) / 10.0
    return 1.0


def in_group(mask, group_mask):
    """`isInGroup`: mask 0 is every drone, else a shared bit."""
    return mask == 0 or (mask & group_mask) != 0


class Crazyflie:
    """One drone at `pos` (m) on the floor at `floor_z` (m), in group `group_mask`, its
    battery at `battery_v` (resting volts), draining full to empty in `drain_s` of motor
    time; `drift_m_s` (m/s per axis) makes its own position estimate drift from the truth
    once it flies (it tracks its setpoints with the drifted estimate)."""

    def __init__(self, name, pos, floor_z=0.0, group_mask=0, battery_v=4.2, drain_s=DRAIN_S, drift_m_s=(0.0, 0.0, 0.0)):
        self.name = name
        self.p = [float(pos[0]), float(pos[1]), max(float(pos[2]), floor_z)]
        self.v = [0.0, 0.0, 0.0]
        self.a = [0.0, 0.0, 0.0]
        self.floor_z = floor_z
        self.group_mask = group_mask
        self.charge = volts_to_charge(battery_v)
        self.drain_s = drain_s
        self.drift = list(drift_m_s)
        self.bias = [0.0, 0.0, 0.0]
        self.planner = Planner()
        self.priority = PRIORITY_DISABLE
        # The commander's active setpoint: None = null setpoint (motors off), else
        # (pos, vel, acc); and when it was set.
        self.setpoint = None
        self.setpoint_t = 0.0
        self.hl_pos = list(self.p)
        self.hl_vel = [0.0, 0.0, 0.0]
        self.locked = None  # why: "emergency", "watchdog", "battery"
        self.level_out = False
        self.motors = False
        self.last_thrust_t = None
        self.landing_done = False
        self.airborne = False
        self.mode = FLOOR
        self.pm_state = PM_BATTERY
        self.low_since = None
        self.critical_since = None
        self.memory = [None] * MAX_PIECES
        self.trajectories = {}
        self.events = []  # (kind, fields) since the last step's caller took them
        self.rx = 0  # packets the drone received (setpoints and commands)

    # ---- commands (what Crazyswarm2 sends over the radio), `t` = the stand-in clock, s ----
    def full_state(self, t, pos, vel, acc):
        """A `cmd_full_state` setpoint (low-level, priority CRTP)."""
        self.rx += 1
        if self.locked:
            return "locked"
        self.setpoint = (list(pos), list(vel), list(acc))
        self.setpoint_t = t
        self.priority = PRIORITY_CRTP
        self.planner.stop()
        self.landing_done = False
        return "ok"

    def notify_setpoints_stop(self, t, remain_valid_ms=0):
        """`notify_setpoints_stop`: the high-level commander takes over (the remaining
        validity is ignored, as in the firmware)."""
        self.rx += 1
        self.hl_pos, self.hl_vel = list(self.p), list(self.v)  # crtpCommanderHighLevelTellState
        self.priority = PRIORITY_HIGHLEVEL
        return "ok"

    def _hl_check(self, mask):
        self.rx += 1
        if self.locked:
            return "locked"
        if not in_group(mask, self.group_mask):
            return "not-in-group"
        return None

    def takeoff(self, t, mask, height, duration):
        why = self._hl_check(mask)
        if why:
            return why
        if not self.planner.takeoff(t, self.hl_pos, height, duration):
            return "refused: planner not idle"
        self.landing_done = False
        return "ok"

    def land(self, t, mask, height, duration):
        why = self._hl_check(mask)
        if why:
            return why
        if not self.planner.land(t, self.hl_pos, height, duration):
            return "refused: already landing"
        return "ok"

    def go_to(self, t, mask, relative, goal, duration):
        why = self._hl_check(mask)
        if why:
            return why
        self.planner.go_to(t, relative, goal, duration, self.hl_pos, self.hl_vel)
        self.landing_done = False
        return "ok"

    def upload_trajectory(self, trajectory_id, piece_offset, pieces):
        """`pieces`: [(duration_s, poly_x, poly_y, poly_z)] written at `piece_offset`; the
        trajectory `trajectory_id` is those pieces. Error text on a bad upload."""
        self.rx += 1
        if piece_offset + len(pieces) > MAX_PIECES:
            return f"refused: {piece_offset + len(pieces)} pieces > the firmware's {MAX_PIECES}"
        try:
            made = [Piece(d, px, py, pz) for d, px, py, pz in pieces]
        except ValueError as e:
            return f"refused: {e}"
        for i, p in enumerate(made):
            self.memory[piece_offset + i] = p
        self.trajectories[trajectory_id] = (piece_offset, len(made))
        return "ok"

    def start_trajectory(self, t, mask, trajectory_id, timescale, reversed_, relative):
        why = self._hl_check(mask)
        if why:
            return why
        if trajectory_id not in self.trajectories:
            return "refused: no such trajectory"
        off, n = self.trajectories[trajectory_id]
        pieces = self.memory[off : off + n]
        if not pieces or any(p is None for p in pieces) or not (timescale > 0):
            return "refused: bad trajectory"
        self.planner.start_trajectory(t, pieces, timescale, reversed_, relative, self.hl_pos)
        self.landing_done = False
        return "ok"

    def emergency(self, t):
        self.rx += 1
        self._lock("emergency")
        return "ok"

    # ---- state ----
    def _lock(self, why):
        if not self.locked:
            self.locked = why
            self.planner.stop()
            self.setpoint = None
            self.events.append(("locked", {"why": why}))

    def battery_v(self):
        """The voltage the drone reports, V (resting minus the sag while flying)."""
        return charge_to_volts(self.charge) - (SAG_V if self.motors else 0.0)

    def supervisor_flying(self, t):
        return self.last_thrust_t is not None and t - self.last_thrust_t < IS_FLYING_HYSTERESIS_S

    def supervisor_info(self, t):
        if self.locked:
            return AUTO_ARM | IS_LOCKED
        bits = CAN_BE_ARMED | IS_ARMED | AUTO_ARM | CAN_FLY
        return bits | (IS_FLYING if self.supervisor_flying(t) else 0)

    def external_position(self, pos):
        """An external position for the estimator (the server's `/poses`, sent over the
        radio as external position): the estimate follows it, any drift is corrected."""
        self.bias = [pos[k] - self.p[k] for k in range(3)]

    def on_floor(self):
        return self.p[2] <= self.floor_z + 1e-9

    def _mode(self):
        if self.locked == "emergency":
            return EMERGENCY
        if self.locked:
            return FREE_FALL
        if self.setpoint is None:
            if self.landing_done:
                return LANDED
            return FLOOR if self.on_floor() and not self.airborne else FREE_FALL
        if self.level_out:
            return LEVEL_OUT
        return LOW_LEVEL if self.priority == PRIORITY_CRTP else HIGH_LEVEL

    def step(self, t, dt):
        """Advances the drone from `t - dt` to `t` (s). Mode changes and touch-downs go
        to `events`."""
        # High-level commander tick (stabilizer.c: before the commander's setpoint is read)
        was_landing = self.planner.state == "landing"
        ev = self.planner.current_goal(t)
        if self.planner.state == "idle":
            if was_landing:
                self.landing_done = True
            self.hl_pos, self.hl_vel = list(self.p), list(self.v)
            hl = None
        else:
            hl = ev
            self.hl_pos, self.hl_vel = list(ev[0]), list(ev[1])
        if not self.locked and self.priority <= PRIORITY_HIGHLEVEL:
            # commanderSetSetpoint(.., HIGHLEVEL): the plan's point, or the null setpoint
            # of an idle planner (motors off)
            self.setpoint = hl
            self.setpoint_t = t
            self.priority = PRIORITY_HIGHLEVEL
        # Supervisor: the watchdog applies while flying
        self.level_out = False
        if not self.locked and self.setpoint is not None and self.supervisor_flying(t):
            age = t - self.setpoint_t
            if age > WDT_SHUTDOWN_S:
                self._lock("watchdog")
            elif age > WDT_LEVEL_OUT_S:
                self.level_out = True
        self._battery(t, dt)
        # Controller
        self.motors = self.setpoint is not None and not self.locked
        if self.motors:
            rp, rv, ra = self.setpoint
            est = [self.p[k] + self.bias[k] for k in range(3)]
            cmd = [ra[k] + KP * (rp[k] - est[k]) + KD * (rv[k] - self.v[k]) for k in range(3)]
            if self.level_out:
                cmd[0] = cmd[1] = 0.0
            h = math.hypot(cmd[0], cmd[1])
            if h > A_MAX_XY:
                cmd[0] *= A_MAX_XY / h
                cmd[1] *= A_MAX_XY / h
            cmd[2] = min(max(cmd[2], -G), A_MAX_UP)
            k = min(1.0, dt / TAU_ACT)
            self.a = [self.a[i] + (cmd[i] - self.a[i]) * k for i in range(3)]
            if self.level_out:
                self.a[0] = self.a[1] = 0.0
            self.last_thrust_t = t
        else:
            self.a = [0.0, 0.0, -G]
        for i in range(3):
            self.v[i] += self.a[i] * dt
            self.p[i] += self.v[i] * dt
        if self.airborne or self.motors:
            self.bias = [b + d * dt for b, d in zip(self.bias, self.drift)]
        # The floor
        if self.p[2] <= self.floor_z:
            if self.airborne:
                self.events.append(("touchdown", {"vz": round(self.v[2], 4), "mode": self._mode()}))
                self.airborne = False
            self.p[2] = self.floor_z
            self.v = [0.0, 0.0, 0.0]
            if self.a[2] < 0:
                self.a = [0.0, 0.0, 0.0]
        elif self.p[2] > self.floor_z + AIRBORNE_ABOVE_M:
            self.airborne = True
        mode = self._mode()
        if mode != self.mode:
            fields = {"mode": mode, "from": self.mode}
            if mode == FREE_FALL:
                # locked (watchdog, battery) or the high-level commander idle after a
                # notify_setpoints_stop, waiting for its next command
                fields["cause"] = self.locked or "hl-idle"
            self.events.append(("mode", fields))
            self.mode = mode

    def _battery(self, t, dt):
        if self.motors:
            self.charge = max(0.0, self.charge - dt / self.drain_s)
        v = self.battery_v()
        if v < BAT_LOW_V:
            self.low_since = t if self.low_since is None else self.low_since
        else:
            self.low_since = None
        if v < BAT_CRITICAL_V:
            self.critical_since = t if self.critical_since is None else self.critical_since
        else:
            self.critical_since = None
        if self.pm_state == PM_BATTERY and self.low_since is not None and t - self.low_since > BAT_LOW_FOR_S:
            self.pm_state = PM_LOW_POWER
            self.events.append(("battery", {"pm_state": "low-power", "volts": round(v, 3)}))
        if self.pm_state == PM_LOW_POWER and self.critical_since is not None and t - self.critical_since > BAT_LOW_FOR_S:
            self.pm_state = PM_SHUTDOWN
            self.events.append(("battery", {"pm_state": "shutdown", "volts": round(v, 3)}))
            self._lock("battery")

    def take_events(self):
        out, self.events = self.events, []
        return out
