"""The firmware stand-in on the DDS wire (crazyswarm2_server.py --firmware), from a
client written here with PyPI `cyclonedds`: /poses and /<name>/status are published as
Crazyswarm2 publishes them, a command reaches its drone only when answered (--latency,
--refuse), and the fault knobs (--status-stop, --server-down-after, --poses-freeze-after)
do what they say. python -m unittest test_standin_wire, from tests/peers, with the domain
in STANDIN_TEST_DOMAIN (tests/tests/e2e/crazyflie_model.rs runs it)."""

import json
import os
import subprocess
import sys
import tempfile
import time
import unittest

from peer_common import Duration  # first: loopback Cyclone DDS
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic
from cyclonedds.util import duration

from crazyswarm2_server import TAKEOFF, Status
from poses_publisher import NamedPoseArray

HERE = os.path.dirname(os.path.abspath(__file__))
DOMAIN = int(os.environ.get("STANDIN_TEST_DOMAIN", "211"))


def lines(path):
    out = []
    with open(path) as f:
        for line in f:
            try:
                out.append(json.loads(line))
            except ValueError:
                pass  # a line still being written
    return out


class Wire(unittest.TestCase):
    @classmethod
    def setUpClass(cls):
        cls.dir = tempfile.TemporaryDirectory()
        cls.log = os.path.join(cls.dir.name, "requests.jsonl")
        cls.truth = os.path.join(cls.dir.name, "truth.jsonl")
        # cf1's first takeoff is lost; every answer 0.2 s late; cf2 starts at 3.5 V and its
        # status stops at 2 s; the server goes at 5 s, /poses freezes at 6 s; cf1's estimate
        # drifts at 5 cm/s once it flies (so it moves in truth while /poses is frozen).
        cls.server = subprocess.Popen(
            [sys.executable, os.path.join(HERE, "crazyswarm2_server.py"), "--robots", "cf1,cf2"]
            + ["--log", cls.log, "--domain", str(DOMAIN), "--timeout", "40", "--firmware", "--truth", cls.truth]
            + ["--initial", "cf1=1,2,0", "--initial", "cf2=-1,0.5,0", "--battery", "cf2=3.5"]
            + ["--latency", "0.2", "--refuse", "/cf1/takeoff=1", "--status-hz", "5", "--status-stop", "cf2=2"]
            + ["--server-down-after", "5", "--poses-freeze-after", "6", "--drift", "cf1=0.05,0,0"],
            cwd=HERE,
        )
        deadline = time.monotonic() + 30
        while not any(x["kind"] == "ready" for x in (lines(cls.log) if os.path.exists(cls.log) else [])):
            if time.monotonic() > deadline or cls.server.poll() is not None:
                raise RuntimeError("the stand-in never got ready")
            time.sleep(0.05)
        dp = DomainParticipant(DOMAIN)
        x = Policy.DataRepresentation(use_cdrv0_representation=True)
        reliable = Qos(Policy.Reliability.Reliable(1_000_000_000), Policy.History.KeepLast(10), x)
        sensor = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(1), Policy.Deadline(duration(milliseconds=10)), x)
        status = {r: DataReader(dp, Topic(dp, f"rt/{r}/status", Status, qos=reliable), qos=reliable) for r in ("cf1", "cf2")}
        poses = DataReader(dp, Topic(dp, "rt/poses", NamedPoseArray, qos=sensor), qos=sensor)
        req_t, resp_t = TAKEOFF
        takeoff = DataWriter(dp, Topic(dp, "rq/cf1/takeoffRequest", req_t, qos=reliable), qos=reliable)
        replies = DataReader(dp, Topic(dp, "rr/cf1/takeoffReply", resp_t, qos=reliable), qos=reliable)
        t0 = time.monotonic()
        cls.status = {"cf1": [], "cf2": []}
        cls.poses = []
        cls.replies = 0
        sent = 0
        while time.monotonic() - t0 < 9.0:
            now = time.monotonic() - t0
            if sent < 2 and now > 1.0 + sent:  # a takeoff at 1 s (lost) and at 2 s
                sent += 1
                takeoff.write(req_t(guid=[7] * 8, seq=sent, group_mask=0, height=0.5, duration=Duration(1, 0)))
            for r, reader in status.items():
                cls.status[r] += [(now, s) for s in reader.take(N=20) if isinstance(s, Status)]
            cls.poses += [(now, p) for p in poses.take(N=20) if isinstance(p, NamedPoseArray)]
            cls.replies += sum(1 for a in replies.take(N=10) if hasattr(a, "guid"))
            time.sleep(0.005)
        cls.server.terminate()
        cls.server.wait(10)
        cls.events = lines(cls.log)
        cls.truth_lines = lines(cls.truth)

    @classmethod
    def tearDownClass(cls):
        cls.dir.cleanup()

    def test_poses_carry_every_robot_at_its_initial_position_then_flying(self):
        first = self.poses[0][1]
        self.assertEqual([p.name for p in first.poses], ["cf1", "cf2"])
        p = first.poses[0].pose.position
        self.assertEqual((p.x, p.y, p.z), (1.0, 2.0, 0.0))
        self.assertGreater(len(self.poses), 200)
        top = max(t[1].poses[0].pose.position.z for t in self.poses)
        self.assertAlmostEqual(top, 0.5, delta=0.02)

    def test_status_is_crazyswarm2s_message_with_the_battery(self):
        s = self.status["cf1"][0][1]
        self.assertEqual(s.header.frame_id, "cf1")
        self.assertAlmostEqual(s.battery_voltage, 4.2, delta=0.01)
        self.assertEqual(s.supervisor_info & 0b1111, 0b1111)  # can arm, armed, auto-arm, can fly
        self.assertAlmostEqual(self.status["cf2"][0][1].battery_voltage, 3.5, delta=0.01)
        flying = [s for _, s in self.status["cf1"] if s.supervisor_info & 16]
        self.assertTrue(flying)
        self.assertLess(flying[-1].battery_voltage, 4.0)  # under load
        self.assertEqual(self.status["cf1"][0][1].latency_unicast, 200)

    def test_a_lost_call_reaches_no_drone_and_an_answered_one_does_when_answered(self):
        commands = [e for e in self.truth_lines if e["kind"] == "command"]
        self.assertEqual(len(commands), 1, commands)  # the refused first takeoff did nothing
        asked = [e["t"] for e in self.events if e["kind"] == "service"]
        self.assertEqual(len(asked), 2)
        self.assertGreaterEqual(commands[0]["t"], asked[1] + 0.2 - 0.006)  # one physics step
        self.assertEqual(self.replies, 1)
        up = next(e for e in self.truth_lines if e["kind"] == "mode" and e["mode"] == "high-level")
        self.assertGreaterEqual(up["t"], asked[1] + 0.2 - 0.006)

    def test_a_stopped_status_stops_for_that_robot_only_and_all_stop_with_the_server(self):
        # on the server's own clock (the headers' stamps against its `ready` and
        # `server-down` lines), not on when this client happened to read them: cf2's
        # status stops at 2 s, cf1's with the server at 5 s (at 5 Hz its last 0.2 s before;
        # 1 s allowed for a stalled loop), /poses goes on
        ready = next(e["wall"] for e in self.events if e["kind"] == "ready")
        down = next(e["wall"] for e in self.events if e["kind"] == "server-down") - ready
        self.assertGreaterEqual(down, 5.0)

        def stamp(m):
            return m.header.stamp.sec + m.header.stamp.nanosec * 1e-9 - ready

        cf2_last = stamp(self.status["cf2"][-1][1])
        cf1_last = stamp(self.status["cf1"][-1][1])
        self.assertLess(cf2_last, 2.0)
        self.assertLess(cf1_last, down)
        self.assertGreater(cf1_last, down - 1.0)
        self.assertTrue(any(stamp(p) > down + 1.0 for _, p in self.poses), "poses go on without the server")

    def test_frozen_poses_repeat_bit_identically_while_a_drifting_drone_moves(self):
        frozen = [p for t, p in self.poses if t > 6.5]
        self.assertGreater(len(frozen), 20)
        first = [(q.pose.position.x, q.pose.position.y, q.pose.position.z) for q in frozen[0].poses]
        for p in frozen:
            self.assertEqual([(q.pose.position.x, q.pose.position.y, q.pose.position.z) for q in p.poses], first)
        truth = [e for e in self.truth_lines if e["kind"] == "truth"]
        x_end = truth[-1]["robots"]["cf1"]["pos"][0]
        # the estimate drifts +x, so the drone flies -x in truth, 5 cm/s
        self.assertLess(x_end, first[0][0] - 0.05)
        self.assertLess(x_end, 1.0 - 0.2)


if __name__ == "__main__":
    unittest.main()
