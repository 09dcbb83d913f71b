fire_zone: 0.25
escape_offset_rad: 1.5707
