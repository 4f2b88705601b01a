# neck_controller conformance: every request kind on its happy path, against the REAL controller
# (servo motion, so joint expectations have a settle time and a tolerance).
# Run: neck_controller --backend sim --dds-domain N  (or --backend can with sim_motor), then
#      python -m hil.client --domain N run hil/scripts/conformance/requests.yaml
# Fresh controller: DISABLED, not homed, default config (k_roll 0.3, disparity 0.05..0.3 rad).
timeout_s: 3.0
steps:
  - expect_status: {mode: DISABLED, homed: false, has_owner: false, within_s: 10}
  - request: get_parameters                          # REQ_GET_PARAMETERS, all, no ownership needed
    expect_parameters: {k_roll: 0.3, disparity_far_rad: 0.05, disparity_near_rad: 0.3}
  - request: take_control                            # REQ_TAKE_CONTROL
  - expect_status: {has_owner: true}
  - request: take_control                            # already own: OK again
  - request: enable                                  # REQ_ENABLE: unhomed READY holds in place
    expect_message: not homed
  - expect_status: {mode: READY, homed: false}
  - request: home                                    # REQ_HOME: yaw index, pitch/roll hard stops
    expect_message: homing
  - expect_status: {mode: HOMING}
  - expect_status: {mode: READY, homed: true, within_s: 30}
  - expect_joint: {joint: pitch, value_rad: 0.0, tolerance_rad: 0.002, within_s: 3}
  - request: gaze_target                             # REQ_GAZE_TARGET: yaw <- az, pitch <- el, roll <- k_roll*el*nearness
    args: {azimuth_rad: 0.5, elevation_rad: 0.2, disparity_rad: 0.3, confidence: 0.9, image_stamp_ns: 1000, target_id: 7}
  - expect_status: {mode: TRACKING}
  - expect_joint: {joint: yaw, value_rad: 0.5, tolerance_rad: 0.002, within_s: 5}
  - expect_joint: {joint: pitch, value_rad: 0.2, tolerance_rad: 0.002, within_s: 3}
  - expect_joint: {joint: roll, value_rad: 0.06, tolerance_rad: 0.002, within_s: 3}   # 0.3 * 0.2 * nearness 1
  - request: joint_target                            # REQ_JOINT_TARGET with a speed limit
    args: {position_rad: [-0.3, 0.1, -0.05], max_velocity_rad_s: 1.0}
  - expect_joint: {joint: yaw, value_rad: -0.3, tolerance_rad: 0.002, within_s: 5}
  - expect_joint: {joint: pitch, value_rad: 0.1, tolerance_rad: 0.002, within_s: 3}
  - expect_joint: {joint: roll, value_rad: -0.05, tolerance_rad: 0.002, within_s: 3}
  - request: joint_target                            # past the soft limit (range - 2 deg): clamped, OK
    args: {position_rad: [1.5707963, 0.0, 0.0]}
  - expect_joint: {joint: yaw, value_rad: 1.5359897, tolerance_rad: 0.002, within_s: 8}  # 88 deg
  - gaze_stream: {azimuth_rad: 0.25, elevation_rad: 0.0, rate_hz: 20, duration_s: 2.5}
  - expect_joint: {joint: yaw, value_rad: 0.25, tolerance_rad: 0.002, within_s: 3}
  - request: set_parameters                          # REQ_SET_PARAMETERS (owner), values echoed
    args: {parameters: {k_roll: 0.5, kp_yaw_v_per_rad: 260}}
    expect_parameters: {k_roll: 0.5, kp_yaw_v_per_rad: 260}
  - request: get_parameters
    args: {parameters: [k_roll]}
    expect_parameters: {k_roll: 0.5}
  - request: gaze_target                             # the new k_roll is used: roll = 0.5 * 0.1 * 1
    args: {azimuth_rad: 0.0, elevation_rad: 0.1, disparity_rad: 0.5}
  - expect_joint: {joint: roll, value_rad: 0.05, tolerance_rad: 0.002, within_s: 5}
  - request: stop                                    # REQ_STOP: decelerate to hold
  - expect_status: {mode: READY}
  - sleep_s: 1.0                                     # decelerated and settled
  - request: set_parameters                          # at rest: a soft margin may change
    args: {parameters: {soft_margin_yaw_rad: 0.1}}
    expect_parameters: {soft_margin_yaw_rad: 0.1}
  - request: disable                                 # REQ_DISABLE: outputs off
  - expect_status: {mode: DISABLED, homed: true}
  - request: enable                                  # homed stays homed
    expect_message: enabled
  - expect_status: {mode: READY}
  - request: disable
  - request: release_control                         # REQ_RELEASE_CONTROL
  - expect_status: {has_owner: false}
