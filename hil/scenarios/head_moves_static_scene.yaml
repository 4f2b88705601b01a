# The head moves (yaw sweep ±30 deg, pitch ±10 deg) over a completely static scene: everything in
# the images moves, nothing in the world does. Ego-motion compensation from joint_states.csv must
# leave no region (SPEC §3.2).
base: _room.yaml
name: head_moves_static_scene
description: static scene; head yaw 30 deg sine (6 s), pitch 10 deg sine (4 s)
frames: 36
head: {type: sine, yaw_amplitude_deg: 30, yaw_period_s: 6.0, pitch_amplitude_deg: 10, pitch_period_s: 4.0}
objects:
  - id: 20
    name: standing_person
    shape: {type: person, height_m: 1.75, radius_m: 0.2, material: shirt_red}
    motion: {type: static, position_m: [2.2, 1.0, -0.375]}
  - id: 21
    name: crate
    shape: {type: box, size_m: [0.5, 0.5, 0.6], material: crate}
    motion: {type: static, position_m: [1.3, -1.1, -0.95]}
  - id: 22
    name: ball_on_table
    shape: {type: sphere, radius_m: 0.12, material: ball}
    motion: {type: static, position_m: [2.5, -1.45, -0.38]}
