# uav_scenario: validates a scenario and prints what deploy/run.sh needs from it.
add_executable(uav_scenario scenario_tool.cpp)
target_compile_options(uav_scenario PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_scenario PRIVATE uav_core)

# uav_mcap_info: checks an MCAP recording and prints its schemas, channels and times.
add_executable(uav_mcap_info mcap_info.cpp)
target_compile_options(uav_mcap_info PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_mcap_info PRIVATE uav_mcap)
