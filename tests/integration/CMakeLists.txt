# Integration tests: real processes over DDS started by deploy/run.sh, each on its own domain.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
# The first test's domain is one above this; a build tree beside another on the machine can take
# a range of its own (-DUAV_INTEGRATION_DOMAIN_BASE=N).
set(UAV_INTEGRATION_DOMAIN_BASE 10 CACHE STRING "DDS domain below the integration tests' domains")
set(UAV_INTEGRATION_DOMAIN ${UAV_INTEGRATION_DOMAIN_BASE})
function(uav_add_integration_test name script)
  math(EXPR domain "${UAV_INTEGRATION_DOMAIN} + 1")
  set(UAV_INTEGRATION_DOMAIN ${domain} PARENT_SCOPE)
  add_test(NAME ${name} COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/${script} ${ARGN})
  set_tests_properties(${name} PROPERTIES
    ENVIRONMENT "UAV_TEST_DOMAIN=${domain};UAV_BIN=${CMAKE_BINARY_DIR}/bin"
    LABELS integration
    TIMEOUT 600)
endfunction()

uav_add_integration_test(integration_scenario1 test_scenario1.py)
uav_add_integration_test(integration_lockstep test_lockstep.py)
uav_add_integration_test(integration_process test_process.py)
uav_add_integration_test(integration_figures test_figures.py)
uav_add_integration_test(integration_obstacles test_obstacles.py)
uav_add_integration_test(integration_viewer test_viewer.py)
include(security.cmake)
uav_add_integration_test(integration_faults test_faults.py)
uav_add_integration_test(integration_security test_security.py)
uav_add_integration_test(integration_install test_install.py)
uav_add_integration_test(integration_interop test_interop.py)
uav_add_integration_test(integration_modes test_modes.py)
uav_add_integration_test(integration_failures test_failures.py)
uav_add_integration_test(integration_loaded test_loaded.py)
uav_add_integration_test(integration_ground test_ground.py)
uav_add_integration_test(integration_report test_report.py)
uav_add_integration_test(integration_sweep test_sweep.py)
uav_add_integration_test(integration_foxglove test_foxglove.py)
uav_add_integration_test(integration_mcap test_mcap.py)
uav_add_integration_test(integration_estimator test_estimator.py)
uav_add_integration_test(integration_seeing test_seeing.py)
uav_add_integration_test(integration_team test_team.py)
uav_add_integration_test(integration_hosts test_hosts.py)
uav_add_integration_test(integration_floor test_floor.py)
uav_add_integration_test(integration_viewer_limits test_viewer_limits.py)
uav_add_integration_test(integration_launcher test_launcher.py)
uav_add_integration_test(integration_stress test_stress.py)
uav_add_integration_test(integration_world test_world.py)
# deploy/run.sh from a tree of its own: the run set, the programs only, the summary (a build, mostly
# ccache hits when ccache has the build tree's objects).
uav_add_integration_test(integration_first_run test_first_run.py)
# A realtime flight with timing-sensitive delivery, like the viewer's: alone on the machine.
set_tests_properties(integration_foxglove PROPERTIES RUN_SERIAL TRUE)

# The realtime runs (wall-clock paced, with timing assertions) run alone, so a parallel lockstep
# test cannot starve them of the machine's two cores.
set_tests_properties(integration_faults integration_viewer integration_security
                     integration_loaded integration_hosts integration_viewer_limits
                     integration_launcher integration_stress
                     PROPERTIES RUN_SERIAL TRUE)
