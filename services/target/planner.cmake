# The planner executable of the target role (included deferred, at the end of this directory,
# so it can use planner_lib wherever that is declared).
if(NOT TARGET planner_lib)
  find_package(ompl REQUIRED)
  add_library(planner_lib STATIC ${CMAKE_CURRENT_SOURCE_DIR}/src/planner.cpp)
  target_include_directories(planner_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                                         PRIVATE ${OMPL_INCLUDE_DIRS})
  target_compile_options(planner_lib PRIVATE ${UAV_WARNINGS})
  target_link_libraries(planner_lib PUBLIC uav_common uav_world PRIVATE ${OMPL_LIBRARIES})
  uav_add_unit_test(planner_test ${PROJECT_SOURCE_DIR}/tests/unit/planner_test.cpp planner_lib)
endif()
add_executable(uav_target_planner ${CMAKE_CURRENT_SOURCE_DIR}/src/planner_main.cpp
                                  ${CMAKE_CURRENT_SOURCE_DIR}/src/planner_node.cpp)
target_compile_options(uav_target_planner PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_target_planner PRIVATE planner_lib target_serve uav_world)
