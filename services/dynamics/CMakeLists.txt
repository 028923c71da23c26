# dynamics_lib: the quadrotor's rigid body integrated by Simbody. Simbody stays a PRIVATE
# dependency: the public header hides it behind a pimpl.
find_package(Simbody REQUIRED)

# uav_map: obstacle contacts are crashes, told from the same map as the recorder's clearance.
uav_add_service(dynamics SOURCES src/rigid_body.cpp src/wind.cpp src/parallel.cpp src/step.cpp
                LINK uav_map)
target_link_libraries(dynamics_lib PRIVATE SimTKsimbody SimTKmath SimTKcommon)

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

# Dryden wind (a world input the dynamics draws): its own statistical test.
uav_add_unit_test(wind_test ${PROJECT_SOURCE_DIR}/tests/unit/wind_test.cpp dynamics_lib)

# The plant against RotorPy's own equations: a fixture of reference wrenches and one-step state
# changes computed once from RotorPy's Multirotor (tests/unit/data/rotorpy_reference.json).
find_package(nlohmann_json 3 REQUIRED)
uav_add_unit_test(rotorpy_test ${PROJECT_SOURCE_DIR}/tests/unit/rotorpy_test.cpp dynamics_lib
                  nlohmann_json::nlohmann_json)

# The replay test reads its recorded flight from tests/unit/fixtures, the RotorPy test its fixture.
if(UAV_TESTS)
  target_compile_definitions(dynamics_test PRIVATE UAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  target_compile_definitions(rotorpy_test PRIVATE UAV_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
endif()

# The role, declared once for the registry of roles (uav/roles.hpp).
uav_add_role(dynamics src/role.cpp)
