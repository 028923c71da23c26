# Fuzz targets: the scenario loader and the decoding of every IDL type.
#  - every build replays the corpus (tests/fuzz/corpus, including regressions) with a plain main;
#  - with -DUAV_FUZZ=ON and clang, real libFuzzer binaries run about 10 s each (ctest label fuzz).
file(GLOB UAV_SCENARIO_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/scenario/*)
file(GLOB UAV_IDL_CORPUS ${CMAKE_CURRENT_SOURCE_DIR}/corpus/idl/*)
foreach(target scenario idl)
  if(target STREQUAL scenario)
    set(corpus ${UAV_SCENARIO_CORPUS})
    set(lib uav_core)
  else()
    set(corpus ${UAV_IDL_CORPUS})
    set(lib uav_dds)
  endif()
  if(UAV_FUZZ)
    add_executable(fuzz_${target} fuzz_${target}.cpp)
    target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer,address,undefined)
    target_link_libraries(fuzz_${target} PRIVATE ${lib})
    add_test(NAME fuzz_${target}
             COMMAND fuzz_${target} -max_total_time=10 -timeout=5 -rss_limit_mb=2048
                     -artifact_prefix=${CMAKE_BINARY_DIR}/fuzz-${target}-
                     ${CMAKE_BINARY_DIR}/fuzz-corpus-${target} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${target})
    file(MAKE_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz-corpus-${target})
    set_tests_properties(fuzz_${target} PROPERTIES LABELS fuzz TIMEOUT 120)
  else()
    add_executable(replay_${target} fuzz_${target}.cpp replay_main.cpp)
    target_compile_options(replay_${target} PRIVATE ${UAV_WARNINGS})
    target_link_libraries(replay_${target} PRIVATE ${lib})
    if(corpus)
      add_test(NAME fuzz_regressions_${target} COMMAND replay_${target} ${corpus})
      set_tests_properties(fuzz_regressions_${target} PROPERTIES LABELS unit)
    endif()
  endif()
endforeach()
