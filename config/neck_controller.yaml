# neck_controller configuration (SPEC §4, §7). Every key documented with its unit and range;
# unknown keys are rejected; gains and limits are cross-checked on load (validate()).
control:
  period_us: 1000            # [100, 10000] control period (1 kHz default)
  clock: realtime            # realtime | lockstep (SPEC §7: step n = DRIVE_CMD(n), SYNC(n), wait DRIVE_FB(n))
  rt_priority: 80            # [1, 99] SCHED_FIFO priority of the control thread (when permitted)
  cpu: -1                    # [-1, 1023] pin the control thread to this CPU; -1: no pinning
  lockstep_timeout_ms: 1000  # [1, 60000] wall-clock wait for one step's feedback before counting it missing
can:
  interface: vcan0           # SocketCAN interface of the drives
gpio:
  estop_chip: ""             # libgpiod chip (name, path or label) of the E-stop input; "": none
  estop_line: 0              # [0, 1023] line offset on that chip
  estop_active_low: true     # true: a low level means E-stop active
dds:
  domain_id: 0               # [0, 232] Cyclone DDS domain
  joint_state_rate_hz: 100   # [100, 1000] joint-state topic rate
limits:
  yaw_range_deg: 90          # [10, 90] yaw range ±, enforced only here (no mechanical stop)
  soft_margin_deg: [2.0, 2.0, 2.0]  # [0, 20] each: yaw, pitch, roll margins inside the ranges (pitch ±40, roll ±30 stops)
  hard_limit_tolerance_deg: 0.5     # [0, 5] measured overtravel past a range before FAULT
gears:
  counts_per_rev: 2000       # [4, 1048576] ×4 quadrature counts per motor revolution (500-line encoders)
  ratio: [60.0, 138.0, 138.0]  # [1, 1000] each: gear ratio of the yaw motor, motor A, motor B
motors:                      # feed-forward model and drive current limit per motor
  yaw: {resistance_ohm: 2.32, torque_constant_nm_per_a: 0.0234, back_emf_v_s_per_rad: 0.0234, inertia_out_kg_m2: 0.019, current_limit_a: 2.0}
  a:   {resistance_ohm: 2.32, torque_constant_nm_per_a: 0.0234, back_emf_v_s_per_rad: 0.0234, inertia_out_kg_m2: 0.0266, current_limit_a: 2.0}
  b:   {resistance_ohm: 2.32, torque_constant_nm_per_a: 0.0234, back_emf_v_s_per_rad: 0.0234, inertia_out_kg_m2: 0.0266, current_limit_a: 2.0}
  # resistance_ohm [0.01, 100]; torque_constant_nm_per_a [1e-4, 10]; back_emf_v_s_per_rad [0, 10] (motor side);
  # inertia_out_kg_m2 [0, 10] (rotor·N² + load share at the gear output); current_limit_a [0.05, 12.75]
pid:                         # one loop per motor on the gear-output angle; validated on load
  yaw: {kp_v_per_rad: 250, ki_v_per_rad_s: 2500, kd_v_s_per_rad: 2.5, d_cutoff_hz: 150, output_limit_v: 24, integral_limit_v: 6, kaw_per_s: 50}
  a:   {kp_v_per_rad: 250, ki_v_per_rad_s: 2500, kd_v_s_per_rad: 2.5, d_cutoff_hz: 150, output_limit_v: 24, integral_limit_v: 6, kaw_per_s: 50}
  b:   {kp_v_per_rad: 250, ki_v_per_rad_s: 2500, kd_v_s_per_rad: 2.5, d_cutoff_hz: 150, output_limit_v: 24, integral_limit_v: 6, kaw_per_s: 50}
  # kp_v_per_rad [0, 1e5]; ki_v_per_rad_s [0, 1e6]; kd_v_s_per_rad [0, 1e3]; d_cutoff_hz [1, 5000] and < Nyquist;
  # output_limit_v [0.1, 24]; integral_limit_v [0, output_limit_v]; kaw_per_s [0, 1e4] with kaw·period <= 1
feedforward:
  velocity: true             # Ke·N·φ̇_ref
  acceleration: true         # R/(Kt·N)·J_out·φ̈_ref
gravity:                     # head centre of mass in the head frame (docs/frames.md), for pitch/roll feed-forward
  head_mass_kg: 1.5          # [0, 20]
  com_forward_m: 0.02        # [-0.5, 0.5]
  com_up_m: 0.05             # [-0.5, 0.5]
  feedforward_scale: 1.0     # [0, 2]; 0 disables gravity feed-forward
trajectory:                  # jerk-limited set-point generator per joint
  bandwidth_rad_s: 40        # [1, 1000], with bandwidth·period <= 0.1: triple pole of the tracking law
  yaw:   {max_speed_deg_s: 171.9, max_accel_deg_s2: 1146, max_jerk_deg_s3: 17189}
  pitch: {max_speed_deg_s: 114.6, max_accel_deg_s2: 859.4, max_jerk_deg_s3: 14324}
  roll:  {max_speed_deg_s: 114.6, max_accel_deg_s2: 859.4, max_jerk_deg_s3: 14324}
  # max_speed_deg_s [1, 1000]; max_accel_deg_s2 [1, 1e5]; max_jerk_deg_s3 [1, 1e7]
gaze:                        # roll = k_roll · elevation · nearness(disparity) (SPEC §1)
  k_roll: 0.3                # [-1, 1]
  disparity_far_rad: 0.05    # [0, pi] nearness 0 at or below (≈3 m with D_V = 0.15 m)
  disparity_near_rad: 0.3    # [0, pi] nearness 1 at or above (≈0.5 m); > disparity_far_rad
homing:
  speed_deg_s: 17.2          # [0.1, 57] search ramp speed
  yaw_flag_edge_deg: 0.0     # [-80, 80] yaw of the half-range home flag's edge (flag closed while yaw > edge; the yaw drive's stop_pos bit)
  yaw_flag_search_deg: 100   # [1, 400], >= 90 + |yaw_flag_edge_deg| (checked on load) give up the flag search after this travel; the search always heads for the edge, so 90° + |edge| finds it from anywhere in ±90°, and a stuck flag (yaw has no stops) moves the head at most this far
  yaw_search_deg: 9.2        # [0.1, 360] then give up the index search after this travel (> one motor revolution)
  yaw_index_count: 0         # [0, 1048576] absolute count (mod counts_per_rev) of the yaw index pulse
  pitch_roll: hard_stop      # hard_stop (current-limited search of the + stops) | parked (power-on position is zero)
  current_limit_a: 0.6       # [0.05, 12.75] drive current limit during the hard-stop search
  stall_speed_deg_s: 0.57    # [0.01, 10] at the stop: joint speed below this ...
  stall_time_ms: 100         # [1, 5000] ... for this long
  search_travel_deg: 91.7    # [1, 360] give up a stop search after this travel
watchdog:                    # SPEC §7 safety timings
  feedback_timeout_periods: 3     # [1, 100] missing DRIVE_FB cycles → outputs off, FAULT
  gaze_deadline_ms: 500           # [10, 10000] gaze stream silence → decelerate to hold
  liveliness_lease_ms: 1000       # [10, 60000] owning client's DDS liveliness lease → hold
  e2e_budget_frames: 10           # [1, 1000] corrupt/stale/lost frames tolerated per drive ...
  e2e_leak_per_s: 10              # [0, 1e4] ... leaking at this rate
  max_encoder_jump_counts: 16384  # [1, 32767] counter step in one frame → encoder fault
  max_following_error_deg: 11.5   # [0.1, 90] |set-point − measured| at a gear output → FAULT
