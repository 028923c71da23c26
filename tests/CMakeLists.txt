# Unit tests are registered next to their libraries (uav_add_unit_test); integration tests start
# the real executables over DDS, each on its own domain id.
add_subdirectory(integration)
add_subdirectory(fuzz)
