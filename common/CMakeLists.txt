# Two libraries, so the build enforces the split between logic and DDS:
#  - uav_core: parameters and scenarios, math, the topic table, data paths. No DDS: the service
#    logic libraries link only this (and uav_map), and cannot see the generated types or the
#    DDS headers of common/dds/include.
#  - uav_dds: participant, readers and writers, the service skeleton, the command line, DDS
#    Security. The service executables link it.
add_library(uav_core STATIC
  src/math.cpp
  src/params.cpp
  src/scenario.cpp
  src/roles.cpp
  src/topic_table.cpp
  src/paths.cpp
  src/fatal.cpp
  src/walkers.cpp
  src/csv.cpp)
target_include_directories(uav_core PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(uav_core PRIVATE ${UAV_WARNINGS})
# uav_roles (cmake/roles.cmake): the generated registration of every role, made once every folder
# has declared its roles.
target_link_libraries(uav_core PUBLIC Eigen3::Eigen PRIVATE yaml-cpp uav_roles)

add_library(uav_dds STATIC
  dds/src/dds.cpp
  dds/src/cli.cpp
  dds/src/security.cpp
  dds/src/service.cpp)
target_include_directories(uav_dds PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/dds/include)
target_compile_options(uav_dds PRIVATE ${UAV_WARNINGS})
find_package(Threads REQUIRED)
target_link_libraries(uav_dds PUBLIC uav_core uav_msgs Threads::Threads)

uav_add_unit_test(common_test ${PROJECT_SOURCE_DIR}/tests/unit/common_test.cpp uav_core)
if(UAV_TESTS)
  target_compile_definitions(common_test PRIVATE UAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()
uav_add_unit_test(dds_test ${PROJECT_SOURCE_DIR}/tests/unit/dds_test.cpp uav_dds)

# The obstacle world (OctoMap) and the MCAP writer are separate libraries: only the services that
# need them link them.
find_package(octomap REQUIRED)
include(world.cmake)
include(mcap.cmake)
