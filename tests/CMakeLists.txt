# Unit tests are registered next to their libraries (uav_add_unit_test); integration tests start
# the real executables over DDS, each on its own domain id.
add_subdirectory(integration)
add_subdirectory(fuzz)

# The docs' topic table is the services' declared ports (tools/topic-table reads every
# executable's --ports and the topic table), and the recorder records every topic.
find_package(Python3 REQUIRED COMPONENTS Interpreter)
add_test(NAME docs_topic_table
         COMMAND ${Python3_EXECUTABLE} ${PROJECT_SOURCE_DIR}/tools/topic-table
                 --bin ${CMAKE_BINARY_DIR}/bin --check ${PROJECT_SOURCE_DIR}/README.md
                 ${PROJECT_SOURCE_DIR}/docs/ARCHITECTURE.md)
set_tests_properties(docs_topic_table PROPERTIES LABELS unit)

# A role of the tests' tree alone, in a build configured with -DUAV_EXAMPLE_ROLE=ON.
if(UAV_EXAMPLE_ROLE)
  add_subdirectory(example_role)
endif()
