# Paper case 1 (Fig. 12, Fig. 10(c)): the head tracks Object_1, a person walking at ~3 m, when a
# nearer Object_2 suddenly makes a swift movement (a ball kicked across at 1.6-2 m): the nearer
# sudden mover must take over attention at once, then Object_1 is tracked again.
base: _room.yaml
name: case1_nearer_mover
description: person walking an arc at 3 m; at t = 2.5 s a ball shoots past at 1.6-2 m for ~0.7 s
frames: 36
objects:
  - id: 20
    name: object_1_person
    shape: {type: person, height_m: 1.75, radius_m: 0.2, material: shirt_red}
    motion: {type: circle, center_m: [0, 0, -0.375], radius_m: 3.0, period_s: 30.0, phase_deg: -20}
  - id: 21
    name: object_2_ball
    shape: {type: sphere, radius_m: 0.12, material: ball}
    motion: {type: waypoints, times_s: [2.5, 3.2], positions_m: [[1.6, -1.3, -1.13], [1.6, 1.3, -1.13]], ease: false}
