# Controller: the cascaded follow controller and mixer (DDS-free library), its unit test, and
# the service executable that wires it to the topics.
uav_add_service(controller SOURCES src/follow_controller.cpp src/step.cpp LINK uav_core)

# The controller flying the rigid body, without DDS: recovery from a tumble, landing to idle.
uav_add_unit_test(closed_loop_test ${PROJECT_SOURCE_DIR}/tests/unit/closed_loop_test.cpp
                  controller_lib dynamics_lib)

# The role, declared once for the registry of roles (uav/roles.hpp).
uav_add_role(controller src/role.cpp)
