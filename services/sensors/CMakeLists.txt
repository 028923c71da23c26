# Sensors: the eight proximity beams over the OctoMap world as a DDS-free library, its unit test,
# and (once node.cpp exists) the service executable that publishes the map and the beams.
add_library(sensors_lib STATIC src/proximity.cpp)
target_include_directories(sensors_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(sensors_lib PRIVATE ${UAV_WARNINGS})
target_link_libraries(sensors_lib PUBLIC uav_world)

uav_add_unit_test(sensors_test ${PROJECT_SOURCE_DIR}/tests/unit/sensors_test.cpp sensors_lib)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/node.cpp)
  add_executable(uav_sensors src/main.cpp src/node.cpp)
  target_compile_options(uav_sensors PRIVATE ${UAV_WARNINGS})
  target_link_libraries(uav_sensors PRIVATE sensors_lib)
endif()
