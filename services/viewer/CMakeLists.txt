# The live view: the scene as JSON and the loopback HTTP + WebSocket server (viewer_lib, testable
# without DDS), the Foxglove WebSocket server and the 3D scene it publishes (in viewer_lib too),
# the DDS service that feeds them (uav_viewer) and the page it serves (web/index.html, read at
# start-up from share/uav-follow/web next to the executable's bin directory).
find_package(websocketpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(Threads REQUIRED)

# Foxglove's JSON schemas of foxglove.SceneUpdate and foxglove.FrameTransform (schemas/, as
# Foxglove publishes them, MIT licence), compiled in: the executable needs no data file for them.
set(_viewer_gen ${CMAKE_CURRENT_BINARY_DIR}/generated)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/schemas/SceneUpdate.json UAV_SCENE_UPDATE_SCHEMA)
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/schemas/FrameTransform.json UAV_FRAME_TRANSFORM_SCHEMA)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/src/foxglove_schemas.hpp.in
               ${_viewer_gen}/foxglove_schemas.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS
             ${CMAKE_CURRENT_SOURCE_DIR}/schemas/SceneUpdate.json
             ${CMAKE_CURRENT_SOURCE_DIR}/schemas/FrameTransform.json)

add_library(viewer_lib STATIC src/viewer.cpp src/foxglove_server.cpp src/foxglove_scene.cpp
            src/foxglove_session.cpp src/client_limits.cpp)
target_include_directories(viewer_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_include_directories(viewer_lib PRIVATE ${_viewer_gen})
# Third-party headers as SYSTEM: their warnings are not ours to fix.
target_include_directories(viewer_lib SYSTEM PRIVATE ${WEBSOCKETPP_INCLUDE_DIR})
# Standalone Asio (libasio-dev) rather than Boost.Asio: header-only, no Boost.System to link.
target_compile_definitions(viewer_lib PRIVATE ASIO_STANDALONE)
target_compile_options(viewer_lib PRIVATE ${UAV_WARNINGS})
target_link_libraries(viewer_lib PRIVATE nlohmann_json::nlohmann_json PUBLIC Threads::Threads)

add_executable(uav_viewer src/node.cpp)
target_compile_options(uav_viewer PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_viewer PRIVATE viewer_lib uav_dds uav_map)

uav_add_unit_test(viewer_test ${PROJECT_SOURCE_DIR}/tests/unit/viewer_test.cpp viewer_lib
                  nlohmann_json::nlohmann_json)
uav_add_unit_test(foxglove_test ${PROJECT_SOURCE_DIR}/tests/unit/foxglove_test.cpp viewer_lib
                  nlohmann_json::nlohmann_json)
uav_add_unit_test(viewer_limits_test ${PROJECT_SOURCE_DIR}/tests/unit/viewer_limits_test.cpp
                  viewer_lib nlohmann_json::nlohmann_json)
