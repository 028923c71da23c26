# libuav_mcap: MCAP writer and reader (standard library and libzstd, for the chunks), used by the
# recorder and tools.
find_package(PkgConfig REQUIRED)
pkg_check_modules(UAV_ZSTD REQUIRED IMPORTED_TARGET libzstd)
add_library(uav_mcap STATIC src/mcap.cpp)
target_include_directories(uav_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(uav_mcap PRIVATE ${UAV_WARNINGS})
target_link_libraries(uav_mcap PRIVATE PkgConfig::UAV_ZSTD)

# The test decodes chunks with libzstd itself, to check the layout without our reader.
uav_add_unit_test(mcap_test ${PROJECT_SOURCE_DIR}/tests/unit/mcap_test.cpp uav_mcap
                  PkgConfig::UAV_ZSTD)
