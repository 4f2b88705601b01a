# neck_controller conformance: ownership and the client watchdogs (SPEC §4): the owner's gaze
# stream missing its deadline, and the owner vanishing, both decelerate to hold (TRACKING -> READY).
timeout_s: 3.0
steps:
  - expect_status: {mode: DISABLED, has_owner: false, within_s: 10}
  - request: take_control
  - request: enable
  - request: home
  - expect_status: {mode: READY, homed: true, within_s: 30}
  # A streaming owner that stops streaming: hold within the deadline (500 ms).
  - gaze_stream: {azimuth_rad: 0.3, rate_hz: 20, duration_s: 0.5}
  - expect_status: {mode: READY, within_s: 3}
  # A non-owner's stream is ignored.
  - gaze_stream: {azimuth_rad: -0.4, rate_hz: 20, duration_s: 0.5, client: other}
  - expect_status: {mode: READY}
  - sleep_s: 0.5
  - expect_joint: {joint: yaw, value_rad: 0.15, tolerance_rad: 0.2}      # still held near 0..0.3, not at -0.4
  # Owner loss: the owner tracks, then its participant vanishes -> hold, ownership free.
  - request: gaze_target
    args: {azimuth_rad: 0.2}
  - expect_status: {mode: TRACKING}
  - close_client: main
  - expect_status: {mode: READY, has_owner: false, within_s: 5}
  - request: take_control
    client: other
  - request: joint_target
    client: other
    args: {position_rad: [0.0, 0.0, 0.0]}
  - expect_joint: {joint: yaw, value_rad: 0.0, tolerance_rad: 0.002, within_s: 5}
  - request: disable
    client: other
  - request: release_control
    client: other
