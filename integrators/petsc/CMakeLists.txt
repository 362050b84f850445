#The PETSc back - end of integrator.linear_solver(petsc_ksp_solver.hpp).Linked into the
#executable only : the core test binary stays free of PETSc's 100-odd shared libraries.
add_library(fiberdem_petsc STATIC petsc_ksp_solver.cpp petsc_backend.cpp mpi_rank_group.cpp)
    target_link_libraries(fiberdem_petsc PUBLIC fiberdem_integrators
                              PkgConfig::PETSc MPI::MPI_C PRIVATE fmt::fmt fiberdem_warnings)
        target_include_directories(fiberdem_petsc PUBLIC ${PROJECT_SOURCE_DIR})
