fire_zone: 0.5
