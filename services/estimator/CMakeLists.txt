# Estimator: the error-state EKF (DDS-free library), its unit test, and the service executable
# that fuses sensors/imu, sensors/position and sensors/altimeter into vehicle/estimate; and the
# pass-through of the truth that stands in for it (the swap test).
uav_add_service(estimator SOURCES src/ekf.cpp src/step.cpp LINK uav_core)
uav_service_executable(uav_estimator_truth uav::estimator truth_factory estimator_service)

# The role, declared once for the registry of roles (uav/roles.hpp).
uav_add_role(estimator src/role.cpp)
