# Paper case 2 (Fig. 12, Fig. 10(a)): natural tracking of the nearest mover, Object_1 (a person
# pacing at ~1.6 m), while two farther people also move (at ~3.2 m): none is nearer than Object_1.
base: _room.yaml
name: case2_near_mover_far_others
description: near person pacing at 1.6 m; two farther people walking at 3.2-3.5 m
frames: 36
objects:
  - id: 20
    name: object_1_near_person
    shape: {type: person, height_m: 1.7, radius_m: 0.2, material: shirt_blue}
    motion: {type: waypoints, times_s: [0, 3, 6], positions_m: [[1.5, -0.6, -0.40], [1.5, 0.7, -0.40], [1.5, -0.6, -0.40]], yaw_deg: 90}
  - id: 21
    name: far_person_a
    shape: {type: person, height_m: 1.8, radius_m: 0.21, material: shirt_green}
    # 75 -> 129 deg of its circle in 6 s (was 120 -> 174: it walked through the x = -3 m wall from
    # t = 3.5 s, scored where no camera could see it; the loader now refuses movers leaving the room)
    motion: {type: circle, center_m: [0, 0, -0.35], radius_m: 3.2, period_s: 40.0, phase_deg: 75}
  - id: 22
    name: far_person_b
    shape: {type: person, height_m: 1.65, radius_m: 0.2, material: shirt_yellow}
    motion: {type: oscillate, center_m: [-1.0, -3.0, -0.425], axis: [1, 0, 0], amplitude_m: 0.8, period_s: 6.0}
