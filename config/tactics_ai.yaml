# Maneuver parameters the shipped AI network is flown with (ManeuverConfig keys; recorded in
# bvr_nodes/models/tactics.json as "maneuvers" by bvr-train-tactics --maneuver-config).
# Chosen in session 7 by outcome on the training opponents (expert, aggressive; geometry
# seeds 500-519 and 600-649), not on the held-out doctrines: docs/tactics.md, "Session 7".
#
# fire_zone: hold the shot until the range is inside R_ne + 0.25 (R_max - R_ne) of own shot
# (the paper's launch cue alone, at R_max, is 1.0: 3.4 launches a round, 0-1 % hits).
fire_zone: 0.25
