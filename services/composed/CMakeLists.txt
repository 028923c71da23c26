# uav_composed: every service of a run in one process (run.sh --composed), from the same service
# libraries as the separate executables.
add_executable(uav_composed src/main.cpp)
target_compile_options(uav_composed PRIVATE ${UAV_WARNINGS})
# The service libraries are declared by the other service folders; link them once all exist.
cmake_language(DEFER DIRECTORY ${PROJECT_SOURCE_DIR} CALL uav_link_composed)
function(uav_link_composed)
  get_property(libs GLOBAL PROPERTY UAV_SERVICE_LIBRARIES)
  target_link_libraries(uav_composed PRIVATE ${libs})
endfunction()
