"""common: The shared vocabulary of every room: frames and units, named vectors, the typed scenario configuration.

May import: nothing of ``bvr_nodes`` outside this room (the standard library, numpy and PyYAML only). Never rclpy, never a higher room (``test/test_layout.py`` checks it;
the rooms, lowest first: common, flight, sensing, weapons, tactics, simulation).

| module | role | public names |
| --- | --- | --- |
| :mod:`~bvr_nodes.core.common.bounded_yaml` | The bounded YAML loader of every configuration file, and its one error type | ``MAX_CONFIG_BYTES``, ``MAX_CONFIG_NODES``, ``MAX_CONFIG_DEPTH``, ``MAX_SHOWN_CHARS``, ``ConfigError``, ``shown``, ``cut``, ``load_yaml`` |
| :mod:`~bvr_nodes.core.common.config` | Scenario configuration: typed dataclasses loaded strictly from YAML | ``MAX_AIRCRAFT``, ``AircraftConfig``, ``LimitsConfig``, ``WeaponsConfig``, ``SensorsConfig``, ``RulesConfig``, ``Scenario``, … |
| :mod:`~bvr_nodes.core.common.frames` | Frames and units: the one place where conventions are converted | ``FT_TO_M``, ``M_TO_FT``, ``G0_MPS2``, ``KT_TO_MPS``, ``wrap_pi``, ``wrap_2pi``, ``bearing_to_enu_yaw``, ``enu_yaw_to_bearing``, ``bearing_of_enu_vector``, ``frd_to_flu``, ``ned_to_enu``, ``geodetic_to_ecef``, ``ecef_to_geodetic``, ``LocalTangentPlane``, … |
| :mod:`~bvr_nodes.core.common.team` | The team layer's configuration (``team`` of a scenario): coalition datalink, target sorting, team outcome | ``TeamConfig`` |
| :mod:`~bvr_nodes.core.common.vector` | Named float vectors: the one conversion between a core dataclass and ``name[]`` + ``value[]`` | ``NamedVector`` |
"""
