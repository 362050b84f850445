# The PETSc back-end's tests, in their own binary (PETSc adds a few tenths of a second to every
# start of a binary that links it; the core binary stays without it).
add_executable(fiberdem_petsc_tests test_petsc_ksp.cpp test_petsc_methods.cpp)
target_link_libraries(fiberdem_petsc_tests PRIVATE fiberdem_petsc fiberdem_app GTest::gtest_main
                      fiberdem_warnings)
gtest_discover_tests(fiberdem_petsc_tests DISCOVERY_TIMEOUT 60 TEST_PREFIX petsc.)

# Through the executable: petsc runs, mpirun with one rank, failure paths.
add_test(NAME petsc_runs
         COMMAND ${FIBERDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/petsc_runs.py
                 $<TARGET_FILE:fiberdem> ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/petsc-runs)
set_tests_properties(petsc_runs PROPERTIES TIMEOUT 300)

# One bed over two ranks against one rank; only rank 0 writes; collective failures.
add_test(NAME distributed_runs
         COMMAND ${FIBERDEM_SYSTEM_PYTHON} ${CMAKE_CURRENT_SOURCE_DIR}/distributed_runs.py
                 $<TARGET_FILE:fiberdem> ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/distributed-runs)
set_tests_properties(distributed_runs PROPERTIES TIMEOUT 600)
