fire_zone: 0.25
