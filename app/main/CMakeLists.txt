add_executable(fiberdem main.cpp)
target_link_libraries(fiberdem PRIVATE fiberdem_app fiberdem_sweep fiberdem_verification CLI11::CLI11
                      fiberdem_warnings)
if(TARGET fiberdem_bench_lib)
  target_link_libraries(fiberdem PRIVATE fiberdem_bench_lib)
  target_compile_definitions(fiberdem PRIVATE FIBERDEM_HAVE_BENCH=1)
endif()
