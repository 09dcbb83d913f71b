fire_zone: 0.25
s_amplitude_rad: 0.35
