# Fuzz targets of the readers of untrusted files (README, Hostile input and sanitizers). Each
# fuzz_<name>.cpp defines LLVMFuzzerTestOneInput; corpus/<name>/ is its committed seed corpus.
#  - Always: fuzz_replay_<name>, the target with replay_main.cpp (any compiler), and a CTest test
#    fuzz_replay_<name> that feeds it every file of its corpus.
#  - FIBERDEM_FUZZ=ON (clang): fuzz_<name>, a libFuzzer binary (the top-level CMakeLists.txt
#    instruments the libraries for coverage and ASan+UBSan).
set(fiberdem_fuzz_targets case_parser packing_reader waves_csv checkpoint_reader)

foreach(name IN LISTS fiberdem_fuzz_targets)
  add_executable(fuzz_replay_${name} fuzz_${name}.cpp replay_main.cpp)
  target_link_libraries(fuzz_replay_${name} PRIVATE fiberdem_app fiberdem_analysis
                        fiberdem_warnings)
  add_test(NAME fuzz_replay_${name}
           COMMAND fuzz_replay_${name} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${name})
  set_tests_properties(fuzz_replay_${name} PROPERTIES TIMEOUT 300 ENVIRONMENT
                       "UBSAN_OPTIONS=halt_on_error=1:print_stacktrace=1")
  if(FIBERDEM_FUZZ)
    add_executable(fuzz_${name} fuzz_${name}.cpp)
    target_link_libraries(fuzz_${name} PRIVATE fiberdem_app fiberdem_analysis fiberdem_warnings)
    target_link_options(fuzz_${name} PRIVATE -fsanitize=fuzzer)
  endif()
endforeach()
