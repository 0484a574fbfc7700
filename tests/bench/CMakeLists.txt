# Benchmarks (run by `gimbal bench`, never by ctest): a library linked into gimbal.
add_library(gimbal_bench STATIC bench_main.c bench_integrators.c bench_analyses.c
  bench_ihb.c bench_lu.c bench_batch.c bench_batch_tangent.c bench_http.c bench_basin.c bench_control.c)
target_include_directories(gimbal_bench PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(gimbal_bench PUBLIC gimbal_api Threads::Threads)
