cmake_minimum_required(VERSION 3.16)
project(uav_follow VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER "${CCACHE_PROGRAM}")
endif()

# -DUAV_TESTS=OFF: a build of the programs alone (deploy/run.sh's), configured without the tests'
# packages (GoogleTest, Cyclone DDS): no unit, integration, interoperability or fuzz test.
option(UAV_TESTS "Build and register the tests (needs GoogleTest and Cyclone DDS)" ON)

option(UAV_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
if(UAV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

find_package(fastcdr REQUIRED)
find_package(fastrtps REQUIRED)
find_package(Eigen3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(Simbody REQUIRED)
if(UAV_TESTS)
  find_package(GTest REQUIRED)
endif()
find_program(FASTDDSGEN fastddsgen REQUIRED)

# Warnings for our own code only (generated code is built without them).
set(UAV_WARNINGS -Wall -Wextra -Wpedantic)

# uav_add_unit_test(NAME SOURCE LIBS...): one GoogleTest executable, its tests registered in ctest
# (nothing without UAV_TESTS: what sets more on a test target is inside if(UAV_TESTS) too).
if(UAV_TESTS)
  include(GoogleTest)
endif()
function(uav_add_unit_test name source)
  if(NOT UAV_TESTS)
    return()
  endif()
  add_executable(${name} ${source})
  target_compile_options(${name} PRIVATE ${UAV_WARNINGS})
  target_link_libraries(${name} PRIVATE ${ARGN} GTest::gtest GTest::gtest_main)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
endfunction()

# uav_service_executable(EXE NAMESPACE FACTORY LIB): the executable EXE whose main() runs the
# service that NAMESPACE::FACTORY() makes, from the service library LIB (the class, in
# src/node.cpp). The composed process (services/composed) links the same libraries.
function(uav_service_executable exe ns factory lib)
  set(EXE ${exe})
  set(NS ${ns})
  set(FN ${factory})
  configure_file(${PROJECT_SOURCE_DIR}/common/dds/service_main.cpp.in
                 ${CMAKE_CURRENT_BINARY_DIR}/${exe}_main.cpp @ONLY)
  add_executable(${exe} ${CMAKE_CURRENT_BINARY_DIR}/${exe}_main.cpp)
  target_link_libraries(${exe} PRIVATE ${lib})
  set_property(GLOBAL APPEND PROPERTY UAV_SERVICE_LIBRARIES ${lib})
  set_property(GLOBAL APPEND PROPERTY UAV_SERVICE_FACTORIES "${ns}::${factory}")
  set_property(GLOBAL APPEND PROPERTY UAV_SERVICE_EXECUTABLES ${exe})
endfunction()

# uav_add_service(NAME SOURCES... LINK DEPS...): a service's DDS-free library NAME_lib from
# SOURCES (include/ public) linking DEPS (uav_core, uav_map: never DDS), its unit test
# tests/unit/NAME_test.cpp, the service library NAME_service from src/node.cpp (the service
# class and its factory), which alone links the DDS library, and the executable uav_NAME.
function(uav_add_service name)
  cmake_parse_arguments(ARG "" "" "SOURCES;LINK" ${ARGN})
  add_library(${name}_lib STATIC ${ARG_SOURCES})
  target_include_directories(${name}_lib PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
  target_compile_options(${name}_lib PRIVATE ${UAV_WARNINGS})
  target_link_libraries(${name}_lib PUBLIC ${ARG_LINK})
  uav_add_unit_test(${name}_test ${PROJECT_SOURCE_DIR}/tests/unit/${name}_test.cpp ${name}_lib)
  add_library(${name}_service STATIC src/node.cpp)
  target_compile_options(${name}_service PRIVATE ${UAV_WARNINGS})
  target_link_libraries(${name}_service PUBLIC ${name}_lib uav_dds)
  uav_service_executable(uav_${name} uav::${name} factory ${name}_service)
endfunction()

enable_testing()
include(cmake/roles.cmake)
add_subdirectory(idl)
add_subdirectory(common)
add_subdirectory(services)
add_subdirectory(tools)

if(UAV_TESTS)
  add_subdirectory(interop/cyclone)
  add_subdirectory(tests)
elseif(UAV_FUZZ OR UAV_EXAMPLE_ROLE)
  message(FATAL_ERROR "UAV_FUZZ and UAV_EXAMPLE_ROLE are tests: they need UAV_TESTS=ON")
endif()

# The build tree mirrors the install layout (bin/, share/uav-follow/); then the install rules.
include(cmake/data.cmake)
include(cmake/install.cmake)
