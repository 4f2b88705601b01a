# vision_pc/client (issue #8 item 5): the DDS client of the neck controller and the rig -> base
# gaze conversion used by `vision_pc run`.
add_library(panohead_neck_client src/neck_client.cpp src/gaze.cpp src/target_gaze.cpp)
target_include_directories(panohead_neck_client PUBLIC include)
target_link_libraries(panohead_neck_client PUBLIC panohead_perception panohead_geometry PRIVATE panohead_dds_types panohead_dds_qos)
panohead_warnings(panohead_neck_client)

panohead_add_gtest(neck_client_test SOURCES tests/gaze_test.cpp tests/target_gaze_test.cpp LIBS panohead_neck_client)
