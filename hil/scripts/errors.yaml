# Every error rule: each bad request gets its error code (never silence, never motion).
timeout_s: 2.0
steps:
  # Motion without control, version mismatch, unknown kind, nil-free client id is automatic.
  - request: enable
    expect: REJECTED_STATE
    expect_message: TAKE_CONTROL
  - request: enable
    version: [2, 0]
    expect: VERSION_MISMATCH
  - request: 999
    expect: UNKNOWN
  - request: take_control
  - request: enable
  - request: home
  - expect_status: {mode: READY, homed: true, within_s: 5}
  # A second client: reads fine, motion gets BUSY, stop is allowed (safety).
  - request: get_parameters
    client: second
  - request: gaze_target
    client: second
    args: {azimuth_rad: 0.1}
    expect: BUSY
  - request: take_control
    client: second
    expect: BUSY
  - request: release_control
    client: second
    expect: REJECTED_STATE
  # Out of range and non-finite values: REJECTED_RANGE naming the field, nothing moves.
  - request: joint_target
    args: {position_rad: [0.0, 1.0, 0.0]}
    expect: REJECTED_RANGE
    expect_message: pitch
  - request: joint_target
    args: {position_rad: [.nan, 0.0, 0.0]}
    expect: REJECTED_RANGE
    expect_message: not finite
  - request: gaze_target
    args: {azimuth_rad: 4.0}
    expect: REJECTED_RANGE
    expect_message: azimuth_rad
  - request: gaze_target
    args: {azimuth_rad: 0.1, confidence: .inf}
    expect: REJECTED_RANGE
  - request: joint_target
    args: {position_rad: [0, 0, 0], max_velocity_rad_s: -1}
    expect: REJECTED_RANGE
  - expect_status: {mode: READY}
  - expect_joint: {joint: pitch, value_rad: 0.0, tolerance_rad: 1.0e-9}
  # Parameters: unknown names, ranges; a rejected set changes nothing (all or nothing).
  - request: set_parameters
    args: {parameters: {k_roll: 0.4}}
  - request: set_parameters
    args: {parameters: {k_roll: 0.1, soft_margin_rad: 5.0}}
    expect: REJECTED_RANGE
    expect_message: soft_margin_rad
  - request: set_parameters
    args: {parameters: {no_such_parameter: 1.0}}
    expect: REJECTED_INVALID
  - request: set_parameters
    args: {parameters: {k_roll: 1.5}}
    expect: REJECTED_RANGE
  - request: get_parameters
    args: {parameters: [bogus]}
    expect: REJECTED_INVALID
  - request: get_parameters
    args: {parameters: [k_roll]}
    expect_parameters: {k_roll: 0.4}
