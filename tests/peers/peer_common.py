"""The set-up the DDS peers share (`crazyswarm2_server.py`, `poses_publisher.py`).

Import it before anything of `cyclonedds`: it points Cyclone DDS at loopback (unless the
caller set CYCLONEDDS_URI) before the library reads its configuration. It holds the ROS 2
message types both peers put on the wire (and `idl_struct` to make more) (named as rosidl names them on DDS), the
`--domain` / `--timeout` / `--log` options, the stop-on-SIGTERM/SIGINT flag and the
JSON-lines log writer.
"""
import json
import os
import signal
import time
import types
from dataclasses import dataclass, field

LOOPBACK_URI = (
    "<CycloneDDS><Domain id='any'><General><Interfaces>"
    "<NetworkInterface address='127.0.0.1'/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<MaxAutoParticipantIndex>40</MaxAutoParticipantIndex>"
    "<Peers><Peer address='127.0.0.1'/></Peers></Discovery></Domain></CycloneDDS>"
)
if "CYCLONEDDS_URI" not in os.environ:
    os.environ["CYCLONEDDS_URI"] = LOOPBACK_URI

from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl.types import float64, int32, uint32  # noqa: E402


def idl_struct(typename, fields, defaults=None):
    """A dataclass `IdlStruct` called `typename` on the wire, with `fields` (name -> IDL
    type, in wire order) and their `defaults` (name -> value; none: a required field)."""
    body = {"__annotations__": dict(fields), **(defaults or {})}
    name = typename.rsplit("::", 1)[-1].rstrip("_")
    cls = types.new_class(name, (IdlStruct,), {"typename": typename}, lambda ns: ns.update(body))
    return dataclass(cls)


def _seconds(typename):
    """`sec` and `nanosec`: the shape of builtin_interfaces' Time and Duration."""
    return idl_struct(typename, {"sec": int32, "nanosec": uint32}, {"sec": 0, "nanosec": 0})


def _xyz(typename):
    """`x`, `y`, `z` (float64): the shape of geometry_msgs' Point and Vector3."""
    return idl_struct(typename, {"x": float64, "y": float64, "z": float64}, {"x": 0.0, "y": 0.0, "z": 0.0})


# --- ROS 2 types, named as rosidl names them on DDS -------------------------------------
Time = _seconds("builtin_interfaces::msg::dds_::Time_")
Duration = _seconds("builtin_interfaces::msg::dds_::Duration_")
Point = _xyz("geometry_msgs::msg::dds_::Point_")
Vector3 = _xyz("geometry_msgs::msg::dds_::Vector3_")


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time = field(default_factory=Time)
    frame_id: str = ""


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: float64 = 0.0
    y: float64 = 0.0
    z: float64 = 0.0
    w: float64 = 1.0


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point = field(default_factory=Point)
    orientation: Quaternion = field(default_factory=Quaternion)


def add_common_args(ap, timeout_s, log_required):
    """`--domain N` (default ROS_DOMAIN_ID, else 0), `--timeout S` (default `timeout_s`)
    and `--log FILE` (required when `log_required`) on the parser `ap`."""
    ap.add_argument("--log", required=log_required)
    ap.add_argument("--domain", type=int, default=int(os.environ.get("ROS_DOMAIN_ID", "0") or 0))
    ap.add_argument("--timeout", type=float, default=timeout_s)


def stop_on_signals():
    """A list that gets an item on SIGTERM or SIGINT: the peer's loop runs while it is empty."""
    stop = []
    signal.signal(signal.SIGTERM, lambda *_: stop.append(1))
    signal.signal(signal.SIGINT, lambda *_: stop.append(1))
    return stop


class JsonLog:
    """One JSON object a line to `path` (line-buffered, so a test reads every line written);
    nothing when `path` is None. With `stamped`, each line gets `t`: the seconds since the
    log was opened, to 0.1 ms."""

    def __init__(self, path, stamped):
        self.file = open(path, "w", buffering=1) if path else None
        self.stamped = stamped
        self.t0 = time.monotonic()

    def emit(self, **kv):
        if self.file:
            if self.stamped:
                kv["t"] = round(time.monotonic() - self.t0, 4)
            self.file.write(json.dumps(kv) + "\n")

    def close(self):
        if self.file:
            self.file.close()
