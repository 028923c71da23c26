# The planner executable of the target role, included deferred (at the end of this directory)
# because planner_lib is declared after it.
add_executable(uav_target_planner ${CMAKE_CURRENT_SOURCE_DIR}/src/planner_main.cpp
                                  ${CMAKE_CURRENT_SOURCE_DIR}/src/planner_node.cpp)
target_compile_options(uav_target_planner PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_target_planner PRIVATE planner_lib target_serve uav_world)
