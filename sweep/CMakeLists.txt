# Sweeps over case keys: expansion, the child processes of each point, the aggregate table.
file(GLOB sweep_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(fiberdem_sweep STATIC ${sweep_sources})
target_link_libraries(fiberdem_sweep PUBLIC fiberdem_app PRIVATE fiberdem_warnings)
