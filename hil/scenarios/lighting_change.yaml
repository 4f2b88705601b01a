# A lighting change with no motion at all (paper: "uncontrolled light conditions ... light coming
# through the window"): a cloud dims the window at 1.5 s, the front lamp is switched off at 3 s and
# on again at 4.5 s. Motion segmentation must report nothing.
base: _room.yaml
name: lighting_change
description: static scene; window dims to 35 % at 1.5-2.5 s, front lamp off 3.0-4.5 s
frames: 36
materials:
  window: {pattern: flat, color_a: [0.9, 0.9, 0.9], emissive: [1.6, 1.7, 1.9], detail: 0.05,
           schedule: {times_s: [0, 1.5, 2.5, 6], scale: [1.0, 1.0, 0.35, 0.35]}}
lights:
  - {name: lamp_front, motion: {type: static, position_m: [1.5, 0.8, 1.05]}, intensity: 2.0,
     schedule: {times_s: [0, 3.0, 3.01, 4.5, 4.51, 6], scale: [1, 1, 0, 0, 1, 1]}}
  - {name: window_light, motion: {type: static, position_m: [1.2, 3.3, 0.45]}, intensity: [1.0, 1.05, 1.15],
     schedule: {times_s: [0, 1.5, 2.5, 6], scale: [1.0, 1.0, 0.35, 0.35]}}
objects:
  - id: 20
    name: standing_person
    shape: {type: person, height_m: 1.75, radius_m: 0.2, material: shirt_green}
    motion: {type: static, position_m: [2.0, 0.8, -0.375]}
  - id: 21
    name: crate
    shape: {type: box, size_m: [0.5, 0.5, 0.6], material: crate}
    motion: {type: static, position_m: [1.4, -1.0, -0.95]}
