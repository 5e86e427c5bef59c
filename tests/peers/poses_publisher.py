#!/usr/bin/env python3
"""A stand-in for motion_capture_tracking, written with PyPI `cyclonedds` (not our code).

Publishes `motion_capture_tracking_interfaces/NamedPoseArray` on `/poses` (DDS topic
`rt/poses`, type `motion_capture_tracking_interfaces::msg::dds_::NamedPoseArray_`) as
rmw_cyclonedds_cpp does, with motion_capture_tracking's sensor QoS: best effort, keep
last 1, offering a 10 ms deadline (what Crazyswarm2's subscriber requests). Every pose
has a NaN orientation (position only) unless --orientation is given.

Usage: poses_publisher.py --poses cf1=1,2,0.3;cf2=-1,0.5,0.4 [--domain N] [--rate HZ]
                          [--timeout S] [--stop-after S] [--log FILE]
Stops on SIGTERM/SIGINT or after --timeout seconds. --stop-after S (a fault for the
tests) stops publishing S seconds after it started but keeps the process (and its DDS
writer) alive until SIGTERM or --timeout: the mocap source goes silent, the publisher
does not leave. --log gets one JSON line when it starts (`"kind": "ready"`), one when it
stops publishing early (`"kind": "silent"`, with the time in s and the messages written
so far) and one when it stops (`"kind": "stopped"`, with the number of messages
written). Talks on loopback only unless CYCLONEDDS_URI is set by the caller.
"""
import argparse
import math
import sys
import time
from dataclasses import dataclass, field

# first: points Cyclone DDS at loopback before cyclonedds loads
from peer_common import Header, JsonLog, Point, Pose, Quaternion, Time, add_common_args, stop_on_signals
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import sequence
from cyclonedds.pub import DataWriter
from cyclonedds.topic import Topic
from cyclonedds.util import duration


@dataclass
class NamedPose(IdlStruct, typename="motion_capture_tracking_interfaces::msg::dds_::NamedPose_"):
    name: str = ""
    pose: Pose = field(default_factory=Pose)


@dataclass
class NamedPoseArray(IdlStruct, typename="motion_capture_tracking_interfaces::msg::dds_::NamedPoseArray_"):
    header: Header = field(default_factory=Header)
    poses: sequence[NamedPose] = field(default_factory=list)


def parse_poses(text):
    """`cf1=1,2,0.3;cf2=-1,0.5,0.4` -> [("cf1", (1.0, 2.0, 0.3)), ...]."""
    out = []
    for item in filter(None, text.split(";")):
        name, _, xyz = item.partition("=")
        x, y, z = (float(v) for v in xyz.split(","))
        out.append((name, (x, y, z)))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--poses", required=True)
    add_common_args(ap, timeout_s=60.0, log_required=False)
    ap.add_argument("--rate", type=float, default=100.0)
    ap.add_argument("--orientation", action="store_true", help="identity orientation instead of NaN")
    ap.add_argument("--stop-after", type=float, default=None,
                    help="stop publishing after S seconds, stay alive until SIGTERM/--timeout")
    args = ap.parse_args()
    if args.stop_after is not None and not (math.isfinite(args.stop_after) and args.stop_after >= 0):
        ap.error(f"--stop-after {args.stop_after}: must be a finite time >= 0 (s)")
    bodies = parse_poses(args.poses)
    stop = stop_on_signals()
    log = JsonLog(args.log, stamped=False)
    emit = log.emit

    dp = DomainParticipant(args.domain)
    qos = Qos(
        Policy.Reliability.BestEffort,
        Policy.History.KeepLast(1),
        Policy.Deadline(duration(milliseconds=10)),
        Policy.DataRepresentation(use_cdrv0_representation=True),
    )
    topic = Topic(dp, "rt/poses", NamedPoseArray, qos=qos)
    writer = DataWriter(dp, topic, qos=qos)
    nan = float("nan")
    q = Quaternion(0.0, 0.0, 0.0, 1.0) if args.orientation else Quaternion(nan, nan, nan, nan)
    emit(kind="ready", domain=args.domain, bodies=[b[0] for b in bodies], stop_after_s=args.stop_after)
    t0 = time.monotonic()
    period = 1.0 / args.rate
    written = 0
    silent = False
    while not stop and time.monotonic() - t0 < args.timeout:
        if args.stop_after is not None and time.monotonic() - t0 >= args.stop_after:
            if not silent:
                silent = True
                emit(kind="silent", after_s=round(time.monotonic() - t0, 3), written=written)
            time.sleep(0.02)
            continue
        now = time.time()
        msg = NamedPoseArray(
            header=Header(stamp=Time(int(now), int((now % 1) * 1e9)), frame_id="world"),
            poses=[NamedPose(name, Pose(Point(*p), q)) for name, p in bodies],
        )
        writer.write(msg)
        written += 1
        time.sleep(max(0.0, t0 + written * period - time.monotonic()))
    emit(kind="stopped", written=written, nan_orientation=math.isnan(q.w), silent=silent)
    log.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
