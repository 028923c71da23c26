# Tracker: the constant-velocity Kalman filter from detections to target/track (DDS-free
# library), its unit test, and the service.
uav_add_service(tracker SOURCES src/tracker.cpp LINK uav_core)
