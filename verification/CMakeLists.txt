file(GLOB verification_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(fiberdem_verification STATIC ${verification_sources})
target_link_libraries(fiberdem_verification PUBLIC fiberdem_app PRIVATE fiberdem_warnings)
