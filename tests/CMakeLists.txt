# One gtest binary for the core (no PETSc here: it adds 0.4 s to every start).
file(GLOB test_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/test_*.cpp)
add_executable(fiberdem_tests ${test_sources})
target_link_libraries(fiberdem_tests PRIVATE fiberdem_verification fiberdem_sweep fiberdem_app fiberdem_analysis
                      GTest::gtest_main fiberdem_warnings)
target_compile_definitions(fiberdem_tests PRIVATE FIBERDEM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
include(GoogleTest)
gtest_discover_tests(fiberdem_tests DISCOVERY_TIMEOUT 60)

# The quick verification subset and a smoke run of every shipped case, through the executable.
add_test(NAME verify_quick COMMAND fiberdem verify --quick --report-dir
         ${CMAKE_BINARY_DIR}/verification-quick)
# Two benchmark threads (OMP_NUM_THREADS), and CTest counts both against -j.
set_tests_properties(verify_quick PROPERTIES TIMEOUT 900 PROCESSORS 2 ENVIRONMENT OMP_NUM_THREADS=2)

find_program(FIBERDEM_SYSTEM_PYTHON NAMES python3 PATHS /usr/bin NO_DEFAULT_PATH)
add_test(NAME smoke_cases
         COMMAND ${FIBERDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/smoke_cases.py
                 $<TARGET_FILE:fiberdem> ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/smoke)
set_tests_properties(smoke_cases PROPERTIES TIMEOUT 900)

# Checkpoints, restarts and failure paths through the executable (diskfull needs a tmpfs: it is
# skipped where mounting one is not allowed).
foreach(part interrupt kill failures sweep dryrun diskfull)
  add_test(NAME restart_${part}
           COMMAND ${FIBERDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/restart_cases.py
                   $<TARGET_FILE:fiberdem> ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/restart-tests ${part})
  set_tests_properties(restart_${part} PROPERTIES TIMEOUT 600 SKIP_RETURN_CODE 77)
endforeach()

# Sweeps through the executable: resume and failures, two launcher ranks, a tiny impact sweep,
# the method comparison's references.
foreach(part resume ranks impact compare)
  add_test(NAME sweep_${part}
           COMMAND ${FIBERDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/sweep_cases.py
                   $<TARGET_FILE:fiberdem> ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/sweep-tests ${part})
  set_tests_properties(sweep_${part} PROPERTIES TIMEOUT 600)
endforeach()

# Fuzz targets and the replay of their committed corpora (tests/fuzz/CMakeLists.txt).
add_subdirectory(fuzz)

# The PETSc back-end's tests (their own binary: see tests/petsc/CMakeLists.txt).
if(TARGET fiberdem_petsc)
  add_subdirectory(petsc)
endif()
