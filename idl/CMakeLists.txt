# One rule per .idl: fastddsgen regenerates the type support when the file or the tool changes.
set(UAV_IDL_FILES ${CMAKE_CURRENT_SOURCE_DIR}/uav_msgs.idl)
set(GEN_DIR ${CMAKE_CURRENT_BINARY_DIR}/generated/uav_msgs)
set(GEN_SOURCES)
foreach(idl ${UAV_IDL_FILES})
  get_filename_component(name ${idl} NAME_WE)
  set(outputs ${GEN_DIR}/${name}.cxx ${GEN_DIR}/${name}.h
              ${GEN_DIR}/${name}PubSubTypes.cxx ${GEN_DIR}/${name}PubSubTypes.h)
  add_custom_command(
    OUTPUT ${outputs}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_DIR}
    COMMAND ${FASTDDSGEN} -replace -d ${GEN_DIR} ${idl}
    DEPENDS ${idl} ${FASTDDSGEN}
    COMMENT "fastddsgen ${name}.idl"
    VERBATIM)
  list(APPEND GEN_SOURCES ${GEN_DIR}/${name}.cxx ${GEN_DIR}/${name}PubSubTypes.cxx)
endforeach()

# The type hashes of sim/hello's type check, for C++ (type_hashes.hpp) and C (type_hashes.h).
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_custom_command(
  OUTPUT ${GEN_DIR}/type_hashes.hpp ${GEN_DIR}/type_hashes.h
  COMMAND ${CMAKE_COMMAND} -E make_directory ${GEN_DIR}
  COMMAND ${Python3_EXECUTABLE} ${CMAKE_CURRENT_SOURCE_DIR}/type_hashes.py
          ${CMAKE_CURRENT_SOURCE_DIR}/uav_msgs.idl ${GEN_DIR}/type_hashes.hpp ${GEN_DIR}/type_hashes.h
  DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/uav_msgs.idl ${CMAKE_CURRENT_SOURCE_DIR}/type_hashes.py
  COMMENT "type hashes of uav_msgs.idl"
  VERBATIM)
add_custom_target(uav_type_hashes DEPENDS ${GEN_DIR}/type_hashes.hpp ${GEN_DIR}/type_hashes.h)

add_library(uav_msgs STATIC ${GEN_SOURCES})
add_dependencies(uav_msgs uav_type_hashes)
target_include_directories(uav_msgs PUBLIC ${CMAKE_CURRENT_BINARY_DIR}/generated)
target_link_libraries(uav_msgs PUBLIC fastrtps fastcdr)
set_target_properties(uav_msgs PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The IDL text itself, for the recorder's MCAP schemas (encoding omgidl).
file(READ ${CMAKE_CURRENT_SOURCE_DIR}/uav_msgs.idl UAV_IDL_TEXT)
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/idl_text.hpp.in ${GEN_DIR}/idl_text.hpp @ONLY)
set_property(DIRECTORY APPEND PROPERTY CMAKE_CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/uav_msgs.idl)
