# Every request type once, on the happy path: enable -> home -> track (gaze, joint, stream) -> stop.
# Run: python -m hil.client --domain N run hil/scripts/conformance.yaml (against dds_test_responder
# or neck_controller).
timeout_s: 2.0
steps:
  - expect_status: {mode: DISABLED, has_owner: false, within_s: 5}
  - request: get_parameters
    expect_parameters: {k_roll: 0.3}
  - request: take_control
  - expect_status: {has_owner: true}
  - request: enable
  - expect_status: {mode: READY}
  - request: home
  - expect_status: {mode: READY, homed: true, within_s: 5}
  - request: gaze_target
    args: {azimuth_rad: 0.5, elevation_rad: 0.2, disparity_rad: 0.2, confidence: 0.9, image_stamp_ns: 1000, target_id: 7}
  - expect_status: {mode: TRACKING}
  - expect_joint: {joint: yaw, value_rad: 0.5, tolerance_rad: 0.001, within_s: 2}
  - expect_joint: {joint: pitch, value_rad: 0.2, tolerance_rad: 0.001}
  - expect_joint: {joint: roll, value_rad: 0.06, tolerance_rad: 0.001}      # k_roll 0.3 * 0.2 * nearness 1
  - request: joint_target
    args: {position_rad: [-0.3, 0.1, -0.05], max_velocity_rad_s: 1.0}
  - expect_joint: {joint: yaw, value_rad: -0.3, tolerance_rad: 0.001}
  - expect_joint: {joint: roll, value_rad: -0.05, tolerance_rad: 0.001}
  - gaze_stream: {azimuth_rad: 0.25, elevation_rad: 0.0, rate_hz: 20, duration_s: 0.3}
  - expect_joint: {joint: yaw, value_rad: 0.25, tolerance_rad: 0.001}
  - request: set_parameters
    args: {parameters: {k_roll: 0.5}}
    expect_parameters: {k_roll: 0.5}
  - request: get_parameters
    args: {parameters: [k_roll]}
    expect_parameters: {k_roll: 0.5}
  - request: stop
  - expect_status: {mode: READY}
  - request: disable
  - expect_status: {mode: DISABLED}
  - request: release_control
  - expect_status: {has_owner: false}
