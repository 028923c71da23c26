# The data of the project in the build tree, laid out as in an install:
#   <build>/share/uav-follow/{qos/profiles.xml, web/index.html, scenarios/*.yaml,
#                             tools/{launch,launch_policy.py,plot,report,compare,sweep,worlds,soak,
#                                    runplot.py,hosts.sh},
#                             security/make-keys.sh}
# next to <build>/bin, so an executable finds its data at <its directory>/../share/uav-follow/
# in both. The files are copied at build time (target uav_data, part of every build): an edited
# source file is copied again by the next build.
set(UAV_DATA_SUBDIR share/uav-follow)
set(UAV_DATA_BUILD_DIR ${CMAKE_BINARY_DIR}/${UAV_DATA_SUBDIR})

# A new or removed scenario re-runs the configure step.
file(GLOB UAV_SCENARIO_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/deploy/scenarios/*.yaml)

# Triplets of (source file, directory under share/uav-follow, FILES or PROGRAMS); install.cmake
# installs the same list. PROGRAMS are executable scripts.
set(UAV_DATA_FILES
  deploy/qos/profiles.xml qos FILES
  services/viewer/web/index.html web FILES
  tools/plot tools PROGRAMS
  tools/report tools PROGRAMS
  tools/sweep tools PROGRAMS
  tools/worlds tools PROGRAMS
  tools/compare tools PROGRAMS
  tools/runplot.py tools FILES
  tools/launch tools PROGRAMS
  tools/launch_policy.py tools FILES
  tools/bench tools PROGRAMS
  tools/soak tools PROGRAMS
  tools/check-bench tools PROGRAMS
  deploy/hosts.sh tools PROGRAMS
  deploy/security/make-keys.sh security PROGRAMS)
foreach(scenario IN LISTS UAV_SCENARIO_FILES)
  file(RELATIVE_PATH scenario ${PROJECT_SOURCE_DIR} ${scenario})
  list(APPEND UAV_DATA_FILES ${scenario} scenarios FILES)
endforeach()
# A scenario removed from the source tree leaves the build tree too.
file(GLOB _uav_built_scenarios ${UAV_DATA_BUILD_DIR}/scenarios/*.yaml)
foreach(built IN LISTS _uav_built_scenarios)
  get_filename_component(_uav_name ${built} NAME)
  if(NOT EXISTS ${PROJECT_SOURCE_DIR}/deploy/scenarios/${_uav_name})
    file(REMOVE ${built})
  endif()
endforeach()

set(_uav_data_outputs)
list(LENGTH UAV_DATA_FILES _uav_n)
math(EXPR _uav_last "${_uav_n} - 1")
foreach(i RANGE 0 ${_uav_last} 3)
  math(EXPR j "${i} + 1")
  list(GET UAV_DATA_FILES ${i} _uav_src)
  list(GET UAV_DATA_FILES ${j} _uav_dir)
  get_filename_component(_uav_name ${_uav_src} NAME)
  set(_uav_out ${UAV_DATA_BUILD_DIR}/${_uav_dir}/${_uav_name})
  # copy keeps the file's permissions (the tools and make-keys.sh stay executable).
  add_custom_command(OUTPUT ${_uav_out}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${UAV_DATA_BUILD_DIR}/${_uav_dir}
    COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/${_uav_src} ${_uav_out}
    DEPENDS ${PROJECT_SOURCE_DIR}/${_uav_src}
    COMMENT "Copying ${_uav_src} to ${UAV_DATA_SUBDIR}/${_uav_dir}/"
    VERBATIM)
  list(APPEND _uav_data_outputs ${_uav_out})
endforeach()
add_custom_target(uav_data ALL DEPENDS ${_uav_data_outputs})
