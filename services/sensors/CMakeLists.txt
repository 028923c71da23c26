# Sensors: the eight proximity beams over the OctoMap world (DDS-free library), its unit test,
# and the service executable that publishes the map and the beams.
uav_add_service(sensors SOURCES src/proximity.cpp LINK uav_world)
