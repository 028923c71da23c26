# The example role (example.hpp): its declaration, its service and executable, and its test. The
# whole of it is this folder and the add_subdirectory line of tests/CMakeLists.txt.
uav_add_role(example role.cpp)
add_library(example_service STATIC node.cpp)
target_compile_options(example_service PRIVATE ${UAV_WARNINGS})
target_link_libraries(example_service PUBLIC uav_dds)
uav_service_executable(uav_example uav::example factory example_service)
add_test(NAME integration_example_role
         COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/test_example_role.py)
math(EXPR _uav_example_domain "${UAV_INTEGRATION_DOMAIN_BASE} + 30")
set_tests_properties(integration_example_role PROPERTIES
  ENVIRONMENT "UAV_TEST_DOMAIN=${_uav_example_domain};UAV_BIN=${CMAKE_BINARY_DIR}/bin"
  LABELS integration TIMEOUT 600)
