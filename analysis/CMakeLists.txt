# Post-processing of recorded results (wave metrics, force chains): no dependency on the model.
file(GLOB analysis_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(fiberdem_analysis STATIC ${analysis_sources})
target_include_directories(fiberdem_analysis PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(fiberdem_analysis PUBLIC fmt::fmt nlohmann_json::nlohmann_json
                      PRIVATE fiberdem_warnings)
