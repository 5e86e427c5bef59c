"""Unit tests of the firmware-faithful Crazyflie model (crazyflie_model.py,
crazyflie_planner.py, firmware_swarm.py): python -m unittest test_crazyflie_model,
from tests/peers (tests/tests/e2e/crazyflie_model.rs runs it)."""

import json
import math
import os
import tempfile
import unittest

import crazyflie_model as m
from crazyflie_planner import MAX_PIECES, Piece, Planner, Trajectory, no_jerk_piece, poly_eval
from firmware_swarm import STEP_S, FirmwareSwarm

DT = STEP_S


class Clock:
    """Steps one drone; `run(until)` returns the events with their times."""

    def __init__(self, cf):
        self.cf = cf
        self.t = 0.0
        self.events = []
        self.max_dv = 0.0
        self.track = []

    def run(self, until, stream=None):
        """Until `until` (s); `stream(t)` -> (pos, vel, acc) sends a setpoint every 20 ms."""
        next_sp = self.t
        while self.t < until - 1e-9:
            if stream is not None and self.t >= next_sp - 1e-9:
                self.cf.full_state(self.t, *stream(self.t))
                next_sp += 0.02
            v0 = list(self.cf.v)
            self.t += DT
            self.cf.step(self.t, DT)
            self.max_dv = max(self.max_dv, math.dist(v0, self.cf.v))
            self.track.append((self.t, list(self.cf.p), self.cf.mode))
            self.events += [(self.t, k, f) for k, f in self.cf.take_events()]

    def modes(self):
        return [(round(t, 3), f["mode"]) for t, k, f in self.events if k == "mode"]

    def first(self, mode):
        return next(t for t, k, f in self.events if k == "mode" and f["mode"] == mode)


def hover_at(p):
    return lambda t: (p, [0.0] * 3, [0.0] * 3)


class Polynomials(unittest.TestCase):
    def test_a_no_jerk_piece_meets_both_ends(self):
        c = no_jerk_piece(2.0, 0.1, 0.3, -0.2, 1.5, 0.0, 0.0)
        self.assertEqual(len(c), 8)
        p, v, a = poly_eval(c, 0.0)
        self.assertAlmostEqual(p, 0.1)
        self.assertAlmostEqual(v, 0.3)
        self.assertAlmostEqual(a, -0.2)
        p, v, a = poly_eval(c, 2.0)
        self.assertAlmostEqual(p, 1.5, places=9)
        self.assertAlmostEqual(v, 0.0, places=9)
        self.assertAlmostEqual(a, 0.0, places=9)

    def test_timescale_stretches_and_reversed_flies_backwards(self):
        piece = Piece(1.0, [0.0, 1.0] + [0.0] * 6, [0.0] * 8, [0.5] + [0.0] * 7)  # x = t
        slow = Trajectory([piece], 0.0, timescale=2.0)
        self.assertAlmostEqual(slow.total_s(), 2.0)
        p, v, _ = slow.eval(1.0)
        self.assertAlmostEqual(p[0], 0.5)
        self.assertAlmostEqual(v[0], 0.5)
        back = Trajectory([piece], 0.0, reversed_=True)
        p, v, _ = back.eval(0.25)
        self.assertAlmostEqual(p[0], 0.75)
        self.assertAlmostEqual(v[0], -1.0)
        p, v, _ = slow.eval(5.0)  # after the end: the last point at rest
        self.assertAlmostEqual(p[0], 1.0)
        self.assertEqual(v, [0.0] * 3)

    def test_takeoff_is_refused_unless_the_planner_is_idle(self):
        pl = Planner()
        self.assertTrue(pl.takeoff(0.0, [0, 0, 0], 0.5, 1.0))
        self.assertFalse(pl.takeoff(0.5, [0, 0, 0.2], 0.5, 1.0))
        self.assertTrue(pl.land(2.0, [0, 0, 0.5], 0.04, 1.0))
        self.assertFalse(pl.land(2.1, [0, 0, 0.5], 0.04, 1.0))
        self.assertIsNotNone(pl.current_goal(3.5))  # the landing's last point ...
        self.assertEqual(pl.state, "idle")  # ... and then idle: motors off


class HighLevel(unittest.TestCase):
    def test_takeoff_reaches_its_height_in_its_duration_smoothly(self):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.0))
        c = Clock(cf)
        self.assertEqual(cf.takeoff(0.0, 0, 0.5, 2.0), "ok")
        c.run(1.0)
        self.assertTrue(0.15 < cf.p[2] < 0.35, cf.p)  # half way in time: about half way up
        c.run(2.0)
        self.assertAlmostEqual(cf.p[2], 0.5, delta=0.02)
        c.run(3.0)
        self.assertAlmostEqual(cf.p[2], 0.5, delta=0.002)
        self.assertEqual(cf.mode, m.HIGH_LEVEL)

    def test_go_to_takes_its_duration_and_land_ends_landed_with_a_slow_touch_down(self):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.0))
        c = Clock(cf)
        cf.takeoff(0.0, 0, 0.5, 1.0)
        c.run(1.5)
        cf.go_to(c.t, 0, False, (1.0, 0.0, 0.5), 2.0)
        c.run(2.5)
        self.assertTrue(0.3 < cf.p[0] < 0.7, cf.p)
        c.run(4.0)
        self.assertAlmostEqual(cf.p[0], 1.0, delta=0.02)
        cf.land(c.t, 0, 0.04, 2.0)
        c.run(5.0)
        self.assertGreater(cf.p[2], 0.15)  # still descending
        c.run(7.0)
        self.assertEqual(cf.mode, m.LANDED)
        self.assertLess(cf.p[2], 1e-9)
        downs = [f for _, k, f in c.events if k == "touchdown"]
        self.assertEqual(len(downs), 1)
        self.assertEqual(downs[0]["mode"], m.LANDED)
        self.assertGreater(downs[0]["vz"], -1.0)  # a 4 cm drop: < 1 m/s
        landed_at = c.first(m.LANDED)
        self.assertAlmostEqual(landed_at, 4.0 + 2.0, delta=2 * DT)  # motors off when the plan ends

    def test_group_masks_mask_zero_reaches_all_else_a_shared_bit(self):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.0), group_mask=0x01)
        self.assertEqual(cf.takeoff(0.0, 0x80, 0.5, 1.0), "not-in-group")  # the dry run's group 8
        self.assertEqual(cf.go_to(0.0, 0x02, False, (1, 0, 1), 1.0), "not-in-group")
        self.assertEqual(cf.takeoff(0.0, 0x03, 0.5, 1.0), "ok")
        other = m.Crazyflie("cf2", (0.0, 0.0, 0.0))  # default group_mask 0: no group
        self.assertEqual(other.takeoff(0.0, 0x01, 0.5, 1.0), "not-in-group")
        self.assertEqual(other.takeoff(0.0, 0, 0.5, 1.0), "ok")
        c = Clock(other)
        c.run(2.0)
        self.assertGreater(other.p[2], 0.45)

    def test_an_uploaded_trajectory_is_flown_relative_and_timescaled(self):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.0))
        c = Clock(cf)
        cf.takeoff(0.0, 0, 1.0, 1.0)
        c.run(1.5)
        line = [0.0, 0.5] + [0.0] * 6  # x = 0.5 t over 2 s: 1 m
        self.assertEqual(cf.upload_trajectory(1, 0, [(2.0, line, [0.0] * 8, [0.0] * 8)]), "ok")
        self.assertEqual(cf.start_trajectory(c.t, 0, 1, 2.0, False, True), "ok")  # 4 s, from here
        c.run(1.5 + 2.0)
        self.assertAlmostEqual(cf.p[0], 0.5, delta=0.05)
        self.assertAlmostEqual(cf.p[2], 1.0, delta=0.05)  # relative: z shifted to the drone's
        c.run(1.5 + 4.5)
        self.assertAlmostEqual(cf.p[0], 1.0, delta=0.02)
        too_many = [(1.0, line, [0.0] * 8, [0.0] * 8)] * (MAX_PIECES + 1)
        self.assertTrue(cf.upload_trajectory(2, 0, too_many).startswith("refused"))
        self.assertTrue(cf.start_trajectory(c.t, 0, 9, 1.0, False, False).startswith("refused"))


class Watchdog(unittest.TestCase):
    def streamed(self, until=2.0):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.0))
        c = Clock(cf)
        c.run(until, stream=lambda t: ([0.5 * t, 0.0, 0.5], [0.5, 0.0, 0.0], [0.0] * 3))
        return cf, c

    def test_a_setpoint_lifts_a_drone_on_the_floor(self):
        cf, c = self.streamed()
        self.assertEqual(c.modes()[0][1], m.LOW_LEVEL)
        self.assertAlmostEqual(cf.p[2], 0.5, delta=0.05)

    def test_level_out_after_half_a_second_then_motors_off_and_locked_after_two(self):
        cf, c = self.streamed()
        last = max(t for t in [round(x * 0.02, 6) for x in range(200)] if t < 2.0)
        c.run(6.0)
        level_out, fall = c.first(m.LEVEL_OUT), c.first(m.FREE_FALL)
        self.assertAlmostEqual(level_out - last, 0.5, delta=2 * DT)
        self.assertAlmostEqual(fall - last, 2.0, delta=2 * DT)
        self.assertEqual(cf.locked, "watchdog")
        down = [f for _, k, f in c.events if k == "touchdown"][0]
        self.assertLess(down["vz"], -2.5)  # a fall from 0.5 m: ~3.1 m/s
        # locked: nothing brings it back
        self.assertEqual(cf.takeoff(c.t, 0, 0.5, 1.0), "locked")
        self.assertEqual(cf.full_state(c.t, [0, 0, 0.5], [0] * 3, [0] * 3), "locked")
        c.run(7.0)
        self.assertLess(cf.p[2], 1e-9)

    def test_level_out_slides_on_and_holds_z(self):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.0))
        c = Clock(cf)
        c.run(2.0, stream=hover_at([0.0, 0.0, 0.6]))
        t_last = c.t
        c.run(t_last + 0.55)
        self.assertEqual(cf.mode, m.LEVEL_OUT)
        cf.v[0] = 0.4  # a push: no x control, it keeps the velocity
        c.run(t_last + 1.5)
        self.assertAlmostEqual(cf.v[0], 0.4, places=9)
        self.assertAlmostEqual(cf.p[2], 0.6, delta=0.01)

    def test_a_setpoint_within_two_seconds_ends_the_level_out(self):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.0))
        c = Clock(cf)
        c.run(2.0, stream=hover_at([0.0, 0.0, 0.5]))
        c.run(3.0)
        self.assertEqual(cf.mode, m.LEVEL_OUT)
        c.run(4.0, stream=hover_at([0.0, 0.0, 0.5]))
        self.assertEqual(cf.mode, m.LOW_LEVEL)
        self.assertIsNone(cf.locked)

    def test_the_high_level_commander_is_not_subject_to_the_watchdog(self):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.0))
        c = Clock(cf)
        cf.takeoff(0.0, 0, 0.5, 1.0)
        c.run(10.0)
        self.assertEqual(cf.mode, m.HIGH_LEVEL)
        self.assertAlmostEqual(cf.p[2], 0.5, delta=0.01)

    def test_notify_hands_over_and_an_idle_planner_means_motors_off(self):
        cf, c = self.streamed()
        cf.notify_setpoints_stop(c.t, 100)
        t_notify = c.t
        c.run(t_notify + 0.05)  # 50 ms without a high-level command: falling
        self.assertEqual(cf.mode, m.FREE_FALL)
        self.assertIsNone(cf.locked)  # not locked: the next command takes it back
        self.assertEqual(cf.go_to(c.t, 0, False, (1.0, 0.0, 0.5), 2.0), "ok")
        c.run(t_notify + 3.0)
        self.assertEqual(cf.mode, m.HIGH_LEVEL)
        self.assertAlmostEqual(cf.p[0], 1.0, delta=0.02)
        self.assertAlmostEqual(cf.p[2], 0.5, delta=0.02)

    def test_a_land_sent_after_the_stream_and_before_the_notify_is_flown_without_a_gap(self):
        # The planner is stopped by each streamed setpoint, not by time: once the stream
        # has stopped, a `land` is planned and kept; the notify then hands over straight
        # to it (no null setpoint in between), and until the notify the stale stream holds.
        cf, c = self.streamed()
        cf.land(c.t, 0, 0.04, 2.0)
        c.run(c.t + 0.1)
        self.assertEqual(cf.mode, m.LOW_LEVEL)  # still on the last streamed setpoint
        cf.notify_setpoints_stop(c.t, 100)
        c.run(c.t + 3.0)
        self.assertEqual([mode for _, mode in c.modes()], [m.LOW_LEVEL, m.HIGH_LEVEL, m.LANDED])
        down = [f for _, k, f in c.events if k == "touchdown"]
        self.assertEqual(len(down), 1)
        self.assertGreater(down[0]["vz"], -1.0)

    def test_a_high_level_command_without_notify_loses_to_the_stale_stream(self):
        cf, c = self.streamed()
        cf.go_to(c.t, 0, False, (0.0, 0.0, 0.5), 1.0)
        c.run(c.t + 0.6)
        self.assertEqual(cf.mode, m.LEVEL_OUT)


class Emergency(unittest.TestCase):
    def test_emergency_stops_the_motors_and_locks(self):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.0))
        c = Clock(cf)
        cf.takeoff(0.0, 0, 0.8, 1.0)
        c.run(2.0)
        cf.emergency(c.t)
        c.run(3.0)
        self.assertEqual(cf.mode, m.EMERGENCY)
        self.assertLess(cf.p[2], 1e-9)
        self.assertEqual(cf.takeoff(c.t, 0, 0.5, 1.0), "locked")
        self.assertEqual(cf.land(c.t, 0, 0.04, 1.0), "locked")
        cf.full_state(c.t, [0, 0, 1], [0] * 3, [0] * 3)
        c.run(4.0)
        self.assertLess(cf.p[2], 1e-9)
        self.assertEqual(cf.supervisor_info(c.t) & m.IS_LOCKED, m.IS_LOCKED)


class Tracking(unittest.TestCase):
    def test_a_jump_of_the_setpoint_is_flown_not_teleported(self):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.0))
        c = Clock(cf)
        c.run(2.0, stream=hover_at([0.0, 0.0, 0.5]))
        c.run(2.1, stream=hover_at([1.0, 0.0, 0.5]))
        # 0.1 s after a 1 m jump: at most 0.5 a t^2 with a Crazyflie's ~0.8 g (8 m/s^2)
        self.assertLess(cf.p[0], 0.5 * 8.0 * 0.1**2)
        c.run(4.0, stream=hover_at([1.0, 0.0, 0.5]))
        self.assertAlmostEqual(cf.p[0], 1.0, delta=0.01)
        # acceleration-limited: no step in velocity beyond a_max dt (8 m/s^2 across,
        # 9 m/s^2 above hover up)
        self.assertLessEqual(c.max_dv, math.hypot(8.0, 9.81 + 9.0) * DT)

    def test_a_smooth_reference_is_tracked_within_centimetres_with_feed_forward(self):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.5))
        c = Clock(cf)
        w = 1.0

        def circle(t):
            return (
                [math.cos(w * t) - 1.0, math.sin(w * t), 0.5],
                [-w * math.sin(w * t), w * math.cos(w * t), 0.0],
                [-w * w * math.cos(w * t), -w * w * math.sin(w * t), 0.0],
            )

        c.run(6.0, stream=circle)
        errs = [math.dist(p, circle(t)[0]) for t, p, _ in c.track if t > 3.0]
        self.assertLess(max(errs), 0.03)

    def test_the_time_constant_is_about_a_fifth_of_a_second(self):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.0))
        c = Clock(cf)
        c.run(2.0, stream=hover_at([0.0, 0.0, 0.5]))
        t0 = c.t
        step = 0.05  # small: below the acceleration limit
        c.run(t0 + 3.0, stream=hover_at([step, 0.0, 0.5]))
        t63 = next(t for t, p, _ in c.track if t > t0 and p[0] >= 0.63 * step)
        self.assertTrue(0.1 <= t63 - t0 <= 0.25, t63 - t0)


class Battery(unittest.TestCase):
    def test_the_curve_is_the_firmwares(self):
        self.assertAlmostEqual(m.charge_to_volts(1.0), 4.2)
        self.assertAlmostEqual(m.charge_to_volts(0.0), 3.0)
        self.assertAlmostEqual(m.charge_to_volts(0.5), 3.92)
        for v in (3.2, 3.5, 3.8, 4.0, 4.15):
            self.assertAlmostEqual(m.charge_to_volts(m.volts_to_charge(v)), v, places=9)

    def test_it_drains_with_flight_time_and_a_low_battery_goes_low_power_then_off(self):
        cf = m.Crazyflie("cf1", (0.0, 0.0, 0.0), battery_v=3.5, drain_s=60.0)
        c = Clock(cf)
        v0 = cf.battery_v()
        self.assertAlmostEqual(v0, 3.5)
        cf.takeoff(0.0, 0, 0.5, 1.0)
        c.run(1.0)
        self.assertAlmostEqual(cf.battery_v(), m.charge_to_volts(cf.charge) - m.SAG_V)  # sag under load
        self.assertAlmostEqual(m.volts_to_charge(3.5) - cf.charge, 1.0 / 60.0, delta=2 * DT / 60.0)
        c.run(30.0)
        kinds = [f.get("pm_state") for _, k, f in c.events if k == "battery"]
        self.assertEqual(kinds, ["low-power", "shutdown"])
        self.assertEqual(cf.locked, "battery")
        self.assertLess(cf.p[2], 1e-9)  # it fell
        grounded = m.Crazyflie("cf2", (0.0, 0.0, 0.0), battery_v=3.9, drain_s=60.0)
        Clock(grounded).run(30.0)
        self.assertAlmostEqual(grounded.battery_v(), 3.9)  # no drain with the motors off


class Swarm(unittest.TestCase):
    def test_broadcasts_obey_each_drones_group_and_the_truth_log_records_modes(self):
        with tempfile.TemporaryDirectory() as d:
            path = os.path.join(d, "truth.jsonl")
            swarm = FirmwareSwarm([("cf1", (0, 0, 0)), ("cf2", (1, 0, 0))], path, groups={"cf1": 1})
            dur = {"sec": 1, "nanosec": 0}
            swarm.request("/all/takeoff", {"group_mask": 1, "height": 0.5, "duration": dur})
            swarm.advance(2.0)
            self.assertGreater(swarm.drones["cf1"].p[2], 0.45)
            self.assertEqual(swarm.drones["cf2"].p[2], 0.0)
            # /all/go_to is relative whatever the request says (crazyflie_cpp's broadcaster)
            goal = {"x": 0.5, "y": 0.0, "z": 0.0}
            swarm.request("/all/go_to", {"group_mask": 0, "relative": False, "goal": goal, "yaw": 0.0, "duration": dur})
            swarm.advance(4.0)
            self.assertAlmostEqual(swarm.drones["cf1"].p[0], 0.5, delta=0.02)
            self.assertAlmostEqual(swarm.drones["cf1"].p[2], 0.5, delta=0.02)
            swarm.request("/cf1/emergency", {})
            swarm.advance(5.0)
            swarm.close()
            lines = [json.loads(x) for x in open(path)]
        truth = [x for x in lines if x["kind"] == "truth"]
        self.assertAlmostEqual(len(truth), 5.0 * 50, delta=2)
        modes = [(x["robot"], x["mode"]) for x in lines if x["kind"] == "mode"]
        # mask 0 reaches cf2 too: a go_to on the floor spins its motors there (high-level)
        self.assertEqual(modes, [("cf1", "high-level"), ("cf2", "high-level"), ("cf1", "emergency")])
        results = [(x["robot"], x["result"]) for x in lines if x["kind"] == "command"]
        self.assertIn(("cf2", "not-in-group"), results)
        self.assertTrue(any(x["kind"] == "touchdown" and x["robot"] == "cf1" for x in lines))


if __name__ == "__main__":
    unittest.main()
