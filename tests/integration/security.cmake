# The DDS Security probe: an outsider (no identity, or a test identity) that listens to or tries
# to command the vehicle, started by test_security.py.
add_executable(uav_security_probe ${CMAKE_CURRENT_LIST_DIR}/security_probe.cpp)
target_compile_options(uav_security_probe PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_security_probe PRIVATE uav_dds)
