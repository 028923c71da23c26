# Detector: the camera-like sensor of the person (DDS-free library over the OctoMap world and the
# walkers), its unit test, and the service that publishes sensors/detections.
uav_add_service(detector SOURCES src/camera.cpp src/step.cpp LINK uav_map)

# The role, declared once for the registry of roles (uav/roles.hpp).
uav_add_role(detector src/role.cpp)
