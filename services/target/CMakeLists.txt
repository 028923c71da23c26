# The target role: a scripted walker (line, sine) and, later, the OMPL planner.
cmake_language(DEFER CALL include ${CMAKE_CURRENT_SOURCE_DIR}/planner.cmake)
add_library(target_lib STATIC src/scripted.cpp)
target_include_directories(target_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(target_lib PRIVATE ${UAV_WARNINGS})
target_link_libraries(target_lib PUBLIC uav_common)

add_library(target_serve STATIC src/serve.cpp)
target_compile_options(target_serve PRIVATE ${UAV_WARNINGS})
target_link_libraries(target_serve PUBLIC uav_common)

add_executable(uav_target_scripted src/scripted_main.cpp src/scripted_node.cpp)
target_compile_options(uav_target_scripted PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_target_scripted PRIVATE target_lib target_serve)

uav_add_unit_test(target_test ${PROJECT_SOURCE_DIR}/tests/unit/target_test.cpp target_lib)
