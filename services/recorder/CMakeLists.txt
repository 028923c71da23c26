# The recorder: every topic to CSV, metrics.json from ground truth.
add_library(recorder_lib STATIC src/metrics.cpp)
target_include_directories(recorder_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(recorder_lib PRIVATE ${UAV_WARNINGS})
target_link_libraries(recorder_lib PUBLIC uav_common)

add_executable(uav_recorder src/main.cpp src/node.cpp)
target_compile_options(uav_recorder PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_recorder PRIVATE recorder_lib uav_world uav_mcap)

uav_add_unit_test(recorder_test ${PROJECT_SOURCE_DIR}/tests/unit/recorder_test.cpp recorder_lib)
