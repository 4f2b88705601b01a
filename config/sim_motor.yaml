# sim_motor configuration (SPEC §6, §7; sim_motor/README.md). Every key documented with its range;
# unknown keys are rejected. Units are in the key names. Motor data: Maxon RE 25 (Ø25 mm,
# graphite brushes, 20 W, 24 V winding, catalogue no. 118752), approximate catalogue values:
# terminal resistance 2.32 Ω, terminal inductance 0.24 mH, torque constant 23.4 mN·m/A (= speed
# constant 408 rpm/V), rotor inertia 10.8 g·cm², no-load current ≈ 30 mA at 9660 rpm (→ friction).
plant:
  period_us: 1000            # [100, 10000] plant step; must equal the controller period in lockstep
  substeps: 20               # [1, 1000] integration sub-steps per period (50 µs at the defaults)
  seed: 1                    # [0, 2^31-1] random streams (encoder noise, fault injection rates)
supply:
  nominal_v: 24.0            # [6, 48] supply voltage
  source_resistance_ohm: 0.0 # [0, 10] load-dependent sag: V_bus = nominal − injected sag − R·Σ|i|
  undervoltage_v: 18.0       # [0, 47] below this the drives trip (latched undervoltage fault)
drive:
  default_current_limit_a: 2.0  # [0, 12.75] limit until a DRIVE_CONFIG arrives
  overcurrent_a: 8.0            # [0.1, 50] hardware trip level (latched overcurrent fault)
  command_timeout_ms: 10.0      # [1, 1000] SPEC §7: no valid DRIVE_CMD for this long → output off + fault
  stall_current_fraction: 0.9   # [0.1, 1] stall reported when |i| ≥ fraction × current limit ...
  stall_speed_rad_s: 1.0        # [0, 100] ... and |motor speed| below this ...
  stall_time_ms: 200.0          # [1, 10000] ... for this long (reported, not latched)
pitch_roll_motor:               # motors A and B behind the differential (identical)
  resistance_ohm: 2.32          # [0.01, 1000] armature (terminal) resistance
  inductance_mh: 0.24           # [0.001, 100] armature inductance
  torque_constant_nm_per_a: 0.0234   # [1e-4, 10] Kt
  back_emf_v_s_per_rad: 0.0234       # [1e-4, 10] Ke (= Kt in SI for an ideal machine)
  rotor_inertia_g_cm2: 10.8     # [0.01, 100000] rotor + gearbox input inertia (1 g·cm² = 1e-7 kg·m²)
  viscous_nm_s_per_rad: 2.0e-7  # [0, 1] motor-side viscous friction
  coulomb_mnm: 0.5              # [0, 1000] motor-side Coulomb friction (≈ Kt × no-load current)
  gear_ratio: 138.0             # [1, 10000] SPEC §1: 360° / (2000 · 138) = 0.0013° per count
  backlash_deg: 0.1             # [0, 5] total play at the gear output
  gear_stiffness_nm_per_rad: 3000.0  # [10, 1e6] output-side torsional stiffness when engaged
  gear_damping_nm_s_per_rad: 3.0     # [0, 1e4] output-side damping when engaged
  brake_holding_mnm: 0.0        # [0, 1000] spring-applied holding brake on the motor shaft, engaged while the bridge is off (0: none fitted)
yaw_motor:                      # yaw drive: less reduction, looser gearbox (SPEC §1)
  resistance_ohm: 2.32          # [0.01, 1000]
  inductance_mh: 0.24           # [0.001, 100]
  torque_constant_nm_per_a: 0.0234   # [1e-4, 10]
  back_emf_v_s_per_rad: 0.0234       # [1e-4, 10]
  rotor_inertia_g_cm2: 10.8     # [0.01, 100000]
  viscous_nm_s_per_rad: 2.0e-7  # [0, 1]
  coulomb_mnm: 0.5              # [0, 1000]
  gear_ratio: 60.0              # [1, 10000]
  backlash_deg: 0.3             # [0, 5]
  gear_stiffness_nm_per_rad: 3000.0  # [10, 1e6]
  gear_damping_nm_s_per_rad: 3.0     # [0, 1e4]
  brake_holding_mnm: 0.0        # [0, 1000]
joints:
  yaw:
    inertia_kg_m2: 0.015        # [1e-5, 10] head inertia about the yaw axis
    viscous_nm_s_per_rad: 0.01  # [0, 100] bearing friction
    initial_deg: 0.0            # [-180, 180] angle at start (no stops on yaw)
    home_flag: true             # half-range home flag on the yaw output (reported as the yaw drive's stop_pos bit)
    home_flag_edge_deg: 0.0     # [-90, 90] the flag reads closed while yaw > this, open otherwise
  pitch:
    inertia_kg_m2: 0.012        # [1e-5, 10]
    viscous_nm_s_per_rad: 0.01  # [0, 100]
    stop_deg: 40.0              # [1, 90] mechanical stops at ±stop_deg (SPEC §1)
    initial_deg: 0.0            # strictly inside ±stop_deg
  roll:
    inertia_kg_m2: 0.010        # [1e-5, 10]
    viscous_nm_s_per_rad: 0.01  # [0, 100]
    stop_deg: 30.0              # [1, 90] mechanical stops at ±stop_deg (SPEC §1)
    initial_deg: 0.0            # strictly inside ±stop_deg
stops:
  stiffness_nm_per_rad: 20000.0 # [100, 1e7] joint-side contact stiffness (spring–damper)
  damping_nm_s_per_rad: 20.0    # [0, 1e5] contact damping (never pulls)
gravity:                        # head centre of mass in the head frame (docs/frames.md)
  head_mass_kg: 1.5             # [0, 20]
  com_forward_m: 0.02           # [-0.5, 0.5] along head +x (face direction)
  com_up_m: 0.05                # [-0.5, 0.5] along head +z
  g_m_s2: 9.81                  # [0, 20]
encoder:
  lines_per_rev: 500            # [1, 100000] ×4 decoding → 2000 counts per motor revolution
  index_deg: 0.0                # [0, 360) motor angle of the index pulse
  noise_counts: 0.0             # [0, 100] std dev of read noise added to each reported count
realtime:
  priority: 0                   # [0, 99] SCHED_FIFO priority of the plant thread (0: normal scheduling)
  lock_memory: false            # mlockall() at start (needs CAP_IPC_LOCK)
