climbing_expansion: {altitude_m: 10000.0, speed_mps: 320.0, row: 0.5}
directional_attack: {altitude_m: 8000.0, speed_mps: 300.0, row: 0.8}
s_maneuver: {altitude_m: 8000.0, speed_mps: 300.0, row: 0.3}
offset_guidance: {altitude_m: 8000.0, speed_mps: 300.0, row: 0.8}
fire_zone: 0.5
