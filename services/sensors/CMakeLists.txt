# Sensors: the eight proximity beams over the OctoMap world and the navigation sensors (DDS-free
# library), their unit tests, and the service executable that publishes the map and the beams.
uav_add_service(sensors SOURCES src/proximity.cpp src/navigation.cpp src/step.cpp LINK uav_map)
# The navigation sensors (IMU, position fix, altimeter): their own statistical test.
uav_add_unit_test(navigation_test ${PROJECT_SOURCE_DIR}/tests/unit/navigation_test.cpp sensors_lib)

# The role, declared once for the registry of roles (uav/roles.hpp).
uav_add_role(sensors src/role.cpp)
