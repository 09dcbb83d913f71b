# Experiment 2 scenario: the default scenario with a no-escape launch envelope. Run it with
# `bvr-engage --scenario <this> --random-geometry --rounds 20`, which replaces the start
# positions below with a geometry drawn from each round's seed.
# Keys and units: bvr_nodes/core/common/config.py (Scenario, AircraftConfig, LimitsConfig);
# an unknown or missing key is an error naming it.
origin_lat_deg: 30.0          # ENU `map` origin, midway between the two aircraft
origin_lon_deg: 120.0
seed: 0
mode: lockstep                # lockstep | realtime
realtime_factor: 1.0          # sim s per wall s (realtime mode)
lockstep_timeout_s: 2.0       # wall s to wait for a command before holding the last one
command_timeout_s: 1.0        # realtime: older commands are replaced by the safe command
max_time_s: 600.0             # sim s
odom_rate_hz: 5.0
marker_rate_hz: 1.0
aircraft:
  - name: red
    coalition: red
    model: f16
    lat_deg: 30.0
    lon_deg: 119.6888         # 30 km west of the origin (1 deg lon = 96.4 km at 30 N)
    altitude_m: 9000.0
    heading_deg: 90.0         # compass: east, towards blue
    speed_mps: 300.0
    fuel_fraction: 1.0        # of the internal tanks (JSBSim's f16 alone loads 0.43)
    ai: true
  - name: blue
    coalition: blue
    model: f16
    lat_deg: 30.0
    lon_deg: 120.3112         # 30 km east of the origin
    altitude_m: 9000.0
    heading_deg: 270.0        # compass: west, towards red
    speed_mps: 300.0
    fuel_fraction: 1.0        # of the internal tanks (JSBSim's f16 alone loads 0.43)
    ai: true
limits:
  altitude_floor_m: 100.0
  altitude_ceiling_m: 25000.0
  max_load_factor_g: 12.0
  max_mach: 2.5
  max_rate_radps: 10.0
rules:
  # A no-escape reading of the launch cue: the cue fires inside R_ne of the launch-zone table
  # (bvr_nodes/models/launch_zones.json, swept from the missile model by bvr-launch-zones: the
  # target turns cold at full power at launch), not R_max (a non-manoeuvring target), because
  # a target that turns tail on the warning outruns every R_max shot. History: with the old
  # envelope formula, 10 random-geometry rounds of the trained actor vs the expert (seeds
  # 100-109) gave 80 launches and 80 misses at 60/20 km (head-on/tail), 20 hits of 38 at
  # 30/12 km and 17 of 19 at 20/8 km.
  launch_cue_zone: r_ne
