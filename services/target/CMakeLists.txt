# The target role: a scripted walker (line, sine) and, later, the OMPL planner.
cmake_language(DEFER CALL include ${CMAKE_CURRENT_SOURCE_DIR}/planner.cmake)
add_library(target_lib STATIC src/scripted.cpp)
target_include_directories(target_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(target_lib PRIVATE ${UAV_WARNINGS})
target_link_libraries(target_lib PUBLIC uav_common)

add_library(target_serve STATIC src/serve.cpp)
target_compile_options(target_serve PRIVATE ${UAV_WARNINGS})
target_link_libraries(target_serve PUBLIC uav_common)

add_executable(uav_target_scripted src/scripted_main.cpp src/scripted_node.cpp)
target_compile_options(uav_target_scripted PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_target_scripted PRIVATE target_lib target_serve)

uav_add_unit_test(target_test ${PROJECT_SOURCE_DIR}/tests/unit/target_test.cpp target_lib)

# The planned target (report sections 3.6-3.7): OMPL's RRT-Connect through the octomap, Bezier
# corners, and the walker. OMPL stays private: the public header has no OMPL types.
find_package(octomap REQUIRED)
find_package(ompl REQUIRED)
add_library(planner_lib STATIC src/planner.cpp)
target_include_directories(planner_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(planner_lib SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_compile_options(planner_lib PRIVATE ${UAV_WARNINGS})
# OMPL_LIBRARIES also names the Boost libraries OMPL links (filesystem, serialization, system).
target_link_libraries(planner_lib PUBLIC uav_common octomap PRIVATE ${OMPL_LIBRARIES})

uav_add_unit_test(planner_test ${PROJECT_SOURCE_DIR}/tests/unit/planner_test.cpp planner_lib)
