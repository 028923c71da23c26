# The world role: the static world (the OctoMap of the scenario's obstacles) and the walkers of
# each tick. A DDS-free library (world/step.hpp) and its unit test, the service (src/node.cpp) and
# two executables: uav_world (the scenario's walkers) and uav_world_shadow (another mover, for the
# swap test). The library is world_role_lib: uav_map is the OctoMap library it links.
add_library(world_role_lib STATIC src/step.cpp)
target_include_directories(world_role_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(world_role_lib PRIVATE ${UAV_WARNINGS})
target_link_libraries(world_role_lib PUBLIC uav_core uav_map)
uav_add_unit_test(world_role_test ${PROJECT_SOURCE_DIR}/tests/unit/world_role_test.cpp
                  world_role_lib)

add_library(world_service STATIC src/node.cpp)
target_compile_options(world_service PRIVATE ${UAV_WARNINGS})
target_link_libraries(world_service PUBLIC world_role_lib uav_dds)
uav_service_executable(uav_world uav::world factory world_service)
uav_service_executable(uav_world_shadow uav::world shadow_factory world_service)

# The role, declared once for the registry of roles (uav/roles.hpp).
uav_add_role(world src/role.cpp)
