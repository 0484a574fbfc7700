# core: the numerics. C11, GSL and libm only: no JSON, HTTP, SQLite, threads or printing.
add_library(gimbal_core STATIC
  status.c
  version.c
  model.c
  ode.c
  rk4.c
  dopri5.c
  simulate.c
)
target_include_directories(gimbal_core PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gimbal_core PUBLIC PkgConfig::GSL m)
