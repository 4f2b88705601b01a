# vision_pc configuration (SPEC §3, §7). Every key documented with its range; unknown keys are rejected.
calib_file: calib/default_rig.yaml   # rig calibration (relative paths: from the working directory)
dds:
  domain_id: 0                       # [0, 232] Cyclone DDS domain
