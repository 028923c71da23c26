# Controller: the cascaded follow controller and mixer (DDS-free library), its unit test, and
# the service executable that wires it to the topics.
uav_add_service(controller SOURCES src/follow_controller.cpp LINK uav_core)
