"""tactics: The tactic layer (paper section 2.3): the six maneuvers of Table 1, the expert rules, the Bayesian network and its runtime tables, the decision loop.

May import: ``core.common``, ``core.flight``, ``core.sensing``, ``core.weapons``. Never rclpy, never a higher room (``test/test_layout.py`` checks it;
the rooms, lowest first: common, flight, sensing, weapons, tactics, simulation).

| module | role | public names |
| --- | --- | --- |
| :mod:`~bvr_nodes.core.tactics.bayes` | Bayesian tactic selector (paper sections 2.3.2–2.3.3): situation → posterior over maneuvers | ``METADATA_FORMAT``, ``METADATA_VERSION``, ``PriorConfig``, ``network_structure``, ``evidence_rows``, ``naive_bayes_columns``, ``fit_network``, ``TacticSelector`` |
| :mod:`~bvr_nodes.core.tactics.doctrines` | Rule doctrines nobody fitted the AI to: three opponents that fly the same six maneuvers | ``DOCTRINES``, ``MANEUVER_CONFIGS``, ``DoctrineConfig``, ``keep_in_radius_m``, ``threat_range_m``, ``out_of_missiles``, ``keep_in``, ``beam_side``, ``beam_heading_rad``, ``disengage_setpoint``, ``Doctrine``, ``Aggressive``, ``Disciplined``, ``Defensive``, ``make_doctrine`` |
| :mod:`~bvr_nodes.core.tactics.expert` | Expert BVR rule policy: Situation → one of the six maneuvers | ``RULES``, ``rule_from_states``, ``maneuver_from_states``, ``choose``, ``synthetic_situation`` |
| :mod:`~bvr_nodes.core.tactics.maneuvers` | The six tactical maneuvers of the paper's Table 1 → heading / altitude / speed setpoints | ``Maneuver``, ``MANEUVERS``, ``MANEUVER_NAMES``, ``FlightSpec``, ``HoldSpec``, ``ManeuverConfig``, ``Setpoint``, ``SETPOINT_ALTITUDE_RANGE_M``, ``SETPOINT_SPEED_RANGE_MPS``, ``SETPOINT_FIELDS``, ``load_maneuver_config``, ``penetration_bearing``, ``s_pattern_offset``, ``setpoint``, ``inside_fire_zone``, ``zone_ranges_m``, ``target_aspect_rad``, ``shot_ranges_m`` |
| :mod:`~bvr_nodes.core.tactics.seats` | The seat registry: every seat name (policies and graph-only seats), what flies it, its graph nodes and flags | ``Seat``, ``REGISTRY``, ``SEATS``, ``POLICIES``, ``DOCTRINE_SEATS``, ``GRAPH_ONLY_SEATS``, ``TACTICAL_SEATS``, ``NETWORK_SEATS``, ``ENGAGE_SEATS``, ``ROUND_ROBIN_SEATS``, ``RED_SEAT``, ``seat``, ``seat_nodes``, ``launch_seat_nodes`` |
| :mod:`~bvr_nodes.core.tactics.tactic_tables` | Runtime form of the fitted tactic network: numpy tables and the exact posterior, no pgmpy | ``MANEUVER_NODE``, ``VARIABLES``, ``STATES``, ``TABLE_SHAPE``, ``RUNTIME_FORMAT``, ``RUNTIME_VERSION``, ``RUNTIME_SUFFIX``, ``NETWORK_SUFFIXES``, ``DERIVED_METADATA_KEYS``, ``SUM_TOLERANCE``, ``evidence``, ``is_network_file``, ``runtime_path``, ``read_metadata``, ``file_sha256``, … |
| :mod:`~bvr_nodes.core.tactics.tactics` | The tactic layer (paper section 2.3), ROS-free: situation → posterior → maneuver → setpoint | ``POLICIES``, ``NS_PER_S``, ``DECISION_PERIOD_RANGE_S``, ``HYSTERESIS_RANGE``, ``_ONE_HOT``, ``TacticModel``, ``DecisionGate``, ``Decision``, ``Tactician`` |
"""
