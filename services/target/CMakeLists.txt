# The target role: a scripted walker (line, sine) and the OMPL planner (report sections 3.6-3.7),
# two executables on one DDS side (src/target_service.cpp). The libraries are DDS-free.
add_library(target_lib STATIC src/scripted.cpp src/step.cpp)
target_include_directories(target_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(target_lib PRIVATE ${UAV_WARNINGS})
target_link_libraries(target_lib PUBLIC uav_core)
uav_add_unit_test(target_test ${PROJECT_SOURCE_DIR}/tests/unit/target_test.cpp target_lib)

# RRT-Connect through the octomap, Bezier corners, and the walker. OMPL stays private: the public
# header has no OMPL types.
find_package(octomap REQUIRED)
find_package(ompl REQUIRED)
add_library(planner_lib STATIC src/planner.cpp)
target_include_directories(planner_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_include_directories(planner_lib SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
target_compile_options(planner_lib PRIVATE ${UAV_WARNINGS})
# OMPL_LIBRARIES also names the Boost libraries OMPL links (filesystem, serialization, system).
target_link_libraries(planner_lib PUBLIC uav_core octomap PRIVATE ${OMPL_LIBRARIES})
uav_add_unit_test(planner_test ${PROJECT_SOURCE_DIR}/tests/unit/planner_test.cpp planner_lib)

add_library(target_service STATIC src/target_service.cpp)
target_compile_options(target_service PRIVATE ${UAV_WARNINGS})
target_link_libraries(target_service PUBLIC target_lib uav_dds)

add_library(target_scripted_service STATIC src/scripted_service.cpp)
target_compile_options(target_scripted_service PRIVATE ${UAV_WARNINGS})
target_link_libraries(target_scripted_service PUBLIC target_lib target_service)
uav_service_executable(uav_target_scripted uav::target scripted_factory target_scripted_service)

add_library(target_planner_service STATIC src/planner_service.cpp)
target_compile_options(target_planner_service PRIVATE ${UAV_WARNINGS})
target_link_libraries(target_planner_service PUBLIC planner_lib target_service uav_map)
uav_service_executable(uav_target_planner uav::target planner_factory target_planner_service)

# The role, declared once for the registry of roles (uav/roles.hpp).
uav_add_role(target src/role.cpp)
