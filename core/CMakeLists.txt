# core: the numerics. C11, GSL, LAPACKE (on OpenBLAS) and libm only: no JSON, HTTP, SQLite, threads or printing.
# Every .c file here is part of the library (one module, or one stepper, per file).
file(GLOB GB_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(gimbal_core STATIC ${GB_CORE_SOURCES})
target_include_directories(gimbal_core PUBLIC ${PROJECT_SOURCE_DIR})
# Note: libopenblas is loaded before libgslcblas, so GSL's own CBLAS calls resolve to
# OpenBLAS too (gb_ihb_spec.reference_solver is GSL's LU code, not its reference BLAS).
target_link_libraries(gimbal_core PUBLIC PkgConfig::GSL PkgConfig::LAPACKE PkgConfig::OPENBLAS m)
