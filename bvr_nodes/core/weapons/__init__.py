"""weapons: Missiles and the rules that decide an engagement: the AIM-120-class fly-out, its launch zones, the launch cue, statuses and outcome.

May import: ``core.common``, ``core.flight``, ``core.sensing``. Never rclpy, never a higher room (``test/test_layout.py`` checks it;
the rooms, lowest first: common, flight, sensing, weapons, tactics, simulation).

| module | role | public names |
| --- | --- | --- |
| :mod:`~bvr_nodes.core.weapons.engagement` | Engagement rules: launch cue, operational area, aircraft status and the outcome | ``ALIVE``, ``DESTROYED``, ``OPERATOR_ERROR``, ``OUT_OF_AREA``, ``end_reason``, ``launch_range_max_m``, ``target_aspect_rad``, ``in_launch_envelope``, ``inside_area``, ``decide_outcome``, ``hold_command``, ``ScriptedPilot`` |
| :mod:`~bvr_nodes.core.weapons.launch_zones` | Launch zones of the missile (R_max, no-escape R_ne), a table swept from the missile model | ``LaunchZones``, ``zones_from_dict``, ``load_zones``, ``default_zones`` |
| :mod:`~bvr_nodes.core.weapons.missile` | AIM-120-class active-radar missiles, integrated together as numpy arrays | ``EARTH_RADIUS_M``, ``isa``, ``PHASES``, ``MissileBank`` |
| :mod:`~bvr_nodes.core.weapons.missile_state` | What the missile bank reports | ``MissileState``, ``MissileEvent`` |
| :mod:`~bvr_nodes.core.weapons.seeker` | The seeker, the Doppler notch and the end of a flight | ``J3``, ``detail_value``, ``SeekerEndgame`` |
| :mod:`~bvr_nodes.core.weapons.warhead` | The kill probability and its seeded draw | ``kill_probability``, ``survival_draw`` |
| :mod:`~bvr_nodes.core.weapons.sorting` | Target sorting: per coalition, whom each aircraft engages, from the aircraft's own pictures | ``GUIDING_BONUS``, ``BLOCKED_PENALTY``, ``score``, ``assign`` |
"""
