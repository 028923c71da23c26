# The recorder: every topic to CSV and MCAP, metrics.json from ground truth.
find_package(nlohmann_json 3 REQUIRED)
uav_add_service(recorder SOURCES src/metrics.cpp LINK uav_core)
target_link_libraries(recorder_lib PRIVATE nlohmann_json::nlohmann_json)
# The ground truth from the samples (no DDS, the messages' types): the recorder's, and uav_metrics'
# from run.mcap.
add_library(recorder_truth STATIC src/ground_truth.cpp)
target_compile_options(recorder_truth PRIVATE ${UAV_WARNINGS})
target_link_libraries(recorder_truth PUBLIC recorder_lib uav_msgs PRIVATE uav_dds uav_map)
target_link_libraries(recorder_service PRIVATE recorder_truth uav_map uav_mcap)

# uav_metrics: metrics.json from run.mcap, for a run whose recorder died before writing it.
add_executable(uav_metrics src/metrics_main.cpp)
target_compile_options(uav_metrics PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_metrics PRIVATE recorder_truth uav_dds uav_mcap nlohmann_json::nlohmann_json)
# The tests read metrics.json as JSON.
if(UAV_TESTS)
  target_link_libraries(recorder_test PRIVATE nlohmann_json::nlohmann_json)
endif()

# The role, declared once for the registry of roles (uav/roles.hpp).
uav_add_role(recorder src/role.cpp)
