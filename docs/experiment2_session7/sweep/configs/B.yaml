climbing_expansion: {altitude_m: 10000.0, speed_mps: 320.0, row: 0.5}
