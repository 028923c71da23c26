# uav_scenario: validates a scenario and prints what deploy/run.sh needs from it.
add_executable(uav_scenario scenario_tool.cpp)
target_compile_options(uav_scenario PRIVATE ${UAV_WARNINGS})
find_package(nlohmann_json 3 REQUIRED)
target_link_libraries(uav_scenario PRIVATE uav_core uav_map planner_lib nlohmann_json::nlohmann_json)

# uav_mcap_info: checks an MCAP recording and prints its schemas, channels and times.
add_executable(uav_mcap_info mcap_info.cpp)
target_compile_options(uav_mcap_info PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_mcap_info PRIVATE uav_mcap uav_core)

# uav_floor: the step function of every role in the lockstep data flow of one run, in one process
# without DDS; prints the compute cost per tick of each role and the real-time factor.
add_executable(uav_floor floor.cpp)
target_compile_options(uav_floor PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_floor PRIVATE dynamics_lib sensors_lib estimator_lib detector_lib
                                        tracker_lib avoidance_lib controller_lib target_lib world_role_lib
                                        planner_lib uav_map uav_core)

# The launcher's policy (tools/launch_policy.py): restarts, scheduling, exit statuses.
if(UAV_TESTS)
  find_package(Python3 REQUIRED COMPONENTS Interpreter)
  add_test(NAME launch_policy
           COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/launch_policy_test.py)
  set_tests_properties(launch_policy PROPERTIES LABELS unit)
endif()
