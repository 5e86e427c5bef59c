#!/usr/bin/env python3
"""A stand-in for the Crazyswarm2 server, written with PyPI `cyclonedds` (not our code).

Plays `crazyflie_server` on the DDS wire as rmw_cyclonedds_cpp does: serves, per robot,
`/<name>/{takeoff,land,go_to,notify_setpoints_stop,upload_trajectory,start_trajectory,
emergency}` and `/all/{takeoff,land,go_to,notify_setpoints_stop,start_trajectory,emergency}`
(`/all/emergency` created last, Crazyswarm2's "server is up" signal), and subscribes to
`rt/<name>/cmd_full_state`. Every request and every FullState sample it decodes is written
as one JSON line to --log, so a test can check the sequence and the values.

Usage: crazyswarm2_server.py --robots cf1,cf2 --log FILE [--domain N] [--timeout S]
                              [--delay SERVICE=S]... [--drop SERVICE]...
                              [--refuse SERVICE=N]... [--exit-after S] [--omit SERVICE]...
Stops on SIGTERM/SIGINT or after --timeout seconds. Talks on loopback only unless
CYCLONEDDS_URI is set by the caller.

Fault modes (for the bridge's fault tests; none of them by default, and then the log is
exactly the lines above). SERVICE is a full name (`/cf1/land`) or a short one (`land`: that
service of every robot and of `/all`). Every request is still logged as a `service` line
when it arrives; the options only change the answer:
  --delay SERVICE=S   answer each request S seconds after it arrived (the loop keeps
                      serving everything else meanwhile); logs `reply` when it answers.
  --drop SERVICE      never answer (logs `unanswered`).
  --refuse SERVICE=N  leave the first N requests of each matching service unanswered
                      (logs `unanswered`), answer from the N+1-th on: a service that
                      comes back after N lost requests. The service stays offered.
  --exit-after S      S seconds after `ready` the server disappears: it logs `exit`,
                      deletes its DDS participant (peers see its endpoints go) and exits 0.
  --omit SERVICE      never offer SERVICE (a full name, `/cf2/go_to`, or a short one), or
                      with `/cf2/cmd_full_state` never subscribe to it: a robot half there
                      (for the pre-flight's tests).
"""
import argparse
import os
import sys
import time
from dataclasses import dataclass, field

# first: points Cyclone DDS at loopback before cyclonedds loads
from peer_common import Duration, Header, JsonLog, Point, Pose, Vector3, add_common_args, idl_struct, stop_on_signals
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, int64, sequence, uint8, uint32
from cyclonedds.pub import DataWriter
from cyclonedds.sub import DataReader
from cyclonedds.topic import Topic


# --- ROS 2 types beyond peer_common's, named as rosidl names them on DDS ------------------
@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3 = field(default_factory=Vector3)
    angular: Vector3 = field(default_factory=Vector3)


@dataclass
class FullState(IdlStruct, typename="crazyflie_interfaces::msg::dds_::FullState_"):
    header: Header = field(default_factory=Header)
    pose: Pose = field(default_factory=Pose)
    twist: Twist = field(default_factory=Twist)
    acc: Vector3 = field(default_factory=Vector3)


@dataclass
class TrajectoryPolynomialPiece(IdlStruct, typename="crazyflie_interfaces::msg::dds_::TrajectoryPolynomialPiece_"):
    poly_x: sequence[float32] = field(default_factory=list)
    poly_y: sequence[float32] = field(default_factory=list)
    poly_z: sequence[float32] = field(default_factory=list)
    poly_yaw: sequence[float32] = field(default_factory=list)
    duration: Duration = field(default_factory=Duration)


def service_types(package, name, fields):
    """The request and (empty) response types of service `package/name`, the request with
    `fields` (name -> IDL type, in wire order). rmw_cyclonedds_cpp puts a request header
    (client guid half + sequence number) before the request and echoes it before the
    response."""
    header = {"guid": array[uint8, 8], "seq": int64}
    prefix = f"{package}::srv::dds_::{name}"
    request = idl_struct(f"{prefix}_Request_", {**header, **fields})
    response = idl_struct(f"{prefix}_Response_", {**header, "structure_needs_at_least_one_member": uint8})
    return request, response


def crazyflie(name, **fields):
    """A `crazyflie_interfaces` service: (request type, response type)."""
    return service_types("crazyflie_interfaces", name, fields)


TAKEOFF = crazyflie("Takeoff", group_mask=uint8, height=float32, duration=Duration)
LAND = crazyflie("Land", group_mask=uint8, height=float32, duration=Duration)
GO_TO = crazyflie("GoTo", group_mask=uint8, relative=bool, goal=Point, yaw=float32, duration=Duration)
NOTIFY_SETPOINTS_STOP = crazyflie("NotifySetpointsStop", group_mask=uint8, remain_valid_millisecs=uint32)
UPLOAD_TRAJECTORY = crazyflie(
    "UploadTrajectory", trajectory_id=uint8, piece_offset=uint32, pieces=sequence[TrajectoryPolynomialPiece]
)
START_TRAJECTORY = crazyflie(
    "StartTrajectory", group_mask=uint8, trajectory_id=uint8, timescale=float32, reversed=bool, relative=bool
)
EMPTY = service_types("std_srvs", "Empty", {"structure_needs_at_least_one_member": uint8})

PER_ROBOT = [
    ("takeoff", TAKEOFF),
    ("land", LAND),
    ("go_to", GO_TO),
    ("notify_setpoints_stop", NOTIFY_SETPOINTS_STOP),
    ("upload_trajectory", UPLOAD_TRAJECTORY),
    ("start_trajectory", START_TRAJECTORY),
    ("emergency", EMPTY),
]
ALL = [s for s in PER_ROBOT if s[0] != "upload_trajectory" and s[0] != "emergency"] + [("emergency", EMPTY)]


def to_plain(v):
    if hasattr(v, "__dataclass_fields__"):
        return {k: to_plain(getattr(v, k)) for k in v.__dataclass_fields__ if k not in ("guid", "seq")}
    if isinstance(v, (list, tuple)):
        return [to_plain(x) for x in v]
    return v


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--robots", required=True)
    add_common_args(ap, timeout_s=120.0, log_required=True)
    ap.add_argument("--delay", action="append", default=[], metavar="SERVICE=S")
    ap.add_argument("--drop", action="append", default=[], metavar="SERVICE")
    ap.add_argument("--refuse", action="append", default=[], metavar="SERVICE=N")
    ap.add_argument("--exit-after", type=float, default=None, metavar="S")
    ap.add_argument("--omit", action="append", default=[], metavar="SERVICE")
    args = ap.parse_args()

    def pairs(opt, items, conv):
        out = {}
        for item in items:
            name, sep, value = item.partition("=")
            if not sep or not name:
                ap.error(f"--{opt} {item!r}: expected SERVICE=VALUE")
            try:
                out[name] = conv(value)
            except ValueError:
                ap.error(f"--{opt} {item!r}: {value!r} is not a number")
            if out[name] < 0:
                ap.error(f"--{opt} {item!r}: must not be negative")
        return out

    delays = pairs("delay", args.delay, float)
    refuse = pairs("refuse", args.refuse, int)
    for name in args.drop:
        refuse[name] = float("inf")

    def lookup(table, full):
        # full name first, then the short name (last component)
        if full in table:
            return table[full]
        return table.get(full.rsplit("/", 1)[-1])
    robots = [r for r in args.robots.split(",") if r]

    stop = stop_on_signals()
    log = JsonLog(args.log, stamped=True)
    t0 = log.t0
    emit = log.emit

    dp = DomainParticipant(args.domain)
    xcdr1 = Policy.DataRepresentation(use_cdrv0_representation=True)
    svc_qos = Qos(Policy.Reliability.Reliable(1_000_000_000), Policy.History.KeepLast(10), xcdr1)
    # rclcpp SystemDefaultsQoS: reliable, volatile, keep last.
    topic_qos = Qos(Policy.Reliability.Reliable(1_000_000_000), Policy.History.KeepLast(100), xcdr1)

    services = []  # (ros name, reader, writer, response type)

    def omitted(full):
        return full in args.omit or full.rsplit("/", 1)[-1] in args.omit

    def serve(ns, srv, types_):
        if omitted(f"/{ns}/{srv}"):
            return
        req_t, resp_t = types_
        rq = Topic(dp, f"rq/{ns}/{srv}Request", req_t, qos=svc_qos)
        rr = Topic(dp, f"rr/{ns}/{srv}Reply", resp_t, qos=svc_qos)
        services.append((f"/{ns}/{srv}", DataReader(dp, rq, qos=svc_qos), DataWriter(dp, rr, qos=svc_qos), resp_t))

    full_state = []
    for r in robots:
        if not omitted(f"/{r}/cmd_full_state"):
            t = Topic(dp, f"rt/{r}/cmd_full_state", FullState, qos=topic_qos)
            full_state.append((r, DataReader(dp, t, qos=topic_qos)))
        for srv, types_ in PER_ROBOT:
            serve(r, srv, types_)
    for srv, types_ in ALL:  # emergency last: the readiness check
        serve("all", srv, types_)
    emit(kind="ready", robots=robots, domain=args.domain)
    t_ready = time.monotonic()
    received = {}  # service name -> requests received
    later = []  # (due time, service name, writer, response, delay)

    while not stop and time.monotonic() - t0 < args.timeout:
        if args.exit_after is not None and time.monotonic() - t_ready >= args.exit_after:
            emit(kind="exit", after_s=args.exit_after)
            log.close()
            # Delete every entity now, so the peers get the disposals at once.
            services.clear()
            full_state.clear()
            dp.__del__()  # dds_delete of the participant: disposes all its endpoints
            time.sleep(0.1)
            os._exit(0)
        busy = False
        now = time.monotonic()
        for item in [x for x in later if x[0] <= now]:
            later.remove(item)
            _, name, writer, resp, delay = item
            writer.write(resp)
            emit(kind="reply", service=name, delay_s=delay)
        # Setpoints first: a FullState sent just before a service call and taken in the
        # same pass is logged before it, as it was sent (each pass takes both kinds).
        for r, reader in full_state:
            for m in reader.take(N=100):
                if not isinstance(m, FullState):
                    continue  # an InvalidSample: a writer went away
                busy = True
                p, v, a = m.pose.position, m.twist.linear, m.acc
                q = m.pose.orientation
                emit(
                    kind="full_state",
                    robot=r,
                    stamp=m.header.stamp.sec + m.header.stamp.nanosec * 1e-9,
                    frame_id=m.header.frame_id,
                    pos=[p.x, p.y, p.z],
                    quat=[q.x, q.y, q.z, q.w],
                    vel=[v.x, v.y, v.z],
                    acc=[a.x, a.y, a.z],
                )
        for name, reader, writer, resp_t in services:
            for req in reader.take(N=10):
                if not hasattr(req, "guid"):
                    continue  # an InvalidSample: a writer went away
                busy = True
                emit(kind="service", service=name, request=to_plain(req))
                received[name] = received.get(name, 0) + 1
                resp = resp_t(guid=req.guid, seq=req.seq, structure_needs_at_least_one_member=0)
                refused = lookup(refuse, name)
                delay = lookup(delays, name)
                if refused is not None and received[name] <= refused:
                    emit(kind="unanswered", service=name, request_no=received[name])
                elif delay:
                    later.append((time.monotonic() + delay, name, writer, resp, delay))
                else:
                    writer.write(resp)
        if not busy:
            time.sleep(0.002)
    emit(kind="stopped")
    log.close()
    return 0


if __name__ == "__main__":
    sys.exit(main())
