# Maneuver parameters the shipped AI network is flown with (ManeuverConfig keys; recorded in
# bvr_nodes/models/tactics.json as "maneuvers" by bvr-train-tactics --maneuver-config).
# Chosen by outcome on the training opponents (expert, aggressive) only, never on the
# held-out doctrines: on geometry seeds 500-519 and 600-649, confirmed on 700-749
# (experiments/maneuver_sweep.sh, experiments/README.md).
#
# fire_zone: hold the shot until the range is inside R_ne + 0.25 (R_max - R_ne) of own shot
# (the paper's launch cue alone, at R_max, is 1.0: 3.4 launches a round, 0-1 % hits).
fire_zone: 0.25
# s_amplitude_rad: the S maneuver weaves 20 degrees either side of its base instead of 45: at
# 45 the weave's overshoot carried a track past the radar's 60-degree limit, and the AI lost
# it, searched away from it, found it again, and never closed.
s_amplitude_rad: 0.35
# search_memory_s: for 15 s after a track is lost, search about its last bearing, not about
# the penetration point.
search_memory_s: 15
# pursuit_margin_mps: the S maneuver and the climbing expansion on a track that runs (its
# velocity within 90 degrees of the line of sight) fly at least the target's speed + 60 m/s
# (at most 400 m/s) instead of the cruise's 280: an opponent that turned cold at 300 m/s,
# out of missiles, could never be caught, and 48 of the 53 draws against the expert were
# such chases (seeds 600-649, confirmed on 700-749; experiments/pursuit_sweep.sh).
pursuit_margin_mps: 60
