# panohead default rig (SPEC §2): two identical hyperbolic mirrors and cameras.
# Frame: the rig frame of docs/frames.md (origin at the virtual 2-omni pinhole, z up, x toward 1-omni).
# Mirror: upper sheet of z'^2/a^2 - r^2/b^2 = 1 (z' from the midpoint of the foci), c = 2*sqrt(a^2 + b^2).
format_version: 1
rig:
  h_m: 0.07211102550927978     # height of viewpoint F2 above the origin (= c of the virtual 2-omni mirror)
  d_h_m: 0.12                  # F1 - F2 along +x (1-omni beside the virtual 2-omni)
  d_v_m: 0.15                  # F3 - F2 along +z (3-omni above)
cameras:
  omni1:
    mirror: {a_m: 0.030, b_m: 0.020, r_min_m: 0.005, r_max_m: 0.030}
    intrinsics: {width_px: 2560, height_px: 1920, fx_px: 2700.0, fy_px: 2700.0, cx_px: 1279.5, cy_px: 959.5, skew: 0.0}
    distortion: {k1: 0.0, k2: 0.0, p1: 0.0, p2: 0.0}
  omni3:
    mirror: {a_m: 0.030, b_m: 0.020, r_min_m: 0.005, r_max_m: 0.030}
    intrinsics: {width_px: 2560, height_px: 1920, fx_px: 2700.0, fy_px: 2700.0, cx_px: 1279.5, cy_px: 959.5, skew: 0.0}
    distortion: {k1: 0.0, k2: 0.0, p1: 0.0, p2: 0.0}
mounting:                      # rig frame in the head frame: p_head = R(rpy) * p_rig + t
  translation_m: [0.0, 0.0, 0.10]
  rotation_rpy_rad: [0.0, 0.0, 0.0]
