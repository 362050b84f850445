# `fiberdem bench`: end-to-end method comparisons, linked into the executable.
add_library(fiberdem_bench_lib STATIC quasi_static_cantilever.cpp contact_scaling.cpp colliding_bed.cpp
  bench_command.cpp)
target_link_libraries(fiberdem_bench_lib PUBLIC fiberdem_app PRIVATE fiberdem_warnings)

# Google Benchmark micro-benchmarks of the hot paths (bond forces, Jacobian fill).
add_executable(fiberdem_microbench microbench.cpp)
target_link_libraries(fiberdem_microbench PRIVATE fiberdem_bench_lib benchmark::benchmark fiberdem_warnings)

# Google Benchmark of ContactModel::add_forces (and a whole contact step) on random loose beds.
add_executable(fiberdem_contact_microbench contact_microbench.cpp)
target_link_libraries(fiberdem_contact_microbench PRIVATE fiberdem_bench_lib benchmark::benchmark fiberdem_warnings)

# colliding_bed's LAMMPS twin script (bench/lammps/README.md), run when `lmp` is on PATH.
target_compile_definitions(fiberdem_bench_lib
  PRIVATE FIBERDEM_LAMMPS_INPUT="${CMAKE_CURRENT_SOURCE_DIR}/lammps/colliding_bed.in")
