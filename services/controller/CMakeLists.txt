# Controller: the cascaded follow controller and mixer as a DDS-free library, its unit test, and
# (once node.cpp exists) the service executable that wires it to the topics.
add_library(controller_lib STATIC src/follow_controller.cpp)
target_include_directories(controller_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(controller_lib PRIVATE ${UAV_WARNINGS})
target_link_libraries(controller_lib PUBLIC uav_common)

uav_add_unit_test(controller_test ${PROJECT_SOURCE_DIR}/tests/unit/controller_test.cpp controller_lib)

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/node.cpp)
  add_executable(uav_controller src/main.cpp src/node.cpp)
  target_compile_options(uav_controller PRIVATE ${UAV_WARNINGS})
  target_link_libraries(uav_controller PRIVATE controller_lib)
endif()
