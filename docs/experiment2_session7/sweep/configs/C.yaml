climbing_expansion: {altitude_m: 10000.0, speed_mps: 320.0, row: 0.5}
offset_angle_rad: 0.87
