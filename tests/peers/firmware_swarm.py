"""The drones behind the Crazyswarm2 stand-in's `--firmware` mode (no DDS here).

One `crazyflie_model.Crazyflie` per robot, integrated in fixed steps of `STEP_S` on the
stand-in's clock (s since its log opened), the Crazyswarm2 requests mapped onto the
firmware's commands as `crazyflie_server` (cpp) sends them, and the truth log: JSON
lines with every robot's true position, velocity and mode at `TRUTH_HZ`
(`"kind": "truth"`), one `"kind": "mode"` line at each mode change, one
`"kind": "touchdown"` line (vertical speed `vz`, m/s, and the mode it touched down in)
at every touch-down, `"locked"` and `"battery"` lines, and one `"kind": "command"` line
per command a drone got (with what the firmware made of it: `ok`, `not-in-group`,
`locked`, `refused: ...`).

How requests map (Crazyswarm2 `crazyflie_server.cpp`, crazyflie_cpp's broadcaster):
`/<name>/...` goes to that drone, `/all/...` to every drone; each high-level command
carries its group mask and the firmware decides (`crazyflie_model.in_group`).
`/all/go_to` and `/all/start_trajectory` are always relative (the broadcaster sends
`relative = true` whatever the request says). `/all/emergency` and `/<name>/emergency`
lock the drones.
"""

import json

from crazyflie_model import Crazyflie

STEP_S = 0.005  # s: 200 Hz physics (the firmware's high-level commander runs at 100 Hz)
TRUTH_HZ = 50.0


def seconds(d):
    """A builtin_interfaces Duration (as a dict) in s."""
    return d["sec"] + d["nanosec"] * 1e-9


class FirmwareSwarm:
    """`robots`: [(name, initial position m)]; `groups`, `battery_v`, `drain_s`, `drift`:
    dicts by robot name; `truth`: a file path (None: no truth log)."""

    def __init__(self, robots, truth, floor_z=0.0, groups=None, battery_v=None, drain_s=None, drift=None):
        groups, battery_v, drain_s, drift = groups or {}, battery_v or {}, drain_s or {}, drift or {}
        self.drones = {}
        for name, pos in robots:
            kw = {}
            if name in battery_v:
                kw["battery_v"] = battery_v[name]
            if name in drain_s:
                kw["drain_s"] = drain_s[name]
            if name in drift:
                kw["drift_m_s"] = drift[name]
            self.drones[name] = Crazyflie(name, pos, floor_z=floor_z, group_mask=groups.get(name, 0), **kw)
        self.t = 0.0
        self.next_truth = 0.0
        self.file = open(truth, "w", buffering=1) if truth else None

    def emit(self, **kv):
        if self.file:
            kv.setdefault("t", round(self.t, 4))
            self.file.write(json.dumps(kv) + "\n")

    def advance(self, now):
        """Steps every drone up to the clock time `now` (s)."""
        while self.t + STEP_S <= now + 1e-9:
            self.t += STEP_S
            for cf in self.drones.values():
                cf.step(self.t, STEP_S)
                for kind, fields in cf.take_events():
                    self.emit(kind=kind, robot=cf.name, pos=_r(cf.p), vel=_r(cf.v), **fields)
            if self.t >= self.next_truth - 1e-9:
                self.next_truth += 1.0 / TRUTH_HZ
                self.emit(kind="truth", robots={n: {"pos": _r(c.p), "vel": _r(c.v), "mode": c.mode} for n, c in self.drones.items()})

    def full_state(self, robot, pos, vel, acc):
        cf = self.drones.get(robot)
        if cf is not None:
            cf.full_state(self.t, pos, vel, acc)

    def request(self, service, req):
        """Gives the drones what `service` (`/cf1/takeoff`, `/all/land`) with request
        `req` (a dict of its fields) tells them."""
        _, ns, srv = service.split("/", 2)
        targets = list(self.drones.values()) if ns == "all" else [self.drones[ns]] if ns in self.drones else []
        for cf in targets:
            result = self._apply(cf, ns == "all", srv, req)
            self.emit(kind="command", robot=cf.name, service=service, result=result)

    def _apply(self, cf, broadcast, srv, req):
        t = self.t
        if srv == "takeoff":
            return cf.takeoff(t, req["group_mask"], req["height"], seconds(req["duration"]))
        if srv == "land":
            return cf.land(t, req["group_mask"], req["height"], seconds(req["duration"]))
        if srv == "go_to":
            g = req["goal"]
            relative = True if broadcast else req["relative"]
            return cf.go_to(t, req["group_mask"], relative, (g["x"], g["y"], g["z"]), seconds(req["duration"]))
        if srv == "notify_setpoints_stop":
            return cf.notify_setpoints_stop(t, req["remain_valid_millisecs"])
        if srv == "upload_trajectory":
            pieces = [(seconds(p["duration"]), p["poly_x"], p["poly_y"], p["poly_z"]) for p in req["pieces"]]
            return cf.upload_trajectory(req["trajectory_id"], req["piece_offset"], pieces)
        if srv == "start_trajectory":
            relative = True if broadcast else req["relative"]
            return cf.start_trajectory(
                t, req["group_mask"], req["trajectory_id"], req["timescale"], req["reversed"], relative
            )
        if srv == "emergency":
            return cf.emergency(t)
        return f"unknown service {srv}"

    def close(self):
        if self.file:
            self.file.close()
            self.file = None


def _r(v):
    return [round(x, 4) for x in v]
