# Case files, model assembly, the run loop and output writers (everything but main()).
file(GLOB app_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(fiberdem_app STATIC ${app_sources})
target_link_libraries(fiberdem_app
  PUBLIC fiberdem_integrators fiberdem_analysis tomlplusplus::tomlplusplus fmt::fmt
         nlohmann_json::nlohmann_json
  PRIVATE fiberdem_warnings)
target_compile_definitions(fiberdem_app PRIVATE FIBERDEM_VERSION="${PROJECT_VERSION}")
