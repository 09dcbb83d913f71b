# 2v2 BVR scenario: two lines of 2 F-16s, 6 km abreast, 60 km apart head-on at 9 km, 300 m/s.
# Keys and units: bvr_nodes/core/common/config.py (Scenario, AircraftConfig) and
# bvr_nodes/core/common/team.py (team: datalink, sorting, team outcome); an unknown or missing
# key is an error naming it.
origin_lat_deg: 30.0          # ENU `map` origin, midway between the two lines
origin_lon_deg: 120.0
seed: 0
mode: lockstep                # lockstep | realtime
realtime_factor: 1.0
lockstep_timeout_s: 2.0
command_timeout_s: 1.0
max_time_s: 600.0
odom_rate_hz: 5.0
marker_rate_hz: 1.0
aircraft:
  - name: red1
    coalition: red
    model: f16
    lat_deg: 30.0270         # +3 km north of the origin
    lon_deg: 119.6888         # 30 km west of the origin (1 deg lon = 96.4 km at 30 N)
    altitude_m: 9000.0
    heading_deg: 90.0         # towards the other line
    speed_mps: 300.0
    fuel_fraction: 1.0
    ai: true
  - name: red2
    coalition: red
    model: f16
    lat_deg: 29.9730         # -3 km north of the origin
    lon_deg: 119.6888         # 30 km west of the origin (1 deg lon = 96.4 km at 30 N)
    altitude_m: 9000.0
    heading_deg: 90.0         # towards the other line
    speed_mps: 300.0
    fuel_fraction: 1.0
    ai: true
  - name: blue1
    coalition: blue
    model: f16
    lat_deg: 30.0270         # +3 km north of the origin
    lon_deg: 120.3112         # 30 km east of the origin (1 deg lon = 96.4 km at 30 N)
    altitude_m: 9000.0
    heading_deg: 270.0         # towards the other line
    speed_mps: 300.0
    fuel_fraction: 1.0
    ai: true
  - name: blue2
    coalition: blue
    model: f16
    lat_deg: 29.9730         # -3 km north of the origin
    lon_deg: 120.3112         # 30 km east of the origin (1 deg lon = 96.4 km at 30 N)
    altitude_m: 9000.0
    heading_deg: 270.0         # towards the other line
    speed_mps: 300.0
    fuel_fraction: 1.0
    ai: true
limits:
  altitude_floor_m: 100.0
  altitude_ceiling_m: 25000.0
  max_load_factor_g: 12.0
  max_mach: 2.5
  max_rate_radps: 10.0
team:
  datalink_range_m: 150000.0  # wingmen share tracks up to this far apart
  datalink_latency_s: 1.0     # a shared track arrives 1 s late (dead-reckoned)
  wingman_shots_on_supported: false  # one shooter per target while its shot is supported
  sort_period_s: 1.0          # the sorting runs each second (at once when it is stale)
  end_when_spent: true        # decided once a side is out of missiles and disengaged
  disengage_range_m: 60000.0
