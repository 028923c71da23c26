# libuav_map: the obstacle world rasterised into an OctoMap OcTree, its binary form for the
# world/octomap topic, and clearance queries. Included from common/CMakeLists.txt.
find_package(octomap REQUIRED)

add_library(uav_map STATIC src/world.cpp)
target_include_directories(uav_map PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# The variables, not the imported targets: imported targets are visible only below this
# directory, while services elsewhere in the tree link uav_map.
target_include_directories(uav_map SYSTEM PUBLIC ${OCTOMAP_INCLUDE_DIRS})
target_compile_options(uav_map PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_map PUBLIC uav_core ${OCTOMAP_LIBRARIES})

uav_add_unit_test(world_test ${PROJECT_SOURCE_DIR}/tests/unit/world_test.cpp uav_map)
