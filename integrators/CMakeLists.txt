file(GLOB integrator_sources CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_library(fiberdem_integrators STATIC ${integrator_sources})
target_link_libraries(fiberdem_integrators
  PUBLIC fiberdem_model fiberdem_contact
  PRIVATE SUNDIALS::cvode SUNDIALS::arkode SUNDIALS::ida SUNDIALS::sunlinsolklu
          SUNDIALS::sunmatrixsparse SUNDIALS::nvecserial fiberdem_warnings)

if(FIBERDEM_HAVE_PETSC)
  add_subdirectory(petsc)
endif()
