fire_zone: 0.25
search_memory_s: 15
s_amplitude_rad: 0.35
