# Tracker: the constant-velocity Kalman filter from detections to target/track (DDS-free
# library), its unit test, and the service.
uav_add_service(tracker SOURCES src/tracker.cpp src/step.cpp LINK uav_core)
