# The head turns (yaw keyframes, like a gaze shift then slow pursuit) while a person walks past at
# 2.2 m: the person must be segmented as the only independent mover under ego-motion.
base: _room.yaml
name: head_and_person_move
description: head yaw -20 -> +25 deg with pitch 5 deg while a person walks across at 2.2 m
frames: 36
head: {type: keyframes, times_s: [0, 1.5, 6.0], yaw_deg: [-20, 0, 25], pitch_deg: [0, 5, 5], roll_deg: [0, 0, 3]}
objects:
  - id: 20
    name: walker
    shape: {type: person, height_m: 1.75, radius_m: 0.2, material: shirt_blue}
    motion: {type: waypoints, times_s: [0, 6], positions_m: [[2.0, -1.6, -0.375], [1.6, 1.8, -0.375]], yaw_deg: 90, ease: false}
  - id: 21
    name: crate
    shape: {type: box, size_m: [0.5, 0.5, 0.6], material: crate}
    motion: {type: static, position_m: [1.3, -1.1, -0.95]}
