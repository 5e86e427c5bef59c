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
                              [--latency S] [--firmware --truth FILE [firmware options]]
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
  --latency S         every answer S seconds late (added to --delay; default 0). With
                      --firmware a command takes effect when it is answered, so this is
                      also the radio path's latency; an unanswered request (--drop,
                      --refuse: a lost call) reaches no drone.

Firmware mode (`--firmware`; docs/crazyflie-standin.md): behind the services, one
simulated Crazyflie per robot as its firmware behaves (tests/peers/crazyflie_model.py,
crazyflie_planner.py, firmware_swarm.py): `cmd_full_state` tracking, the supervisor's
watchdog (level-out after 0.5 s without a setpoint, motors off and locked after 2 s),
the high-level commander (takeoff, land, go_to, trajectories, group masks, `/all/`),
`notify_setpoints_stop`, emergency, the battery. It closes the loop: it publishes the
drones' true positions on `/poses` (motion_capture_tracking's NamedPoseArray, names =
robot names, sensor QoS with a 10 ms deadline) and Crazyswarm2's per-robot status on
`/<name>/status` (crazyflie_interfaces/Status, reliable, keep last 10). Without
--firmware nothing of this runs and the log is the one above.
  --firmware            the simulated drones (needs --truth or runs without a truth log)
  --truth FILE          the truth log (JSON lines; see firmware_swarm.py)
  --crazyflies-yaml F   the robots (enabled ones) and their initial_position from F, the
                        file the Crazyswarm2 server is started with (--robots optional)
  --initial NAME=X,Y,Z  where a robot sits (m; default the YAML's, else 0,0,floor)
  --floor-z M           floor height, m (default 0)
  --group NAME=MASK     a robot's firmware group_mask (`cf1=0x01`; default 0: no group,
                        so only mask-0 commands reach it)
  --battery NAME=V      a robot's battery at V volts resting (default 4.2: full)
  --battery-drain-s NAME=S  full to empty in S s of motor time (default 420)
  --drift NAME=VX,VY,VZ its position estimate drifts at this rate (m/s): it flies off
                        its setpoints in truth (and on /poses) by that much per second
  --status-hz HZ        rate of /<name>/status (default 1: Crazyswarm2's default)
  --status-stop NAME=S  that robot's status stops S s after `ready` (the rest goes on)
  --poses-hz HZ         rate of /poses (default 100)
  --poses-freeze-after S  from S s after `ready` /poses repeats the positions it had
                        (bit-identical, stamps still advancing): a frozen tracker
  --external-poses      the drones' estimators are fed from /poses, which another
                        program publishes (brswarm's bridge reading NatNet itself, as
                        the Crazyswarm2 server feeds motion_capture_tracking's poses to
                        the drones): the stand-in reads /poses instead of publishing it;
                        a drone's estimate follows its latest pose (its drift is
                        corrected), and each second a line `external-poses` per robot
                        gives how many it got and the last one
  --poses-noise-m M     /poses carries Gaussian noise of M m per axis (seeded), as a real
                        mocap's poses do (default 0: the exact truth; a noise-free pose of a
                        still drone repeats bit for bit, which the mocap service counts as
                        a frozen stream: the stack's runs pass 0.0002)
  --server-down-after S   S s after `ready` the server goes away (its participant and
                        every endpoint deleted: services, cmd_full_state, status; logs
                        `server-down`) while the drones fly on and /poses goes on
  --server-back-after S   and comes back S s after it went down (`server-up`; a new
                        participant, the same endpoints, `/all/emergency` last again)
"""
import argparse
import os
import random
import sys
import time
from dataclasses import dataclass, field

# first: points Cyclone DDS at loopback before cyclonedds loads
from peer_common import Duration, Header, JsonLog, Point, Pose, Vector3, add_common_args, idl_struct, stop_on_signals
from cyclonedds.core import Policy, Qos
from cyclonedds.domain import DomainParticipant
from cyclonedds.idl import IdlStruct
from cyclonedds.idl.types import array, float32, int64, sequence, uint8, uint16, uint32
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


@dataclass
class Status(IdlStruct, typename="crazyflie_interfaces::msg::dds_::Status_"):
    """crazyflie_interfaces/msg/Status.msg (Crazyswarm2 f6154e2): published by
    crazyflie_server on `/<name>/status` (frame_id = the robot's name)."""

    header: Header = field(default_factory=Header)
    supervisor_info: uint16 = 0
    battery_voltage: float32 = 0.0
    pm_state: uint8 = 0
    rssi: uint8 = 0
    num_rx_broadcast: uint32 = 0
    num_tx_broadcast: uint32 = 0
    num_rx_unicast: uint32 = 0
    num_tx_unicast: uint32 = 0
    latency_unicast: uint16 = 0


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


def vector(text):
    """`1,2,0.3` -> [1.0, 2.0, 0.3]."""
    xs = [float(v) for v in text.split(",")]
    if len(xs) != 3 or not all(x == x and abs(x) != float("inf") for x in xs):
        raise ValueError(text)
    return xs


def yaml_robots(path):
    """The enabled robots of a Crazyswarm2 crazyflies.yaml: [(name, initial position m)]."""
    import yaml  # PyYAML (tests/requirements.txt), only for --crazyflies-yaml

    with open(path) as f:
        doc = yaml.safe_load(f) or {}
    out = []
    for name, robot in (doc.get("robots") or {}).items():
        if robot and robot.get("enabled", True):
            pos = robot.get("initial_position") or [0.0, 0.0, 0.0]
            out.append((str(name), [float(x) for x in pos]))
    return out


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--robots", default=None)
    add_common_args(ap, timeout_s=120.0, log_required=True)
    ap.add_argument("--delay", action="append", default=[], metavar="SERVICE=S")
    ap.add_argument("--drop", action="append", default=[], metavar="SERVICE")
    ap.add_argument("--refuse", action="append", default=[], metavar="SERVICE=N")
    ap.add_argument("--exit-after", type=float, default=None, metavar="S")
    ap.add_argument("--omit", action="append", default=[], metavar="SERVICE")
    ap.add_argument("--latency", type=float, default=0.0, metavar="S")
    ap.add_argument("--firmware", action="store_true")
    ap.add_argument("--truth", default=None, metavar="FILE")
    ap.add_argument("--crazyflies-yaml", default=None, metavar="FILE")
    ap.add_argument("--initial", action="append", default=[], metavar="NAME=X,Y,Z")
    ap.add_argument("--floor-z", type=float, default=0.0, metavar="M")
    ap.add_argument("--group", action="append", default=[], metavar="NAME=MASK")
    ap.add_argument("--battery", action="append", default=[], metavar="NAME=V")
    ap.add_argument("--battery-drain-s", action="append", default=[], metavar="NAME=S")
    ap.add_argument("--drift", action="append", default=[], metavar="NAME=VX,VY,VZ")
    ap.add_argument("--status-hz", type=float, default=1.0, metavar="HZ")
    ap.add_argument("--status-stop", action="append", default=[], metavar="NAME=S")
    ap.add_argument("--poses-hz", type=float, default=100.0, metavar="HZ")
    ap.add_argument("--poses-freeze-after", type=float, default=None, metavar="S")
    ap.add_argument("--poses-noise-m", type=float, default=0.0, metavar="M")
    ap.add_argument("--external-poses", action="store_true")
    ap.add_argument("--server-down-after", type=float, default=None, metavar="S")
    ap.add_argument("--server-back-after", type=float, default=None, metavar="S")
    args = ap.parse_args()

    def pairs(opt, items, conv, check_negative=True):
        out = {}
        for item in items:
            name, sep, value = item.partition("=")
            if not sep or not name:
                ap.error(f"--{opt} {item!r}: expected NAME=VALUE")
            try:
                out[name] = conv(value)
            except ValueError:
                ap.error(f"--{opt} {item!r}: {value!r} is not a number")
            if check_negative and out[name] < 0:
                ap.error(f"--{opt} {item!r}: must not be negative")
        return out

    delays = pairs("delay", args.delay, float)
    refuse = pairs("refuse", args.refuse, int)
    for name in args.drop:
        refuse[name] = float("inf")
    if args.latency < 0:
        ap.error("--latency: must not be negative")
    for opt in ("status_hz", "poses_hz"):
        if not getattr(args, opt) > 0:
            ap.error(f"--{opt.replace('_', '-')}: must be > 0")
    if not args.poses_noise_m >= 0:
        ap.error("--poses-noise-m: must not be negative")

    def lookup(table, full):
        # full name first, then the short name (last component)
        if full in table:
            return table[full]
        return table.get(full.rsplit("/", 1)[-1])

    placed = yaml_robots(args.crazyflies_yaml) if args.crazyflies_yaml else []
    if args.robots is not None:
        robots = [r for r in args.robots.split(",") if r]
    elif placed:
        robots = [name for name, _ in placed]
    else:
        ap.error("--robots or --crazyflies-yaml (with enabled robots) is required")
    initial = {name: pos for name, pos in placed}
    initial.update(pairs("initial", args.initial, vector, check_negative=False))
    groups = pairs("group", args.group, lambda v: int(v, 0))
    if any(g > 255 for g in groups.values()):
        ap.error("--group: a mask is 0..0xff")
    drain = pairs("battery-drain-s", args.battery_drain_s, float)
    if any(not d > 0 for d in drain.values()):
        ap.error("--battery-drain-s: must be > 0")
    status_stop = pairs("status-stop", args.status_stop, float)

    stop = stop_on_signals()
    log = JsonLog(args.log, stamped=True)
    t0 = log.t0
    emit = log.emit

    swarm = None
    if args.firmware:
        from firmware_swarm import FirmwareSwarm

        swarm = FirmwareSwarm(
            [(r, initial.get(r, [0.0, 0.0, args.floor_z])) for r in robots],
            args.truth,
            floor_z=args.floor_z,
            groups=groups,
            battery_v=pairs("battery", args.battery, float),
            drain_s=drain,
            drift=pairs("drift", args.drift, vector, check_negative=False),
        )

    xcdr1 = Policy.DataRepresentation(use_cdrv0_representation=True)
    svc_qos = Qos(Policy.Reliability.Reliable(1_000_000_000), Policy.History.KeepLast(10), xcdr1)
    # rclcpp SystemDefaultsQoS: reliable, volatile, keep last.
    topic_qos = Qos(Policy.Reliability.Reliable(1_000_000_000), Policy.History.KeepLast(100), xcdr1)
    # crazyflie_server: create_publisher(name + "/status", 10): reliable, volatile, keep last 10.
    status_qos = Qos(Policy.Reliability.Reliable(1_000_000_000), Policy.History.KeepLast(10), xcdr1)

    def omitted(full):
        return full in args.omit or full.rsplit("/", 1)[-1] in args.omit

    class Server:
        """The server's participant and endpoints (made again when it comes back)."""

        def __init__(self):
            self.dp = DomainParticipant(args.domain)
            self.entities = []  # every entity but the participant, in creation order
            self.services = []  # (ros name, reader, writer, response type)
            self.full_state = []  # (robot, reader)
            self.status = []  # (robot, writer)
            for r in robots:
                if not omitted(f"/{r}/cmd_full_state"):
                    t = self.topic(f"rt/{r}/cmd_full_state", FullState, topic_qos)
                    self.full_state.append((r, self.keep(DataReader(self.dp, t, qos=topic_qos))))
                if swarm is not None:
                    t = self.topic(f"rt/{r}/status", Status, status_qos)
                    self.status.append((r, self.keep(DataWriter(self.dp, t, qos=status_qos))))
                for srv, types_ in PER_ROBOT:
                    self.serve(r, srv, types_)
            for srv, types_ in ALL:  # emergency last: the readiness check
                self.serve("all", srv, types_)

        def keep(self, entity):
            self.entities.append(entity)
            return entity

        def topic(self, name, type_, qos):
            return self.keep(Topic(self.dp, name, type_, qos=qos))

        def serve(self, ns, srv, types_):
            if omitted(f"/{ns}/{srv}"):
                return
            req_t, resp_t = types_
            rq = self.topic(f"rq/{ns}/{srv}Request", req_t, svc_qos)
            rr = self.topic(f"rr/{ns}/{srv}Reply", resp_t, svc_qos)
            reader = self.keep(DataReader(self.dp, rq, qos=svc_qos))
            writer = self.keep(DataWriter(self.dp, rr, qos=svc_qos))
            self.services.append((f"/{ns}/{srv}", reader, writer, resp_t))

        def delete(self):
            """dds_delete of every entity, then the participant: peers see the endpoints go."""
            self.services.clear()
            self.full_state.clear()
            self.status.clear()
            for e in reversed(self.entities):
                e.__del__()
            self.entities.clear()
            self.dp.__del__()

    server = Server()
    mocap = None
    if swarm is not None:
        # motion_capture_tracking's /poses, on a participant of its own (it outlives the server)
        from cyclonedds.util import duration
        from peer_common import Quaternion
        from poses_publisher import NamedPose, NamedPoseArray

        mocap_dp = DomainParticipant(args.domain)
        poses_qos = Qos(
            Policy.Reliability.BestEffort,
            Policy.History.KeepLast(1),
            Policy.Deadline(duration(milliseconds=10)),
            xcdr1,
        )
        poses_topic = Topic(mocap_dp, "rt/poses", NamedPoseArray, qos=poses_qos)
        if args.external_poses:
            # the server's side of /poses: read them, as crazyflie_server does
            reader_qos = Qos(Policy.Reliability.BestEffort, Policy.History.KeepLast(10), xcdr1)
            external = DataReader(mocap_dp, poses_topic, qos=reader_qos)
        else:
            mocap = DataWriter(mocap_dp, poses_topic, qos=poses_qos)
    external_count = {}  # robot -> poses received (--external-poses)
    external_last = {}  # robot -> its last pose
    next_external_log = 1.0
    t_ready = time.monotonic()
    # `wall`: the wall clock the headers are stamped with, so a peer can place them
    emit(kind="ready", robots=robots, domain=args.domain, wall=time.time())
    received = {}  # service name -> requests received
    later = []  # (due time, service name, writer, response, delay, request)
    next_poses = next_status = 0.0
    frozen = None  # the poses /poses repeats once frozen
    pose_noise = random.Random(1)

    def measured(p):
        if args.poses_noise_m == 0:
            return Point(*p)
        return Point(*(x + pose_noise.gauss(0.0, args.poses_noise_m) for x in p))
    froze_logged = False
    down_at = None  # when the server went down (s since ready)
    status_seq = 0

    def answer(name, writer, resp, req):
        if swarm is not None:
            swarm.request(name, req)
        writer.write(resp)

    while not stop and time.monotonic() - t0 < args.timeout:
        since_ready = time.monotonic() - t_ready
        if args.exit_after is not None and since_ready >= args.exit_after:
            emit(kind="exit", after_s=args.exit_after)
            log.close()
            if swarm is not None:
                swarm.close()
            # Delete every entity now, so the peers get the disposals at once.
            if server is not None:
                server.delete()
            time.sleep(0.1)
            os._exit(0)
        if server is not None and args.server_down_after is not None and down_at is None:
            if since_ready >= args.server_down_after:
                server.delete()
                server = None
                later.clear()  # the answers it owed die with it
                down_at = since_ready
                emit(kind="server-down", after_s=args.server_down_after, wall=time.time())
        if server is None and args.server_back_after is not None and since_ready - down_at >= args.server_back_after:
            server = Server()
            emit(kind="server-up", after_s=args.server_back_after)
        busy = False
        now = time.monotonic()
        if swarm is not None:
            swarm.advance(now - t0)
            sim_t = swarm.t
            if args.external_poses:
                for msg in external.take(N=50):
                    for named in getattr(msg, "poses", []):
                        cf = swarm.drones.get(named.name)
                        if cf is None:
                            continue
                        p = named.pose.position
                        cf.external_position((p.x, p.y, p.z))
                        external_count[named.name] = external_count.get(named.name, 0) + 1
                        external_last[named.name] = [round(p.x, 4), round(p.y, 4), round(p.z, 4)]
                if sim_t >= next_external_log:
                    next_external_log += 1.0
                    for r in swarm.drones:
                        swarm.emit(kind="external-poses", robot=r, count=external_count.get(r, 0), last=external_last.get(r))
            elif sim_t >= next_poses:
                next_poses = max(next_poses + 1.0 / args.poses_hz, sim_t)
                stamp = time.time()
                if frozen is None or args.poses_freeze_after is None or since_ready < args.poses_freeze_after:
                    frozen = [NamedPose(n, Pose(measured(cf.p), Quaternion(0.0, 0.0, 0.0, 1.0))) for n, cf in swarm.drones.items()]
                elif not froze_logged:
                    froze_logged = True
                    emit(kind="poses-frozen", after_s=args.poses_freeze_after)
                mocap.write(NamedPoseArray(header=Header(stamp=_stamp(stamp), frame_id="world"), poses=frozen))
            if server is not None and sim_t >= next_status:
                next_status = max(next_status + 1.0 / args.status_hz, sim_t)
                status_seq += 1
                for r, writer in server.status:
                    cf = swarm.drones[r]
                    if r in status_stop and since_ready >= status_stop[r]:
                        continue
                    if cf.pm_state == 4:  # PM_STATE_SHUTDOWN: the drone is off
                        continue
                    rx, cf.rx = cf.rx, 0
                    writer.write(
                        Status(
                            header=Header(stamp=_stamp(time.time()), frame_id=r),
                            supervisor_info=cf.supervisor_info(sim_t),
                            battery_voltage=cf.battery_v(),
                            pm_state=cf.pm_state,
                            rssi=40,
                            num_rx_unicast=rx,
                            num_tx_unicast=rx,
                            latency_unicast=min(65535, int(round(args.latency * 1000))),
                        )
                    )
        for item in [x for x in later if x[0] <= now]:
            later.remove(item)
            _, name, writer, resp, delay, req = item
            answer(name, writer, resp, req)
            emit(kind="reply", service=name, delay_s=delay)
        if server is None:
            time.sleep(0.002)
            continue
        # Setpoints first: a FullState sent just before a service call and taken in the
        # same pass is logged before it, as it was sent (each pass takes both kinds).
        for r, reader in server.full_state:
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
                if swarm is not None:
                    swarm.full_state(r, [p.x, p.y, p.z], [v.x, v.y, v.z], [a.x, a.y, a.z])
        for name, reader, writer, resp_t in server.services:
            for req in reader.take(N=10):
                if not hasattr(req, "guid"):
                    continue  # an InvalidSample: a writer went away
                busy = True
                plain = to_plain(req)
                emit(kind="service", service=name, request=plain)
                received[name] = received.get(name, 0) + 1
                resp = resp_t(guid=req.guid, seq=req.seq, structure_needs_at_least_one_member=0)
                refused = lookup(refuse, name)
                delay = (lookup(delays, name) or 0.0) + args.latency
                if refused is not None and received[name] <= refused:
                    emit(kind="unanswered", service=name, request_no=received[name])
                elif delay:
                    later.append((time.monotonic() + delay, name, writer, resp, delay, plain))
                else:
                    answer(name, writer, resp, plain)
        if not busy:
            time.sleep(0.002)
    emit(kind="stopped")
    log.close()
    if swarm is not None:
        swarm.close()
    return 0


def _stamp(t):
    """A builtin_interfaces Time of wall-clock seconds `t`."""
    from peer_common import Time

    return Time(int(t), int((t % 1) * 1e9))


if __name__ == "__main__":
    sys.exit(main())
