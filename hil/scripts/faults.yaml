# Fault path: a fault stops tracking, targets are refused until RESET_FAULT, then re-enable.
# (dds_test_responder injects a fault with parameter test_inject_fault = 1.)
timeout_s: 2.0
steps:
  - request: take_control
  - request: enable
  - request: home
  - expect_status: {mode: READY, homed: true, within_s: 5}
  - request: gaze_target
    args: {azimuth_rad: 0.3}
  - expect_status: {mode: TRACKING}
  - request: set_parameters
    args: {parameters: {test_inject_fault: 1}}
  - expect_status: {mode: FAULT, fault_text: test_inject_fault}
  - request: gaze_target
    args: {azimuth_rad: 0.1}
    expect: REJECTED_STATE
  - request: enable
    expect: REJECTED_STATE
  - request: reset_fault
  - expect_status: {mode: DISABLED}
  - request: reset_fault
    expect: REJECTED_STATE
  - request: enable
  - expect_status: {mode: READY}
