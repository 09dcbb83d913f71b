"""Message <-> core dataclass conversion: pure functions, the only place that knows both sides.

:mod:`~bvr_nodes.nodes.convert.messages` builds and reads the messages;
:mod:`~bvr_nodes.nodes.convert.cdr` is the fast path of pre-serialised CDR bytes for the hot
topics. Every name is re-exported here (``convert.state_to_odom``, ``convert.encode_odom``).

| core | message | function(s) |
| --- | --- | --- |
| sim time (step count, s) | ``builtin_interfaces/Time`` | :func:`step_to_ns`, :func:`ns_to_time`, :func:`time_to_ns`, :func:`seconds_to_time`, :func:`time_to_seconds` |
| :class:`~bvr_nodes.core.flight.aircraft.AircraftState` | ``nav_msgs/Odometry`` | :func:`state_to_odom`, :func:`odom_to_state` |
| :class:`~bvr_nodes.core.flight.aircraft.AircraftState` | ``sensor_msgs/JointState`` | :func:`state_to_joint_state`, :func:`joint_state_to_state` |
| :class:`~bvr_nodes.core.flight.aircraft.Command` | ``sensor_msgs/Joy`` | :func:`joy_to_command`, :func:`command_to_joy`, :func:`joy_fire` |
| :class:`~bvr_nodes.core.sensing.sensors.SensorReport` | ``sensor_msgs/JointState`` | :func:`sensor_report_to_joint_state`, :func:`joint_state_to_sensor_report` |
| an aircraft's picture (:meth:`~bvr_nodes.core.simulation.world.World.tracks_report`) | ``std_msgs/String`` (JSON) | :func:`tracks_to_string`, :func:`string_to_tracks` |
| any named float vector | ``sensor_msgs/JointState`` | :func:`named_vector_to_joint_state`, :func:`joint_state_to_dict` |
| aircraft and missiles | ``visualization_msgs/Marker`` | :func:`aircraft_markers`, :func:`update_aircraft_markers`, :func:`missile_marker`, :func:`delete_marker` |
| pre-serialised hot-path messages | CDR ``bytes`` for ``Publisher.publish`` | :class:`PreSerialized`, :func:`odom_encoder`, :func:`encode_odom`, :func:`joint_state_encoder`, :func:`clock_encoder` (and :func:`parse_clock`) |

Stamps are integer nanoseconds: step ``k`` is stamped exactly ``k * STEP_NS`` (0.2 s steps),
never a float sum, so that the lockstep simulator can match a command's ``header.stamp`` with
``==`` and a bag of any length has no drift.

Odometry (REP-103/105): the pose is in ``map`` (ENU, metres, anchored at the scenario origin);
the twist is in the child frame ``<ac>/base_link`` (FLU body axes). The aircraft's attitude and
velocities come from JSBSim's local-level frame at the aircraft, the position from the tangent
plane at the origin; over a 100 km arena the two differ by less than 0.5 deg.
"""

from bvr_nodes.nodes.convert.cdr import (
    JointStateDecoder,
    PreSerialized,
    clock_encoder,
    encode_joy,
    encode_odom,
    encode_sensors,
    encode_state,
    exact_cdr,
    joint_state_encoder,
    joy_encoder,
    odom_encoder,
    parse_clock,
    parse_joint_state,
    parse_joy,
    ros_type_name,
    sensors_encoder,
    state_encoder,
)
from bvr_nodes.nodes.convert.messages import (
    AIRCRAFT_ARROW_M,
    BASE_LINK,
    FIRE_BUTTON,
    GROUND_TRUTH_VARIANCE,
    JOY_AXES,
    LABEL_HEIGHT_M,
    MAP_FRAME,
    MISSILE_SPHERE_M,
    NS_PER_S,
    SENSOR_FIELDS,
    STATE_FIELDS,
    STEP_NS,
    Colour,
    aircraft_markers,
    base_link,
    command_to_joy,
    delete_marker,
    dict_to_joint_state,
    ground_truth_covariance,
    joint_state_to_dict,
    joint_state_to_sensor_report,
    joint_state_to_state,
    joy_fire,
    joy_to_command,
    missile_marker,
    named_vector_to_joint_state,
    ns_to_time,
    odom_blocks,
    odom_to_state,
    seconds_to_time,
    sensor_report_to_joint_state,
    state_to_joint_state,
    state_to_odom,
    step_to_ns,
    string_to_tracks,
    time_to_ns,
    time_to_seconds,
    tracks_to_string,
    update_aircraft_markers,
)

__all__ = [
    "AIRCRAFT_ARROW_M",
    "BASE_LINK",
    "Colour",
    "FIRE_BUTTON",
    "GROUND_TRUTH_VARIANCE",
    "JOY_AXES",
    "JointStateDecoder",
    "LABEL_HEIGHT_M",
    "MAP_FRAME",
    "MISSILE_SPHERE_M",
    "NS_PER_S",
    "PreSerialized",
    "SENSOR_FIELDS",
    "STATE_FIELDS",
    "STEP_NS",
    "aircraft_markers",
    "base_link",
    "clock_encoder",
    "command_to_joy",
    "delete_marker",
    "dict_to_joint_state",
    "encode_joy",
    "encode_odom",
    "encode_sensors",
    "encode_state",
    "exact_cdr",
    "ground_truth_covariance",
    "joint_state_encoder",
    "joint_state_to_dict",
    "joint_state_to_sensor_report",
    "joint_state_to_state",
    "joy_encoder",
    "joy_fire",
    "joy_to_command",
    "missile_marker",
    "named_vector_to_joint_state",
    "ns_to_time",
    "odom_blocks",
    "odom_encoder",
    "odom_to_state",
    "parse_clock",
    "parse_joint_state",
    "parse_joy",
    "ros_type_name",
    "seconds_to_time",
    "sensor_report_to_joint_state",
    "sensors_encoder",
    "state_encoder",
    "state_to_joint_state",
    "state_to_odom",
    "step_to_ns",
    "string_to_tracks",
    "time_to_ns",
    "time_to_seconds",
    "tracks_to_string",
    "update_aircraft_markers",
]
