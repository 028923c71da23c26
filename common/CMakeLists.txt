# libuav_common: parameters and scenarios, math, DDS helpers, the lockstep protocol.
add_library(uav_common STATIC
  src/math.cpp
  src/params.cpp
  src/scenario.cpp
  src/dds.cpp
  src/lockstep.cpp
  src/cli.cpp
  src/security.cpp)
target_include_directories(uav_common PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(uav_common PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_common PUBLIC uav_msgs Eigen3::Eigen PRIVATE yaml-cpp)
target_compile_definitions(uav_common PUBLIC UAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

uav_add_unit_test(common_test ${PROJECT_SOURCE_DIR}/tests/unit/common_test.cpp uav_common)

# The obstacle world (OctoMap) and the MCAP writer are separate libraries: only the services that
# need them link them.
find_package(octomap REQUIRED)
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/world.cmake)
  include(world.cmake)
endif()
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/mcap.cmake)
  include(mcap.cmake)
endif()
