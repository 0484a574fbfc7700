cmake_minimum_required(VERSION 3.20)
project(gimbal VERSION 0.1.0 LANGUAGES C)

set(CMAKE_C_STANDARD 11)
set(CMAKE_C_STANDARD_REQUIRED ON)
set(CMAKE_C_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE)
  set(CMAKE_BUILD_TYPE Release)
endif()
# -O2, not CMake's default -O3: on the 3-dimensional stage loops of the steppers, GCC 12's
# -O3 vectorisation costs dop853 40% of its speed (gimbal bench integrators, measured).
if(NOT CMAKE_C_FLAGS_RELEASE MATCHES "-O2")
  set(CMAKE_C_FLAGS_RELEASE "-O2 -DNDEBUG" CACHE STRING "Release flags" FORCE)
endif()

option(GB_WERROR "Treat warnings as errors" OFF)
option(GB_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(GB_FUZZ "Build the libFuzzer targets of tests/fuzz (clang; instruments everything)" OFF)

# Warnings for every target of the project.
add_compile_options(-Wall -Wextra -Wpedantic -Wshadow -Wstrict-prototypes
                    -Wmissing-prototypes -Wformat=2 -Wno-unused-parameter)
if(GB_WERROR)
  add_compile_options(-Werror)
endif()
if(GB_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
if(GB_FUZZ)
  if(NOT CMAKE_C_COMPILER_ID MATCHES "Clang")
    message(FATAL_ERROR "GB_FUZZ needs clang (libFuzzer): cmake --preset fuzz")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-omit-frame-pointer
                      -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
endif()
# POSIX + XSI interfaces (clock_gettime, strdup, M_PI, ...) under -std=c11.
add_compile_definitions(_XOPEN_SOURCE=700)

find_package(PkgConfig REQUIRED)
pkg_check_modules(GSL REQUIRED IMPORTED_TARGET gsl)
pkg_check_modules(JANSSON REQUIRED IMPORTED_TARGET jansson)
pkg_check_modules(MHD REQUIRED IMPORTED_TARGET libmicrohttpd)
pkg_check_modules(SQLITE REQUIRED IMPORTED_TARGET sqlite3)
pkg_check_modules(GNUTLS REQUIRED IMPORTED_TARGET gnutls)
pkg_check_modules(ZLIB REQUIRED IMPORTED_TARGET zlib)
find_package(Threads REQUIRED)
# The dense solves of harmonic balance (core/ihb.c): LAPACK through LAPACKE, on OpenBLAS.
pkg_check_modules(LAPACKE IMPORTED_TARGET lapacke)
pkg_check_modules(OPENBLAS IMPORTED_TARGET openblas)
if(NOT LAPACKE_FOUND OR NOT OPENBLAS_FOUND)
  message(FATAL_ERROR "gimbal needs LAPACKE and OpenBLAS (found by pkg-config as lapacke "
          "and openblas): on Debian 12, apt-get install liblapacke-dev libopenblas-dev "
          "(or bash deploy/install-deps.sh)")
endif()

# Open MPI, optional: `gimbal run --mpi` (server/mpirun.c). pkg-config's ompi-c (Debian
# libopenmpi-dev), else CMake's FindMPI (mpicc); without either the command says so.
option(GB_MPI "Build gimbal run --mpi when MPI is found" ON)
set(GB_HAVE_MPI OFF)
if(GB_MPI)
  pkg_check_modules(OMPI IMPORTED_TARGET ompi-c)
  if(OMPI_FOUND)
    set(GB_HAVE_MPI ON)
    add_library(gb_mpi_dep INTERFACE IMPORTED)
    target_link_libraries(gb_mpi_dep INTERFACE PkgConfig::OMPI)
  else()
    find_package(MPI COMPONENTS C QUIET)
    if(MPI_C_FOUND)
      set(GB_HAVE_MPI ON)
      add_library(gb_mpi_dep INTERFACE IMPORTED)
      target_link_libraries(gb_mpi_dep INTERFACE MPI::MPI_C)
    endif()
  endif()
endif()
message(STATUS "gimbal run --mpi: ${GB_HAVE_MPI}")

add_subdirectory(core)
add_subdirectory(api)
add_subdirectory(tests/bench)
if(EXISTS ${PROJECT_SOURCE_DIR}/server/CMakeLists.txt)
  add_subdirectory(server)
endif()

include(CTest)
if(BUILD_TESTING)
  add_subdirectory(tests)
endif()
if(GB_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
