# libuav_mcap: MCAP writer and reader (standard library only), used by the recorder and tools.
add_library(uav_mcap STATIC src/mcap.cpp)
target_include_directories(uav_mcap PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_compile_options(uav_mcap PRIVATE ${UAV_WARNINGS})

uav_add_unit_test(mcap_test ${PROJECT_SOURCE_DIR}/tests/unit/mcap_test.cpp uav_mcap)
