# Avoidance: the repulsive + vortex field and its heuristics (DDS-free library), its unit test,
# and the service executable that wires it to the topics.
uav_add_service(avoidance SOURCES src/vortex_field.cpp src/step.cpp LINK uav_core)

# The role, declared once for the registry of roles (uav/roles.hpp).
uav_add_role(avoidance src/role.cpp)
