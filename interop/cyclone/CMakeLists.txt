# Cyclone DDS (C) playing roles of the system, as a test that the IDL topics and the service
# protocol (sim/hello, readiness, sim/ack/ROLE) are vendor-neutral:
#   uav_cyclone_target           the scripted line target (byte-identical to uav_target_scripted)
#   uav_cyclone_observer         a passive observer: checks it received every vehicle/state tick
#   uav_cyclone_target_mismatch  the same target built from a mutated IDL (one extra field in
#                                TargetState): the run must refuse it by its type hash
# The C types come from Cyclone's idlc, the type hashes from idl/type_hashes.py, both at build time.
enable_language(C)
find_package(CycloneDDS REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)
find_program(UAV_IDLC idlc REQUIRED)
find_package(Threads REQUIRED)
find_package(PkgConfig REQUIRED)
pkg_check_modules(UAV_YAML REQUIRED IMPORTED_TARGET yaml-0.1)
if(CCACHE_PROGRAM)
  set(CMAKE_C_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

set(UAV_IDL ${PROJECT_SOURCE_DIR}/idl/uav_msgs.idl)
set(UAV_TYPE_HASHES_PY ${PROJECT_SOURCE_DIR}/idl/type_hashes.py)

# uav_cyclone_types(NAME IDL): a static library NAME with idlc's C types of IDL and its
# type_hashes.h, both generated into ${CMAKE_CURRENT_BINARY_DIR}/NAME.
function(uav_cyclone_types name idl)
  set(dir ${CMAKE_CURRENT_BINARY_DIR}/${name})
  add_custom_command(
    OUTPUT ${dir}/uav_msgs.c ${dir}/uav_msgs.h
    COMMAND ${CMAKE_COMMAND} -E make_directory ${dir}
    # -x final: every struct of the IDL is @final already; the flag only makes the intent explicit.
    COMMAND ${UAV_IDLC} -x final -o ${dir} ${idl}
    DEPENDS ${idl} ${UAV_IDLC}
    COMMENT "idlc (Cyclone DDS C types) ${name}"
    VERBATIM)
  add_custom_command(
    OUTPUT ${dir}/type_hashes.h ${dir}/type_hashes.hpp
    COMMAND ${CMAKE_COMMAND} -E make_directory ${dir}
    COMMAND ${Python3_EXECUTABLE} ${UAV_TYPE_HASHES_PY} ${idl} ${dir}/type_hashes.hpp
            ${dir}/type_hashes.h
    DEPENDS ${idl} ${UAV_TYPE_HASHES_PY}
    COMMENT "type hashes ${name}"
    VERBATIM)
  add_library(${name} STATIC ${dir}/uav_msgs.c ${dir}/type_hashes.h)
  target_include_directories(${name} PUBLIC ${dir})
  target_link_libraries(${name} PUBLIC CycloneDDS::ddsc)
endfunction()

# The mutated IDL: TargetState gains `double extra_m;` after path_length_m. Made at build time
# (and again whenever the real IDL changes), so it always differs from the real one by exactly
# that field.
set(UAV_MUTATED_IDL ${CMAKE_CURRENT_BINARY_DIR}/mismatch_idl/uav_msgs.idl)
add_custom_command(
  OUTPUT ${UAV_MUTATED_IDL}
  COMMAND ${CMAKE_COMMAND} -DIN=${UAV_IDL} -DOUT=${UAV_MUTATED_IDL}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/mutate_idl.cmake
  DEPENDS ${UAV_IDL} ${CMAKE_CURRENT_SOURCE_DIR}/mutate_idl.cmake
  COMMENT "mutated copy of uav_msgs.idl (TargetState + extra_m)"
  VERBATIM)

uav_cyclone_types(uav_cyclone_msgs ${UAV_IDL})
uav_cyclone_types(uav_cyclone_msgs_mismatch ${UAV_MUTATED_IDL})

set(UAV_C_WARNINGS -Wall -Wextra -Wpedantic)
set(UAV_CYCLONE_COMMON src/common.c src/protocol.c)

# uav_cyclone_executable(NAME TYPES SOURCES...)
function(uav_cyclone_executable name types)
  add_executable(${name} ${ARGN} ${UAV_CYCLONE_COMMON})
  set_target_properties(${name} PROPERTIES C_STANDARD 11 C_STANDARD_REQUIRED ON C_EXTENSIONS OFF)
  target_compile_options(${name} PRIVATE ${UAV_C_WARNINGS})
  # POSIX: sigaction, clock_gettime, stat.
  target_compile_definitions(${name} PRIVATE _POSIX_C_SOURCE=200809L)
  target_include_directories(${name} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
  target_link_libraries(${name} PRIVATE ${types} PkgConfig::UAV_YAML Threads::Threads m)
endfunction()

set(UAV_CYCLONE_TARGET src/target_main.c src/line_target.c src/scenario.c)
uav_cyclone_executable(uav_cyclone_target uav_cyclone_msgs ${UAV_CYCLONE_TARGET})
uav_cyclone_executable(uav_cyclone_target_mismatch uav_cyclone_msgs_mismatch ${UAV_CYCLONE_TARGET})
uav_cyclone_executable(uav_cyclone_observer uav_cyclone_msgs src/observer_main.c)
