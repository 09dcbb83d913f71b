fire_zone: 0.5
escape_offset_rad: 1.5707
