# Tracker: the constant-velocity Kalman filter from detections to target/track (DDS-free
# library), its unit test, and the service.
uav_add_service(tracker SOURCES src/tracker.cpp src/step.cpp LINK uav_core)

# The role, declared once for the registry of roles (uav/roles.hpp).
uav_add_role(tracker src/role.cpp)
