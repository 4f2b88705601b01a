# Shared base of the scenario library (included with `base: _room.yaml`): the room, its lights and
# materials, and the static furniture. Base frame B of docs/frames.md: origin at the neck pivot,
# x forward, y left, z up, metres. The floor is 1.25 m below the pivot, so F2 (0.172 m above the
# pivot at zero pose) is 1.42 m above the floor. The mirrors see elevations of about -46..+31 deg.
format_version: 1
fps: 6.0                       # the paper's uEye UI-1485LE frame rate
seed: 1
camera: {exposure: 1.0, noise_sigma_dn: 1.5, vignette: 0.25, motion_blur_samples: 1, shutter_s: 0.03}
lms: {enabled: true, systematic_mm: 35.0, sigma_mm: 10.0, max_range_m: 8.0}
head: {type: static}
materials:
  floor_tiles: {pattern: checker, color_a: [0.55, 0.50, 0.42], color_b: [0.30, 0.24, 0.18], scale_m: 0.5, detail: 0.35}
  wall_brick:  {pattern: brick, color_a: [0.55, 0.25, 0.18], color_b: [0.70, 0.68, 0.62], scale_m: 0.4, detail: 0.35}
  wall_paper:  {pattern: stripes, color_a: [0.55, 0.65, 0.50], color_b: [0.40, 0.52, 0.38], scale_m: 0.12, detail: 0.3}
  wall_plaster: {pattern: noise, color_a: [0.62, 0.64, 0.70], color_b: [0.40, 0.44, 0.55], scale_m: 0.35, detail: 0.3}
  wall_board:  {pattern: checker, color_a: [0.70, 0.62, 0.40], color_b: [0.45, 0.38, 0.22], scale_m: 0.6, detail: 0.3}
  ceiling:     {pattern: noise, color_a: [0.80, 0.80, 0.78], color_b: [0.65, 0.65, 0.62], scale_m: 0.8, detail: 0.2}
  window:      {pattern: flat, color_a: [0.9, 0.9, 0.9], emissive: [1.6, 1.7, 1.9], detail: 0.05}
  wood:        {pattern: stripes, color_a: [0.50, 0.32, 0.16], color_b: [0.40, 0.24, 0.11], scale_m: 0.03, detail: 0.4}
  metal:       {pattern: noise, color_a: [0.45, 0.47, 0.50], color_b: [0.30, 0.31, 0.33], scale_m: 0.1, detail: 0.2}
  fabric_grey: {pattern: checker, color_a: [0.35, 0.36, 0.40], color_b: [0.25, 0.26, 0.30], scale_m: 0.08, detail: 0.3}
  plant:       {pattern: noise, color_a: [0.15, 0.45, 0.12], color_b: [0.05, 0.25, 0.05], scale_m: 0.06, detail: 0.4}
  skin:        {pattern: noise, color_a: [0.80, 0.60, 0.48], color_b: [0.65, 0.45, 0.35], scale_m: 0.05, detail: 0.2}
  shirt_red:   {pattern: stripes, color_a: [0.75, 0.12, 0.10], color_b: [0.90, 0.85, 0.80], scale_m: 0.08, detail: 0.3}
  shirt_blue:  {pattern: checker, color_a: [0.12, 0.25, 0.70], color_b: [0.85, 0.85, 0.90], scale_m: 0.10, detail: 0.3}
  shirt_green: {pattern: stripes, color_a: [0.15, 0.55, 0.20], color_b: [0.05, 0.20, 0.08], scale_m: 0.06, detail: 0.3}
  shirt_yellow: {pattern: checker, color_a: [0.85, 0.75, 0.15], color_b: [0.30, 0.25, 0.05], scale_m: 0.07, detail: 0.3}
  ball:        {pattern: checker, color_a: [0.95, 0.95, 0.95], color_b: [0.05, 0.05, 0.05], scale_m: 0.06, detail: 0.1}
  crate:       {pattern: checker, color_a: [0.80, 0.55, 0.20], color_b: [0.55, 0.30, 0.08], scale_m: 0.12, detail: 0.35}
room:
  x_m: [-3.0, 4.0]
  y_m: [-3.5, 3.5]
  floor_z_m: -1.25
  height_m: 2.8
  materials: {x_neg: wall_plaster, x_pos: wall_brick, y_neg: wall_board, y_pos: wall_paper, floor: floor_tiles, ceiling: ceiling}
  windows:                     # the bright window patch (paper Fig. 9: "light coming through the window")
    - {wall: y_pos, center_m: [1.2, 0.45], size_m: [1.6, 1.2], material: window}
lights:
  - {name: lamp_front, motion: {type: static, position_m: [1.5, 0.8, 1.05]}, intensity: 2.0}
  - {name: lamp_back, motion: {type: static, position_m: [-1.5, -1.2, 1.05]}, intensity: 1.5}
  - {name: window_light, motion: {type: static, position_m: [1.2, 3.3, 0.45]}, intensity: [1.0, 1.05, 1.15]}
ambient: {rgb: [0.10, 0.10, 0.11]}
objects:                       # static furniture (ids 1..19); movers use ids >= 20
  - {id: 1, name: table, shape: {type: box, size_m: [1.2, 0.8, 0.75], material: wood}, motion: {type: static, position_m: [2.6, -1.6, -0.875], rpy_deg: [0, 0, 20]}}
  - {id: 2, name: shelf, shape: {type: box, size_m: [0.4, 1.6, 1.9], material: wood}, motion: {type: static, position_m: [-2.75, 1.6, -0.30]}}
  - {id: 3, name: sofa, shape: {type: box, size_m: [0.9, 2.0, 0.8], material: fabric_grey}, motion: {type: static, position_m: [-1.8, -2.8, -0.85], rpy_deg: [0, 0, 0]}}
  - {id: 4, name: cabinet, shape: {type: box, size_m: [0.5, 0.5, 1.1], material: metal}, motion: {type: static, position_m: [3.6, 2.6, -0.70]}}
  - {id: 5, name: plant_pot, shape: {type: capsule, radius_m: 0.18, length_m: 0.5, material: plant}, motion: {type: static, position_m: [-2.4, -0.6, -0.82]}}
