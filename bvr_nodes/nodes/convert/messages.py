"""Message <-> core dataclass conversion: build and read each message (the table: :mod:`bvr_nodes.nodes.convert`).

Stamps, frames and units: the package docstring.
"""

from __future__ import annotations

import json
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import fields

from builtin_interfaces.msg import Time
from nav_msgs.msg import Odometry
from sensor_msgs.msg import JointState, Joy
from std_msgs.msg import String
from visualization_msgs.msg import Marker

from bvr_nodes.core.common import frames
from bvr_nodes.core.flight.aircraft import FRAMES_PER_STEP, SIM_RATE_HZ, AircraftState, Command
from bvr_nodes.core.sensing.sensors import SensorReport

NS_PER_S = 1_000_000_000
#: Nanoseconds per agent step (12 frames at 60 Hz = 200 ms), an exact integer.
STEP_NS = FRAMES_PER_STEP * NS_PER_S // int(SIM_RATE_HZ)
assert STEP_NS * int(SIM_RATE_HZ) == FRAMES_PER_STEP * NS_PER_S, "agent step is not whole ns"

#: Frame ids (REP-105 names; the aircraft frame is prefixed with its name).
MAP_FRAME = "map"
BASE_LINK = "base_link"

#: ``Joy.axes`` order of ``<ac>/control`` and ``Joy.buttons`` index of the fire button.
JOY_AXES = ("aileron", "elevator", "rudder", "throttle")
FIRE_BUTTON = 0

_STATE_FIELDS = tuple(f.name for f in fields(AircraftState))
#: ``name[]`` of ``<ac>/state``: every AircraftState field, in declaration order.
STATE_FIELDS = _STATE_FIELDS
#: ``name[]`` of ``<ac>/sensors``: every SensorReport field.
SENSOR_FIELDS = SensorReport.field_names()


# --- time ------------------------------------------------------------------------------------

def step_to_ns(step: int) -> int:
    """Sim time of agent step ``step`` in integer nanoseconds."""
    return step * STEP_NS


def ns_to_time(ns: int, msg: Time | None = None) -> Time:
    """Integer nanoseconds -> ``builtin_interfaces/Time`` (filled into ``msg`` if given)."""
    msg = Time() if msg is None else msg
    msg.sec, msg.nanosec = divmod(int(ns), NS_PER_S)
    return msg


def time_to_ns(msg: Time) -> int:
    """``builtin_interfaces/Time`` -> integer nanoseconds (exact)."""
    return msg.sec * NS_PER_S + msg.nanosec


def seconds_to_time(t_s: float) -> Time:
    """Float seconds -> ``Time``, rounded to the nearest nanosecond (exact for k * 0.2 s)."""
    return ns_to_time(round(t_s * NS_PER_S))


def time_to_seconds(msg: Time) -> float:
    """``Time`` -> float seconds."""
    return msg.sec + msg.nanosec * 1e-9


# --- aircraft state --------------------------------------------------------------------------

def base_link(aircraft: str) -> str:
    """Body frame id of an aircraft: ``red`` -> ``red/base_link``."""
    return f"{aircraft}/{BASE_LINK}"


def odom_blocks(state: AircraftState) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """(pose: x y z qx qy qz qw, twist: vx vy vz wx wy wz) of :func:`state_to_odom`."""
    roll, pitch, yaw = frames.aero_to_enu_attitude(state.roll_rad, state.pitch_rad,
                                                   state.heading_rad)
    pose = (state.east_m, state.north_m, state.up_m, *frames.euler_to_quaternion(roll, pitch, yaw))
    twist = (*frames.frd_to_flu(state.u_mps, state.v_mps, state.w_mps),
             *frames.frd_to_flu(state.p_radps, state.q_radps, state.r_radps))
    return pose, twist


def state_to_odom(state: AircraftState, aircraft: str, stamp_ns: int,
                  msg: Odometry | None = None) -> Odometry:
    """AircraftState -> ``nav_msgs/Odometry`` (``map`` ENU pose, FLU body twist).

    Pass ``msg`` to refill a pre-built message. This is the simulator's ground truth: the
    covariances are diagonal with :data:`GROUND_TRUTH_VARIANCE` (exact, but not the all-zero
    matrix that filters such as robot_localization refuse as "no covariance given").
    """
    if msg is None:
        msg = Odometry()
        msg.header.frame_id = MAP_FRAME
        msg.child_frame_id = base_link(aircraft)
        ground_truth_covariance(msg)
    ns_to_time(stamp_ns, msg.header.stamp)
    (px, py, pz, qx, qy, qz, qw), (vx, vy, vz, wx, wy, wz) = odom_blocks(state)
    pose = msg.pose.pose
    pose.position.x, pose.position.y, pose.position.z = px, py, pz
    q = pose.orientation
    q.x, q.y, q.z, q.w = qx, qy, qz, qw
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    lin.x, lin.y, lin.z = vx, vy, vz
    ang.x, ang.y, ang.z = wx, wy, wz
    return msg


#: Variance (m², rad², (m/s)², (rad/s)²) on the diagonals of the odometry covariances.
GROUND_TRUTH_VARIANCE = 1e-9


def ground_truth_covariance(msg: Odometry) -> None:
    """Set ``msg``'s pose and twist covariances to the ground truth's (tiny, diagonal)."""
    diagonal = [GROUND_TRUTH_VARIANCE if i % 7 == 0 else 0.0 for i in range(36)]
    msg.pose.covariance = diagonal
    msg.twist.covariance = diagonal


def _rotate(qx: float, qy: float, qz: float, qw: float,
            vx: float, vy: float, vz: float) -> tuple[float, float, float]:
    """Rotate vector v by unit quaternion q (body -> parent frame)."""
    # v' = v + 2 w (q x v) + 2 q x (q x v)
    tx = 2.0 * (qy * vz - qz * vy)
    ty = 2.0 * (qz * vx - qx * vz)
    tz = 2.0 * (qx * vy - qy * vx)
    return (vx + qw * tx + (qy * tz - qz * ty),
            vy + qw * ty + (qz * tx - qx * tz),
            vz + qw * tz + (qx * ty - qy * tx))


def odom_to_state(msg: Odometry, plane: frames.LocalTangentPlane | None = None) -> AircraftState:
    """``nav_msgs/Odometry`` -> AircraftState, for nodes that only hear odom.

    | field | source |
    | --- | --- |
    | position, attitude, body velocity and rates | exact inverse of :func:`state_to_odom` |
    | ENU velocity | body velocity rotated by the orientation |
    | lat, lon, altitude | ``plane.enu_to_geodetic`` (NaN without ``plane``) |
    | airspeed, alpha | from the body velocity (the simulator has no wind) |
    | mach, load factor | NaN: Odometry does not carry them (``<ac>/state`` does) |
    """
    pose = msg.pose.pose
    p, q = pose.position, pose.orientation
    roll, pitch, yaw = frames.quaternion_to_euler(q.x, q.y, q.z, q.w)
    roll_a, pitch_a, bearing = frames.enu_to_aero_attitude(roll, pitch, yaw)
    lin, ang = msg.twist.twist.linear, msg.twist.twist.angular
    u, v, w = frames.flu_to_frd(lin.x, lin.y, lin.z)
    pr, qr, rr = frames.flu_to_frd(ang.x, ang.y, ang.z)
    ve, vn, vu = _rotate(q.x, q.y, q.z, q.w, lin.x, lin.y, lin.z)
    if plane is not None:
        lat, lon, alt = plane.enu_to_geodetic(p.x, p.y, p.z)
    else:
        lat = lon = alt = math.nan
    return AircraftState(
        time_s=time_to_seconds(msg.header.stamp), lat_rad=lat, lon_rad=lon,
        east_m=p.x, north_m=p.y, up_m=p.z, altitude_m=alt,
        roll_rad=roll_a, pitch_rad=pitch_a, heading_rad=bearing,
        u_mps=u, v_mps=v, w_mps=w, v_east_mps=ve, v_north_mps=vn, v_up_mps=vu,
        p_radps=pr, q_radps=qr, r_radps=rr,
        airspeed_mps=math.sqrt(u * u + v * v + w * w), mach=math.nan, load_factor_g=math.nan,
        alpha_rad=math.atan2(w, u),
    )


def state_to_joint_state(state: AircraftState, stamp_ns: int,
                         msg: JointState | None = None) -> JointState:
    """AircraftState -> JointState with every field by name (``<ac>/state``), frame ``map``."""
    if msg is None:
        return named_vector_to_joint_state(
            _STATE_FIELDS, [getattr(state, n) for n in _STATE_FIELDS], stamp_ns, MAP_FRAME)
    ns_to_time(stamp_ns, msg.header.stamp)
    msg.position = [getattr(state, n) for n in _STATE_FIELDS]
    return msg


def joint_state_to_state(msg: JointState) -> AircraftState:
    """Inverse of :func:`state_to_joint_state`; raises ``ValueError`` on unknown/missing names."""
    values = joint_state_to_dict(msg)
    unknown = sorted(set(values) - set(_STATE_FIELDS))
    missing = [n for n in _STATE_FIELDS if n not in values]
    if unknown or missing:
        raise ValueError(f"not an aircraft state: unknown {unknown}, missing {missing}")
    return AircraftState(**values)


# --- commands --------------------------------------------------------------------------------

def joy_to_command(msg: Joy) -> tuple[Command, bool]:
    """``sensor_msgs/Joy`` axes [aileron, elevator, rudder, throttle] -> (Command, clamped).

    Raises ``ValueError`` naming the problem (wrong length, non-finite axis); the caller then
    holds the previous command.
    """
    return Command.from_axes(msg.axes)


def joy_fire(msg: Joy) -> bool:
    """Whether ``buttons[FIRE_BUTTON]`` is pressed (absent -> not pressed)."""
    return len(msg.buttons) > FIRE_BUTTON and msg.buttons[FIRE_BUTTON] != 0


def command_to_joy(command: Command, stamp_ns: int, fire: bool = False,
                   frame_id: str = "") -> Joy:
    """Command -> ``sensor_msgs/Joy`` for ``<ac>/control``, stamped with the state's time."""
    msg = Joy()
    ns_to_time(stamp_ns, msg.header.stamp)
    msg.header.frame_id = frame_id
    msg.axes = [float(a) for a in command.as_tuple()]
    msg.buttons = [1 if fire else 0]
    return msg


# --- named vectors ---------------------------------------------------------------------------

def named_vector_to_joint_state(names: Sequence[str], values: Iterable[float], stamp_ns: int,
                                frame_id: str = "") -> JointState:
    """Stamped named float vector as a JointState (``name[]`` + ``position[]``).

    Used for ``<ac>/sensors``, ``<ac>/situation``, ``<ac>/setpoint``, ``<ac>/tactic`` and
    ``/simulator/stats``; ``velocity`` and ``effort`` stay empty. NaN means "not known".
    """
    msg = JointState()
    ns_to_time(stamp_ns, msg.header.stamp)
    msg.header.frame_id = frame_id
    msg.name = list(names)
    msg.position = [float(v) for v in values]
    if len(msg.name) != len(msg.position):
        raise ValueError(f"{len(msg.name)} names but {len(msg.position)} values")
    return msg


def joint_state_to_dict(msg: JointState) -> dict[str, float]:
    """JointState ``name[]`` / ``position[]`` -> ``{name: value}`` (raises on length mismatch)."""
    if len(msg.name) != len(msg.position):
        raise ValueError(f"{len(msg.name)} names but {len(msg.position)} positions")
    return dict(zip(msg.name, msg.position))


def dict_to_joint_state(values: Mapping[str, float], stamp_ns: int,
                        frame_id: str = "") -> JointState:
    """``{name: value}`` -> JointState, in the mapping's order."""
    return named_vector_to_joint_state(list(values), list(values.values()), stamp_ns, frame_id)


# --- sensors ---------------------------------------------------------------------------------

def sensor_report_to_joint_state(report: SensorReport, stamp_ns: int) -> JointState:
    """SensorReport -> JointState by field name (bools as 0/1, unknown as NaN)."""
    return named_vector_to_joint_state(SensorReport.field_names(), report.as_floats(), stamp_ns,
                                       MAP_FRAME)


def joint_state_to_sensor_report(msg: JointState) -> SensorReport:
    """Inverse of :func:`sensor_report_to_joint_state`; unknown names raise ``ValueError``."""
    if len(msg.name) != len(msg.position):
        raise ValueError(f"{len(msg.name)} names but {len(msg.position)} positions")
    return SensorReport.from_floats(msg.name, msg.position)


# --- tracks ----------------------------------------------------------------------------------

def tracks_to_string(report: Mapping, stamp_ns: int) -> String:
    """``<ac>/tracks``: the picture as JSON, with ``stamp_ns`` (String has no header; NaN and
    infinities as ``null``, which strict JSON readers accept)."""
    def clean(v):
        if isinstance(v, float) and not math.isfinite(v):
            return None
        if isinstance(v, dict):
            return {k: clean(x) for k, x in v.items()}
        if isinstance(v, list):
            return [clean(x) for x in v]
        return v

    return String(data=json.dumps({"stamp_ns": int(stamp_ns), **clean(dict(report))},
                                  allow_nan=False))


def string_to_tracks(msg: String) -> dict:
    """Inverse of :func:`tracks_to_string` (``ValueError`` on anything but its JSON object)."""
    data = json.loads(msg.data)
    if not isinstance(data, dict) or not isinstance(data.get("tracks"), list):
        raise ValueError("<ac>/tracks: expected a JSON object with a 'tracks' list")  # noqa: TRY004
    return data


# --- markers ---------------------------------------------------------------------------------

#: Symbolic marker sizes (m): true to scale an aircraft would be invisible in a 100 km scene.
AIRCRAFT_ARROW_M = (1500.0, 250.0, 250.0)
MISSILE_SPHERE_M = 400.0
LABEL_HEIGHT_M = 600.0

Colour = tuple[float, float, float, float]


def _marker(ns: str, marker_id: int, kind: int, stamp_ns: int, colour: Colour) -> Marker:
    m = Marker(ns=ns, id=marker_id, type=kind, action=Marker.ADD)
    m.header.frame_id = MAP_FRAME
    ns_to_time(stamp_ns, m.header.stamp)
    m.color.r, m.color.g, m.color.b, m.color.a = colour
    return m


def aircraft_markers(name: str, index: int, state: AircraftState, colour: Colour,
                     stamp_ns: int) -> list[Marker]:
    """An ARROW along the nose (ns ``aircraft``) and a TEXT label (ns ``labels``), in ``map``."""
    arrow = _marker("aircraft", index, Marker.ARROW, stamp_ns, colour)
    arrow.scale.x, arrow.scale.y, arrow.scale.z = AIRCRAFT_ARROW_M
    label = _marker("labels", index, Marker.TEXT_VIEW_FACING, stamp_ns, colour)
    label.scale.z = LABEL_HEIGHT_M
    markers = [arrow, label]
    update_aircraft_markers(markers, name, state, colour, stamp_ns)
    return markers


def update_aircraft_markers(markers: list[Marker], name: str, state: AircraftState,
                            colour: Colour, stamp_ns: int) -> list[Marker]:
    """Move :func:`aircraft_markers`' pair to ``state`` in place (stamp, pose, colour, label
    text) and return it: building Marker objects anew costs more than the rest of a step's
    marker work."""
    (px, py, pz, qx, qy, qz, qw), _ = odom_blocks(state)
    arrow, label = markers
    label.text = f"{name} {state.altitude_m:.0f} m"
    for m, up in ((arrow, 0.0), (label, 2.0 * LABEL_HEIGHT_M)):
        ns_to_time(stamp_ns, m.header.stamp)
        m.color.r, m.color.g, m.color.b, m.color.a = colour
        m.pose.position.x, m.pose.position.y, m.pose.position.z = px, py, pz + up
        m.pose.orientation.x, m.pose.orientation.y = qx, qy
        m.pose.orientation.z, m.pose.orientation.w = qz, qw
    return markers


def missile_marker(missile, colour: Colour, stamp_ns: int) -> Marker:
    """A SPHERE (ns ``missiles``, id = ``missile_id``) at a core ``MissileState``'s position."""
    m = _marker("missiles", int(missile.missile_id), Marker.SPHERE, stamp_ns, colour)
    m.scale.x = m.scale.y = m.scale.z = MISSILE_SPHERE_M
    m.pose.position.x = float(missile.east_m)
    m.pose.position.y = float(missile.north_m)
    m.pose.position.z = float(missile.up_m)
    m.pose.orientation.w = 1.0
    return m


def delete_marker(ns: str, marker_id: int, stamp_ns: int) -> Marker:
    """A DELETE for a marker that is gone (a missile that hit or missed)."""
    m = Marker(ns=ns, id=marker_id, action=Marker.DELETE)
    m.header.frame_id = MAP_FRAME
    ns_to_time(stamp_ns, m.header.stamp)
    return m


