# The recorder: every topic to CSV and MCAP, metrics.json from ground truth.
uav_add_service(recorder SOURCES src/metrics.cpp LINK uav_core)
target_link_libraries(recorder_service PRIVATE uav_world uav_mcap)
