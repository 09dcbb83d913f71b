"""sensing: What one aircraft knows and how the paper reads it (section 2.2, 2.3.3): own radar, missile warning and datalink, the situational vector, its fuzzification.

May import: ``core.common``, ``core.flight``. Never rclpy, never a higher room (``test/test_layout.py`` checks it;
the rooms, lowest first: common, flight, sensing, weapons, tactics, simulation).

| module | role | public names |
| --- | --- | --- |
| :mod:`~bvr_nodes.core.sensing.fuzzy` | Fuzzification of the situation (paper section 2.3.3): scores → discrete states | ``SCORE_VARIABLES``, ``BINARY_VARIABLES``, ``VARIABLES``, ``SOURCE_FIELD``, ``BINARY_STATES``, ``GaussianSet``, ``SCORE_SETS``, ``STATES``, ``score_degrees``, ``binary_degrees``, ``score_state``, ``binary_state``, ``degrees``, ``state``, … |
| :mod:`~bvr_nodes.core.sensing.datalink` | The coalition datalink and each aircraft's picture: own radar tracks plus the wingmen's | ``RADAR``, ``DATALINK``, ``PictureTrack``, ``relative_track``, ``Datalink`` |
| :mod:`~bvr_nodes.core.sensing.sensors` | What one aircraft's own sensors know: radar, missile-warning receiver, datalink, area, launch cue | ``NAN``, ``SensorReport``, ``RadarTrack``, ``line_of_sight_body``, ``radar_track``, ``nearest_bearing``, ``build_report`` |
| :mod:`~bvr_nodes.core.sensing.situation` | Situational awareness (paper section 2.2): own state + own sensor report -> :class:`Situation` | ``NAN``, ``DISTANCE_SCALE_M``, ``ALTITUDE_SCALE_M``, ``SPEED_SCALE_MPS``, ``EARTH_RADIUS_M``, ``Situation``, ``SITUATION_FIELDS``, ``paper_wrap_deg``, ``assess`` |
"""
