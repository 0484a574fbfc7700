# core: the numerics. C11, GSL, LAPACKE (on OpenBLAS) and libm only: no JSON, HTTP, SQLite, threads or printing.
# Every .c file here is part of the library (one module, or one stepper, per file).
file(GLOB GB_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.c)
add_library(gimbal_core STATIC ${GB_CORE_SOURCES})
target_include_directories(gimbal_core PUBLIC ${PROJECT_SOURCE_DIR})
# GSL's own CBLAS (libgslcblas) is kept as a dependency ahead of OpenBLAS, so that GSL's
# routines call it and not OpenBLAS's cblas_*: OpenBLAS's kernels round differently with
# the alignment of their arrays (results moved in the last digits between builds), so it
# serves only the LAPACK calls of core/ihb.c, whose arrays are 64-byte aligned there.
# (--as-needed would drop libgslcblas: gimbal calls no cblas_* itself.)
target_link_libraries(gimbal_core PUBLIC PkgConfig::GSL "-Wl,--push-state,--no-as-needed"
                      gslcblas "-Wl,--pop-state" PkgConfig::LAPACKE PkgConfig::OPENBLAS m)
