# neck_controller (issue #5): the real-time 3-axis servo server. Pure control code in control/,
# hardware backends in backends/, the RT loop and DDS glue in app/, tests in tests/.

add_library(panohead_neck_control
  control/src/kinematics.cpp
  control/src/pid.cpp
  control/src/trajectory.cpp)
target_include_directories(panohead_neck_control PUBLIC control/include)
panohead_warnings(panohead_neck_control)

panohead_add_gtest(neck_control_test
  SOURCES tests/kinematics_test.cpp tests/quadrature_test.cpp tests/pid_test.cpp tests/trajectory_test.cpp
  LIBS panohead_neck_control panohead_sim_quadrature)
