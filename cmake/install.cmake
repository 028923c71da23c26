# Install rules: a relocatable tree, as a Debian package lays it out.
#   PREFIX/bin/                the executables a user runs, and deploy/run.sh as uav_run
#   PREFIX/share/uav-follow/   the data of cmake/data.cmake (QoS profiles, the viewer's page,
#                              scenarios, the launcher and the plotting tools, the DDS
#                              Security key script)
# An executable finds its data at <its directory>/../share/uav-follow/, so bin/ and
# share/uav-follow/ stay fixed relative to each other (not GNUInstallDirs' variables) and the
# tree works wherever it is moved: nothing installed names the prefix or the source tree.
# The project's libraries are static; nothing but the executables goes into bin/.

set(UAV_INSTALL_BINDIR bin)
set(UAV_INSTALL_DATADIR ${UAV_DATA_SUBDIR})

# The executables a user runs: every service executable (uav_service_executable) and these.
# Optional ones (the Cyclone DDS interoperability pair) are installed when the build has them;
# the list is evaluated at the end of the top-level directory, once every subdirectory has
# declared its targets.
set(UAV_USER_EXECUTABLES uav_viewer uav_scenario uav_mcap_info uav_metrics uav_composed uav_floor)
set(UAV_OPTIONAL_EXECUTABLES uav_cyclone_target uav_cyclone_observer)

function(uav_install_executables)
  get_property(services GLOBAL PROPERTY UAV_SERVICE_EXECUTABLES)
  list(PREPEND UAV_USER_EXECUTABLES ${services})
  foreach(exe IN LISTS UAV_USER_EXECUTABLES)
    if(NOT TARGET ${exe})
      message(FATAL_ERROR "install.cmake: no executable target ${exe}")
    endif()
  endforeach()
  foreach(exe IN LISTS UAV_USER_EXECUTABLES UAV_OPTIONAL_EXECUTABLES)
    if(TARGET ${exe})
      # Building one executable also lays out the data it reads from share/uav-follow.
      add_dependencies(${exe} uav_data)
      install(TARGETS ${exe} RUNTIME DESTINATION ${UAV_INSTALL_BINDIR})
    endif()
  endforeach()
endfunction()
cmake_language(DEFER CALL uav_install_executables)

# deploy/run.sh, as uav_run: it finds the launcher (share/uav-follow/tools/launch), which finds
# the binaries and the data, next to itself.
install(PROGRAMS ${PROJECT_SOURCE_DIR}/deploy/run.sh DESTINATION ${UAV_INSTALL_BINDIR}
        RENAME uav_run)

# The data, from the list the build tree is made of (cmake/data.cmake).
list(LENGTH UAV_DATA_FILES _uav_n)
math(EXPR _uav_last "${_uav_n} - 1")
foreach(i RANGE 0 ${_uav_last} 3)
  math(EXPR j "${i} + 1")
  math(EXPR k "${i} + 2")
  list(GET UAV_DATA_FILES ${i} _uav_src)
  list(GET UAV_DATA_FILES ${j} _uav_dir)
  list(GET UAV_DATA_FILES ${k} _uav_kind)
  install(${_uav_kind} ${PROJECT_SOURCE_DIR}/${_uav_src}
          DESTINATION ${UAV_INSTALL_DATADIR}/${_uav_dir})
endforeach()
