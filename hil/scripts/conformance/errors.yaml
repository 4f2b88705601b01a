# neck_controller conformance: every error code the protocol defines, against the REAL controller.
# A bad request always gets its code (never silence) and changes nothing (checked by status/joints).
# INTERNAL needs a control loop that stops answering: tested by neck_controller/tests (not scriptable).
timeout_s: 3.0
steps:
  - expect_status: {mode: DISABLED, has_owner: false, within_s: 10}
  # REJECTED_STATE from the server: motion without ownership.
  - request: enable
    expect: REJECTED_STATE
    expect_message: TAKE_CONTROL
  # VERSION_MISMATCH, UNKNOWN.
  - request: enable
    version: [2, 0]
    expect: VERSION_MISMATCH
  - request: 999
    expect: UNKNOWN
  - request: release_control                         # nobody owns control
    expect: REJECTED_STATE
  - request: take_control
  # REJECTED_STATE from the controller: state machine.
  - request: reset_fault
    expect: REJECTED_STATE
    expect_message: nothing to reset
  - request: joint_target                            # DISABLED: no targets
    args: {position_rad: [0.1, 0.0, 0.0]}
    expect: REJECTED_STATE
  - request: enable
  - request: gaze_target                             # READY but not homed
    args: {azimuth_rad: 0.1}
    expect: REJECTED_STATE
    expect_message: not homed
  - request: home
  - request: enable                                  # during HOMING
    expect: REJECTED_STATE
    expect_message: HOMING
  - request: home
    expect: REJECTED_STATE
  - expect_status: {mode: READY, homed: true, within_s: 30}
  # BUSY: a second client; reads and STOP/DISABLE stay allowed (safety).
  - request: get_parameters
    client: second
  - request: gaze_target
    client: second
    args: {azimuth_rad: 0.1}
    expect: BUSY
  - request: take_control
    client: second
    expect: BUSY
  - request: set_parameters
    client: second
    args: {parameters: {k_roll: 0.1}}
    expect: BUSY
  - request: release_control
    client: second
    expect: REJECTED_STATE
  - request: stop
    client: second
  # REJECTED_RANGE: out of range and non-finite values name the field; nothing moves.
  - request: joint_target
    args: {position_rad: [0.0, 1.0, 0.0]}
    expect: REJECTED_RANGE
    expect_message: pitch
  - request: joint_target
    args: {position_rad: [0.0, 0.0, -0.6]}
    expect: REJECTED_RANGE
    expect_message: roll
  - request: joint_target
    args: {position_rad: [.nan, 0.0, 0.0]}
    expect: REJECTED_RANGE
    expect_message: not finite
  - request: joint_target
    args: {position_rad: [.inf, 0.0, 0.0]}
    expect: REJECTED_RANGE
  - request: joint_target
    args: {position_rad: [0, 0, 0], max_velocity_rad_s: -1}
    expect: REJECTED_RANGE
  - request: joint_target
    args: {position_rad: [0, 0, 0], max_velocity_rad_s: 11}
    expect: REJECTED_RANGE
  - request: gaze_target
    args: {azimuth_rad: 4.0}
    expect: REJECTED_RANGE
    expect_message: azimuth_rad
  - request: gaze_target
    args: {azimuth_rad: 0.1, elevation_rad: -2.0}
    expect: REJECTED_RANGE
    expect_message: elevation_rad
  - request: gaze_target
    args: {azimuth_rad: 0.1, disparity_rad: -0.1}
    expect: REJECTED_RANGE
  - request: gaze_target
    args: {azimuth_rad: 0.1, confidence: .inf}
    expect: REJECTED_RANGE
  - expect_status: {mode: READY}
  - expect_joint: {joint: yaw, value_rad: 0.0, tolerance_rad: 0.002}
  - expect_joint: {joint: pitch, value_rad: 0.0, tolerance_rad: 0.002}
  # Parameters: ranges, unknown names, duplicates; a rejected set changes nothing (all or nothing).
  - request: set_parameters
    args: {parameters: {k_roll: 0.4}}
  - request: set_parameters
    args: {parameters: {k_roll: 0.1, soft_margin_pitch_rad: 5.0}}
    expect: REJECTED_RANGE
    expect_message: soft_margin_pitch_rad
  - request: set_parameters                          # each in range, together inconsistent (far >= near)
    args: {parameters: {k_roll: 0.1, disparity_far_rad: 0.5}}
    expect: REJECTED_RANGE
    expect_message: nothing changed
  - request: set_parameters
    args: {parameters: {k_roll: 1.5}}
    expect: REJECTED_RANGE
  - request: set_parameters
    args: {parameters: {kp_a_v_per_rad: .nan}}
    expect: REJECTED_RANGE
  - request: set_parameters
    args: {parameters: {no_such_parameter: 1.0}}
    expect: REJECTED_INVALID
  - request: get_parameters
    args: {parameters: [bogus]}
    expect: REJECTED_INVALID
  - request: get_parameters
    args: {parameters: [k_roll, disparity_far_rad]}
    expect_parameters: {k_roll: 0.4, disparity_far_rad: 0.05}
  # Re-planning parameters only at rest.
  - request: joint_target
    args: {position_rad: [0.8, 0.0, 0.0], max_velocity_rad_s: 0.5}
  - request: set_parameters
    args: {parameters: {max_speed_yaw_rad_s: 1.0}}
    expect: REJECTED_STATE
    expect_message: at rest
  - request: stop
  - request: disable
  - request: disable                                 # idempotent
  - request: release_control
