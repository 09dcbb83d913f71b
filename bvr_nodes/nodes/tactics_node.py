"""tactics_node: the tactic layer (paper section 2.3) — situation → maneuver → setpoint.

A thin adapter over :class:`~bvr_nodes.core.tactics.tactics.Tactician` (the policy, the
:class:`~bvr_nodes.core.tactics.tactics.DecisionGate` and the maneuver library, all in the core): every
``situation`` message is converted, decided, and its setpoint and posterior published with the
situation's stamp.

Topics (relative: ``tactics_node --ros-args -r __ns:=/red`` decides for red; QoS
:data:`~bvr_nodes.nodes.qos.CHAIN_QOS`)

| topic | type | dir | rate | content |
| --- | --- | --- | --- | --- |
| ``situation`` | sensor_msgs/JointState | in | every step (5 Hz sim) | Situation fields by name (NaN = unknown) |
| ``setpoint`` | sensor_msgs/JointState | out | one per situation, same stamp | heading_rad (compass, [0, 2π)), altitude_m (MSL), speed_mps, row (0..1), fire (0/1) |
| ``tactic`` | sensor_msgs/JointState | out | one per situation, same stamp | P(maneuver given this situation) by maneuver name, in Table 1 order; sums to 1 |

Parameters (read-only; a wrong type, an unknown choice, a value out of range, a missing or
unreadable file exits 2 with one stderr line naming the parameter)

| name | type | default | meaning |
| --- | --- | --- | --- |
| ``policy`` | string | ``bayes`` | ``bayes``: the Bayesian network; ``expert``: the expert rules (one-hot posterior); ``aggressive`` / ``disciplined`` / ``defensive``: a rule doctrine (:mod:`~bvr_nodes.core.tactics.doctrines`, one-hot posterior) |
| ``network_path`` | string | shipped ``bvr_nodes/models/tactics.bif`` | fitted network: a ``.bif`` / ``.xmlbif`` whose runtime tables ``<stem>.npz`` (and ``<stem>.json``) lie beside it, or that ``.npz`` itself; needed for ``bayes`` only |
| ``soft_evidence`` | bool | false | ``bayes``: feed the scores as membership degrees (virtual evidence) instead of hard states |
| ``maneuver_config`` | string | ``""`` | YAML mapping of :class:`~bvr_nodes.core.tactics.maneuvers.ManeuverConfig` keys; empty = the network's own (its metadata's ``maneuvers``: the shipped AI's ``config/tactics_ai.yaml``), a doctrine's own, else the defaults |
| ``decision_period_s`` | double [0, 600] | 1.0 | sim seconds between decisions, measured on the situation stamps; 0 = every step |
| ``hysteresis`` | double [0, 1] | 0.1 | posterior margin a new maneuver needs over the flown one to replace it |
| ``area_radius_m`` | double [1000, 2e6] | 100 000 | keep-in radius of the operational area about the ``map`` origin (the scenario's ``rules.area_radius_m``; a box: its inscribed circle); used by the doctrines and the disengage |
| ``disengage_when_empty`` | bool | false | ``bayes`` / ``expert``: with no missile left and none to support, disengage (tail escape kept inside the area) instead of the policy's maneuver; true forces it on, false leaves it as the network was trained (its metadata); the doctrines always do |

Decision rule: see :mod:`bvr_nodes.core.tactics.tactics` (decision period, hysteresis, Tail Escape
pre-emption, restart on a time jump). The ``tactic`` posterior is the policy's of each step; the
flown maneuver is logged when it changes. A situation with unknown field names is rejected
(logged, counted; no setpoint).

The node decides on the network's runtime tables
(:class:`~bvr_nodes.core.tactics.tactic_tables.TacticTables`, numpy only): importing pgmpy and pandas
would cost every tactics process ~410 MB and ~3.6 s at start-up.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path

from rcl_interfaces.msg import FloatingPointRange, ParameterDescriptor
from rclpy.exceptions import ParameterException
from rclpy.node import Node
from rclpy.serialization import deserialize_message
from sensor_msgs.msg import JointState

from bvr_nodes.core.common.config import ConfigError, to_dict
from bvr_nodes.core.sensing.situation import Situation
from bvr_nodes.core.tactics.doctrines import DoctrineConfig
from bvr_nodes.core.tactics.maneuvers import (
    MANEUVER_NAMES,
    ManeuverConfig,
    Setpoint,
    load_maneuver_config,
)
from bvr_nodes.core.tactics.tactic_tables import TacticTables
from bvr_nodes.core.tactics.tactics import (
    DECISION_PERIOD_RANGE_S,
    HYSTERESIS_RANGE,
    POLICIES,
    DecisionGate,
    Tactician,
)
from bvr_nodes.models import model_path
from bvr_nodes.nodes import convert, spin_node
from bvr_nodes.nodes.qos import CHAIN_QOS

__all__ = ["DecisionGate", "TacticsNode", "main"]  # DecisionGate: re-exported from the core

DEFAULT_NETWORK = model_path("tactics.bif")
#: Range of ``area_radius_m`` (the scenario's ``rules.area_radius_m`` range).
AREA_RADIUS_RANGE_M = (1000.0, 2_000_000.0)
#: Network metadata keys logged at start-up (the rest, e.g. the confusion matrix, stays in
#: the ``.json``).
METADATA_LOGGED = ("data_size", "prior", "seed", "accuracy")


class TacticsNode(Node):
    """See module docstring."""

    def __init__(self, **kwargs) -> None:
        # kwargs (namespace=...): crew_node hosts one per aircraft in its process.
        super().__init__("tactics_node", **kwargs)
        policy = self._declare("policy", "bayes", f"tactic policy, one of {POLICIES}")
        network = self._declare("network_path", DEFAULT_NETWORK,
                                "fitted tactic network (.bif/.xmlbif with its .npz beside "
                                "it, or the .npz); used by policy 'bayes'")
        soft = self._declare("soft_evidence", False,
                             "bayes: scores as membership degrees (virtual evidence)")
        config_path = self._declare("maneuver_config", "",
                                    "YAML of ManeuverConfig keys; empty = the network's own "
                                    "(its metadata), else the defaults")
        period_s = self._declare("decision_period_s", 1.0,
                                 "sim seconds between decisions (0 = every step)",
                                 *DECISION_PERIOD_RANGE_S)
        hysteresis = self._declare("hysteresis", 0.1, "posterior margin a new maneuver needs "
                                   "over the flown one (Tail Escape pre-empts)",
                                   *HYSTERESIS_RANGE)
        area_radius = self._declare("area_radius_m", DoctrineConfig().area_radius_m,
                                    "keep-in radius of the operational area about the map "
                                    "origin (doctrines, disengage)", *AREA_RADIUS_RANGE_M)
        disengage = self._declare("disengage_when_empty", False,
                                  "bayes/expert: disengage when out of missiles")
        if policy not in POLICIES:
            raise ConfigError(f"parameter policy: {policy!r} is not one of {POLICIES}")
        selector = _load_network(network) if policy == "bayes" else None
        self.tactician = Tactician(policy, selector, soft_evidence=soft,
                                   config=_load_maneuver_config(config_path),
                                   decision_period_s=period_s, hysteresis=hysteresis,
                                   doctrine_config=DoctrineConfig(area_radius_m=area_radius),
                                   disengage_when_empty=True if disengage else None)
        self.rejected = 0
        self.setpoint_pub = self.create_publisher(JointState, "setpoint", CHAIN_QOS)
        self.tactic_pub = self.create_publisher(JointState, "tactic", CHAIN_QOS)
        # Raw bytes in, pre-serialised bytes out (see situation_node).
        self._situation_dec = convert.JointStateDecoder(Situation.field_names())
        self._setpoint_enc = convert.joint_state_encoder(Setpoint.field_names())
        self._tactic_enc = convert.joint_state_encoder(MANEUVER_NAMES)
        self.create_subscription(JointState, "situation", self.on_situation, CHAIN_QOS,
                                 raw=True)
        if selector is not None:
            meta = {k: selector.metadata[k] for k in METADATA_LOGGED if k in selector.metadata}
            source = f"network {network} {json.dumps(meta)}"
        elif policy == "expert":
            source = "expert rules"
        else:
            source = f"doctrine {policy}"
        self.get_logger().info(
            f"deciding for {self.get_namespace()} with {source}; every {period_s} s, "
            f"hysteresis {hysteresis}, soft evidence {soft}; area radius {area_radius} m, "
            # What it flies with: the parameter, else the network's metadata (or a doctrine).
            f"disengage when empty "
            f"{self.tactician.disengage_when_empty or self.tactician.doctrine is not None}; "
            f"keep-in {self.tactician.keep_in_area}; "
            f"maneuvers {json.dumps(to_dict(self.tactician.config))}")

    def _declare(self, name: str, default: str | bool | float, description: str,
                 lo: float | None = None, hi: float | None = None) -> str | bool | float:
        """Declare a read-only parameter; a wrong type or range raises ConfigError naming it."""
        d = ParameterDescriptor(description=description, read_only=True)
        if lo is not None:
            d.floating_point_range = [FloatingPointRange(from_value=lo, to_value=hi, step=0.0)]
        try:
            value = self.declare_parameter(name, default, d).value
        except ParameterException as exc:
            raise ConfigError(f"parameter {name}: {exc}") from exc
        if lo is not None and not lo <= value <= hi:  # rclpy checks ranges only on set
            raise ConfigError(f"parameter {name}: {value} is out of range [{lo}, {hi}]")
        return value

    def on_situation(self, data: bytes) -> None:
        fast = self._situation_dec.decode(data)
        try:
            if fast is not None:
                stamp, sit = fast[0], Situation.from_floats(self._situation_dec.fields, fast[1])
            else:
                msg = deserialize_message(data, JointState)
                stamp = convert.time_to_ns(msg.header.stamp)
                sit = Situation.from_floats(msg.name, msg.position)
        except ValueError as exc:
            self.rejected += 1
            self.get_logger().warn(f"situation rejected ({self.rejected}): {exc}",
                                   throttle_duration_sec=1.0)
            return
        d = self.tactician.decide(sit, stamp)
        if d.changed:
            self.get_logger().info(f"t={stamp / convert.NS_PER_S:.1f} s: {d.why} → {d.maneuver} "
                                   f"(P={d.posterior[d.maneuver]:.2f})")
        self.setpoint_pub.publish(self._setpoint_enc.encode(stamp, d.setpoint.as_floats()))
        self.tactic_pub.publish(self._tactic_enc.encode(
            stamp, [float(d.posterior[m]) for m in MANEUVER_NAMES]))


def _load_network(path: str) -> TacticTables:
    if not path:
        raise ConfigError("parameter network_path: empty, but policy 'bayes' needs a network "
                          "(or set policy:=expert)")
    if not Path(path).is_file():
        raise ConfigError(f"parameter network_path: {path} does not exist (policy 'bayes' needs "
                          "a fitted network: set network_path, or policy:=expert)")
    try:
        return TacticTables.load(path)
    except (OSError, ValueError) as exc:
        detail = " ".join(str(exc).split())  # one stderr line, whatever numpy's error spans
        raise ConfigError(f"parameter network_path: {detail}") from exc


def _load_maneuver_config(path: str) -> ManeuverConfig | None:
    if not path:
        return None  # the policy's own: the network's, a doctrine's or the library defaults
    try:
        return ManeuverConfig.from_dict(load_maneuver_config(path))
    except ConfigError as exc:
        raise ConfigError(f"parameter maneuver_config: {exc}") from exc


def main(args: list[str] | None = None) -> int:
    """Console script ``tactics_node``: 0 on shutdown, 2 on a bad parameter."""
    return spin_node(TacticsNode, "tactics_node", args, (ConfigError,))


if __name__ == "__main__":
    sys.exit(main())
