# Paper case 3 (Fig. 12, Fig. 10(b)): two people at equal distances (2.0 m) talking and moving
# their hands in turns; attention should alternate between them ("oscillatory" behaviour).
# Each person stands still; their right arm swings only while it is their turn. The swing period is
# 0.75 s (two whole periods per 1.5 s turn, so the arm starts and ends each turn at rest): the first
# version's 1.0 s period was a multiple of the 6 fps frame interval, so the arm came back to its rest
# pose every third frame and held the same pose on frames 1-2, 4-5 of every period, which no real
# waving arm does.
# The shoulder pivot is 0.27 m to the person's right of the body axis (the arm's 0.05 m radius clears
# the 0.2 m body), and the arm swings fore and aft beside the body. Until session 7 the pivot was
# 0.3 m straight in front of the body axis: swung back, the arm passed through the torso (0.058 m
# deep a quarter frame in; the loader's interpenetration check now refuses that), and the ground truth
# scored its centre where the body hid it.
base: _room.yaml
name: case3_two_people_taking_turns
description: two people at 2.0 m (azimuth +50 and -50 deg) waving arms in turns of 1.5 s
frames: 36
objects:
  - id: 20
    name: person_left
    shape: {type: person, height_m: 1.75, radius_m: 0.2, material: shirt_red}
    motion: {type: static, position_m: [1.2856, 1.5321, -0.375]}
  - id: 21
    name: arm_left
    shape: {type: capsule, radius_m: 0.05, length_m: 0.55, material: skin}
    motion: {type: swing, pivot_m: [1.0788, 1.7057, 0.05], offset_m: [0, 0, -0.30], axis: [0.766, -0.643, 0], amplitude_deg: 60, rest_deg: -10, period_s: 0.75, active_s: [[0.0, 1.5], [3.0, 4.5]]}
  - id: 22
    name: person_right
    shape: {type: person, height_m: 1.70, radius_m: 0.2, material: shirt_blue}
    motion: {type: static, position_m: [1.2856, -1.5321, -0.40]}
  - id: 23
    name: arm_right
    shape: {type: capsule, radius_m: 0.05, length_m: 0.55, material: skin}
    motion: {type: swing, pivot_m: [1.4924, -1.3585, 0.03], offset_m: [0, 0, -0.30], axis: [0.766, 0.643, 0], amplitude_deg: 60, rest_deg: 10, period_s: 0.75, active_s: [[1.5, 3.0], [4.5, 6.0]]}
