add_executable(fiberdem main.cpp)
target_link_libraries(fiberdem PRIVATE fiberdem_app fiberdem_sweep fiberdem_verification CLI11::CLI11
                      fiberdem_warnings)
if(TARGET fiberdem_petsc)
  target_link_libraries(fiberdem PRIVATE fiberdem_petsc)
  target_compile_definitions(fiberdem PRIVATE FIBERDEM_HAVE_PETSC=1)
endif()
if(TARGET fiberdem_bench_lib)
  target_link_libraries(fiberdem PRIVATE fiberdem_bench_lib)
  target_compile_definitions(fiberdem PRIVATE FIBERDEM_HAVE_BENCH=1)
endif()

# The plot scripts live beside the executable (app/analysis_script.hpp): copied into
# <build>/share/fiberdem/ at every build, installed into <prefix>/share/fiberdem/.
set(fiberdem_scripts analysis/plot_impact.py analysis/plot_sweep.py analysis/compare_methods.py
    analysis/sensitivity.py verification/plot_report.py)
set(fiberdem_script_copies)
foreach(script ${fiberdem_scripts})
  set(copy ${CMAKE_BINARY_DIR}/share/fiberdem/${script})
  add_custom_command(OUTPUT ${copy}
                     COMMAND ${CMAKE_COMMAND} -E copy ${PROJECT_SOURCE_DIR}/${script} ${copy}
                     DEPENDS ${PROJECT_SOURCE_DIR}/${script})
  list(APPEND fiberdem_script_copies ${copy})
  get_filename_component(folder ${script} DIRECTORY)
  install(FILES ${PROJECT_SOURCE_DIR}/${script} DESTINATION share/fiberdem/${folder})
endforeach()
add_custom_target(fiberdem_scripts ALL DEPENDS ${fiberdem_script_copies})
add_dependencies(fiberdem fiberdem_scripts)
install(TARGETS fiberdem RUNTIME DESTINATION bin)
