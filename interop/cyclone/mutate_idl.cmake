# cmake -DIN=uav_msgs.idl -DOUT=mutated.idl -P mutate_idl.cmake
# Writes a copy of IN whose struct TargetState has one more field, `double extra_m;`, right after
# `double path_length_m;`: a type that differs from the real one in layout but not in name, which
# only the type hashes of sim/hello can tell apart.
file(READ "${IN}" text)
string(REGEX MATCH "struct[ \t\r\n]+TargetState[ \t\r\n]*{[^}]*}" target_state "${text}")
if(NOT target_state)
  message(FATAL_ERROR "${IN}: no struct TargetState")
endif()
string(FIND "${target_state}" "double path_length_m;" at)
if(at EQUAL -1)
  message(FATAL_ERROR
          "${IN}: struct TargetState has no 'double path_length_m;' to add extra_m after")
endif()
string(REGEX REPLACE "(double path_length_m;[^\n]*)"
       "\\1\n  double extra_m;              // [m] the mismatch test's extra field"
       mutated_state "${target_state}")
string(REPLACE "${target_state}" "${mutated_state}" mutated "${text}")
get_filename_component(out_dir "${OUT}" DIRECTORY)
file(MAKE_DIRECTORY "${out_dir}")
file(WRITE "${OUT}" "${mutated}")
