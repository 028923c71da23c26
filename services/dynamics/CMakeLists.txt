# dynamics_lib: the quadrotor's rigid body integrated by Simbody. Simbody stays a PRIVATE
# dependency: the public header hides it behind a pimpl.
find_package(Simbody REQUIRED)

add_library(dynamics_lib STATIC src/rigid_body.cpp)
target_include_directories(dynamics_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(dynamics_lib PRIVATE ${UAV_WARNINGS})
target_link_libraries(dynamics_lib PUBLIC uav_common PRIVATE SimTKsimbody SimTKmath SimTKcommon)

# Simbody's headers give its State classes extra bookkeeping members unless NDEBUG is defined, so
# code including them must agree with the installed library on NDEBUG, or the two disagree on the
# layout and the first realize() crashes. Distribution packages are built without NDEBUG
# (imported configuration NONE) while our Release build defines it; a Simbody built as Release
# defines it. Match the library in the one translation unit that includes Simbody.
get_target_property(_simbody_configs SimTKcommon IMPORTED_CONFIGURATIONS)
if(_simbody_configs MATCHES "RELEASE|RELWITHDEBINFO|MINSIZEREL")
  target_compile_options(dynamics_lib PRIVATE -DNDEBUG)
else()
  target_compile_options(dynamics_lib PRIVATE -UNDEBUG)
endif()

uav_add_unit_test(dynamics_test ${PROJECT_SOURCE_DIR}/tests/unit/dynamics_test.cpp dynamics_lib)

# The DDS node (lockstep master, publishes the vehicle state) is written separately: the
# executable is built only once its sources exist, so the library and its test build either way.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/main.cpp AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/src/node.cpp)
  add_executable(uav_dynamics src/main.cpp src/node.cpp)
  target_compile_options(uav_dynamics PRIVATE ${UAV_WARNINGS})
  target_link_libraries(uav_dynamics PRIVATE dynamics_lib)
endif()
