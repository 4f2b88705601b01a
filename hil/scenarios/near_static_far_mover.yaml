# A near STATIC object must be ignored in favour of a farther mover (paper §5: "the system will
# let alone near static objects and will attend the next nearest object with the largest movement").
base: _room.yaml
name: near_static_far_mover
description: crate and standing person at 1.1-1.3 m, static; a person walks at 3.3 m
frames: 36
objects:
  - id: 20
    name: near_crate
    shape: {type: box, size_m: [0.5, 0.5, 0.6], material: crate}
    motion: {type: static, position_m: [1.1, 0.4, -0.95], rpy_deg: [0, 0, 15]}
  - id: 21
    name: near_standing_person
    shape: {type: person, height_m: 1.7, radius_m: 0.2, material: shirt_yellow}
    motion: {type: static, position_m: [-0.6, -1.15, -0.40]}
  - id: 22
    name: far_walker
    shape: {type: person, height_m: 1.8, radius_m: 0.21, material: shirt_red}
    motion: {type: circle, center_m: [0, 0, -0.35], radius_m: 3.3, period_s: 25.0, phase_deg: 60}
