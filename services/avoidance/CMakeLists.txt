# Avoidance: the repulsive + vortex field and its heuristics as a DDS-free library, its unit test,
# and (once node.cpp exists) the service executable that wires it to the topics.
add_library(avoidance_lib STATIC src/vortex_field.cpp)
target_include_directories(avoidance_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(avoidance_lib PRIVATE ${UAV_WARNINGS})
target_link_libraries(avoidance_lib PUBLIC uav_common)

uav_add_unit_test(avoidance_test ${PROJECT_SOURCE_DIR}/tests/unit/avoidance_test.cpp avoidance_lib)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/node.cpp)
  add_executable(uav_avoidance src/main.cpp src/node.cpp)
  target_compile_options(uav_avoidance PRIVATE ${UAV_WARNINGS})
  target_link_libraries(uav_avoidance PRIVATE avoidance_lib)
endif()
