# neck_controller (issue #5): the real-time 3-axis servo server. Pure control code in control/,
# hardware backends in backends/, the RT loop and DDS glue in app/, tests in tests/.

add_library(panohead_neck_control
  control/src/kinematics.cpp
  control/src/pid.cpp
  control/src/trajectory.cpp
  control/src/limits_gaze.cpp
  control/src/controller.cpp)
target_include_directories(panohead_neck_control PUBLIC control/include)
panohead_warnings(panohead_neck_control)

panohead_add_gtest(neck_control_test
  SOURCES tests/kinematics_test.cpp tests/quadrature_test.cpp tests/pid_test.cpp tests/trajectory_test.cpp
  LIBS panohead_neck_control panohead_sim_quadrature)

# Simulated drives on sim_motor's plant model: the closed-loop fixture of the unit tests.
add_library(panohead_neck_sim_drives backends/src/sim_drives.cpp)
target_include_directories(panohead_neck_sim_drives PUBLIC backends/include)
target_link_libraries(panohead_neck_sim_drives PUBLIC panohead_neck_control panohead_sim_model)
panohead_warnings(panohead_neck_sim_drives)

panohead_add_gtest(neck_closed_loop_test
  SOURCES tests/controller_test.cpp tests/closed_loop_test.cpp
  LIBS panohead_neck_sim_drives)

# Hardware backends: SocketCAN drives and libgpiod (v1) E-stop / encoder lines.
pkg_check_modules(GPIOD REQUIRED IMPORTED_TARGET libgpiod)
add_library(panohead_neck_backends backends/src/can_drives.cpp backends/src/gpio_estop.cpp)
target_include_directories(panohead_neck_backends PUBLIC backends/include)
target_link_libraries(panohead_neck_backends PUBLIC panohead_neck_control panohead_can_protocol panohead_canbus PRIVATE PkgConfig::GPIOD)
panohead_warnings(panohead_neck_backends)

# The RT loop, hand-off and config loader; the binary.
add_library(panohead_neck_app app/src/app_config.cpp app/src/control_loop.cpp)
target_include_directories(panohead_neck_app PUBLIC app/include)
target_link_libraries(panohead_neck_app PUBLIC panohead_neck_backends panohead_neck_sim_drives PRIVATE panohead_config Threads::Threads)
panohead_warnings(panohead_neck_app)

# The DDS side (non-RT): RequestHandler over the loop's hand-off.
add_library(panohead_neck_dds app/src/dds_handler.cpp)
target_link_libraries(panohead_neck_dds PUBLIC panohead_neck_app panohead_dds_server)
panohead_warnings(panohead_neck_dds)

add_executable(neck_controller app/src/main.cpp)
target_link_libraries(neck_controller PRIVATE panohead_neck_dds panohead_config)
panohead_warnings(neck_controller)

panohead_add_gtest(neck_app_test SOURCES tests/app_test.cpp LIBS panohead_neck_app panohead_neck_dds panohead_neck_sim_drives panohead_config panohead_sim_nodes)
if(TARGET neck_app_test)
  target_compile_definitions(neck_app_test PRIVATE PANOHEAD_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# libgpiod backends against a gpio-sim chip (skips without one: run through ci/vcan-run --gpio-sim).
panohead_add_gtest(neck_gpio_test SOURCES tests/gpio_sim_test.cpp LIBS panohead_neck_backends)
