# The recorder: every topic to CSV and MCAP, metrics.json from ground truth.
find_package(nlohmann_json 3 REQUIRED)
uav_add_service(recorder SOURCES src/metrics.cpp LINK uav_core)
target_link_libraries(recorder_lib PRIVATE nlohmann_json::nlohmann_json)
target_link_libraries(recorder_service PRIVATE uav_map uav_mcap)
# The tests read metrics.json as JSON.
target_link_libraries(recorder_test PRIVATE nlohmann_json::nlohmann_json)

# The role, declared once for the registry of roles (uav/roles.hpp).
uav_add_role(recorder src/role.cpp)
