cmake_minimum_required(VERSION 3.25)
# C is enabled because find_package(MPI COMPONENTS C) needs it (the PETSc back-end).
project(fiberdem VERSION 0.1.0 LANGUAGES C CXX)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)

# Off by default so that a newer compiler's new warnings do not break a build; CI sets it ON.
option(FIBERDEM_WERROR "Treat compiler warnings as errors" OFF)
option(FIBERDEM_SANITIZE "Build with AddressSanitizer and UBSan" OFF)
option(FIBERDEM_BUILD_TESTS "Build the unit tests" ON)
option(FIBERDEM_BUILD_BENCH "Build the benchmarks (Google Benchmark)" ON)
option(FIBERDEM_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; ASan+UBSan everywhere)" OFF)
option(FIBERDEM_PETSC "Build the PETSc linear-solver back-end where petsc-dev is installed" ON)

add_library(fiberdem_warnings INTERFACE)
target_compile_options(fiberdem_warnings INTERFACE -Wall -Wextra -Wpedantic -Wshadow
                       $<$<BOOL:${FIBERDEM_WERROR}>:-Werror>)
if(FIBERDEM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()
if(FIBERDEM_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "FIBERDEM_FUZZ needs clang: -DCMAKE_CXX_COMPILER=clang++")
  endif()
  # Coverage for libFuzzer in every library; any UBSan report aborts, as a crash does.
  add_compile_options($<$<COMPILE_LANGUAGE:CXX>:-fsanitize=fuzzer-no-link,address,undefined>
                      $<$<COMPILE_LANGUAGE:CXX>:-fno-sanitize-recover=all> -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined -fno-sanitize-recover=all)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(SUNDIALS 6.4 REQUIRED COMPONENTS cvode arkode ida sunlinsolklu sunmatrixsparse
             nvecserial)
find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(tomlplusplus 3.3 REQUIRED)
find_package(CLI11 2.1 REQUIRED)
find_package(fmt 9 REQUIRED)
find_package(nlohmann_json 3.11 REQUIRED)

# PETSc (Debian's petsc-dev, through pkg-config) and MPI for it: optional. Without them the
# code builds and integrator.linear_solver = "petsc" says how to get them.
set(FIBERDEM_HAVE_PETSC OFF)
if(FIBERDEM_PETSC)
  find_package(PkgConfig)
  find_package(MPI COMPONENTS C)
  if(PkgConfig_FOUND AND MPI_C_FOUND)
    pkg_check_modules(PETSc IMPORTED_TARGET PETSc>=3.18)
  endif()
  if(PETSc_FOUND)
    set(FIBERDEM_HAVE_PETSC ON)
  else()
    message(WARNING "PETSc or MPI not found (apt-get install petsc-dev): building without the "
                    "PETSc back-end")
  endif()
endif()
message(STATUS "PETSc back-end: ${FIBERDEM_HAVE_PETSC}")
# Fuzzing: toml++ header-only, so that its parser is instrumented too (coverage, ASan). Its own
# debug assertions are off, as in the compiled library a Release build links (Debian's, where
# they and their assumptions are no-ops): the fuzzers test the parser users run, and a report
# is a memory error or undefined behaviour, not a toml++ precondition.
if(FIBERDEM_FUZZ)
  set_property(TARGET tomlplusplus::tomlplusplus PROPERTY INTERFACE_COMPILE_OPTIONS
               -DTOML_HEADER_ONLY=1 "-DTOML_ASSERT(expr)=static_cast<void>(0)")
endif()

# Layering, enforced by the link graph: model <- contact <- integrators <- app.
add_subdirectory(model)
add_subdirectory(contact)
add_subdirectory(integrators)
add_subdirectory(analysis)
add_subdirectory(app)
add_subdirectory(sweep)
add_subdirectory(verification)
if(FIBERDEM_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
add_subdirectory(app/main)

if(FIBERDEM_BUILD_TESTS)
  find_package(GTest REQUIRED)
  enable_testing()
  add_subdirectory(tests)
endif()
