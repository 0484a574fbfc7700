/*
 * bench.h: benchmarks run on demand by `gimbal bench ...` (never as tests). They print
 * medians of repeated runs and ratios measured side by side in one run; nothing here
 * asserts a timing.
 */
#ifndef GB_BENCH_H
#define GB_BENCH_H

/* `gimbal bench NAME [--json] [...]`: argv[0] is NAME. Returns the exit status. */
int gb_bench_main(int argc, char **argv);

/* `gimbal bench integrators [--json] [--quick]` (bench_integrators.c). */
int gb_bench_integrators(int argc, char **argv);

/* `gimbal bench analyses [--json] [--quick] [--memory]` (bench_analyses.c). */
int gb_bench_analyses(int argc, char **argv);

/* `gimbal bench ihb [--quick]` (bench_ihb.c). */
int gb_bench_ihb(int argc, char **argv);

/* `gimbal bench lu [--quick] [--big]` (bench_lu.c). */
int gb_bench_lu(int argc, char **argv);

/* `gimbal bench batch [--quick]` (bench_batch.c). */
int gb_bench_batch(int argc, char **argv);
/* The batched Lyapunov run against the scalar one (bench_batch_tangent.c). */
int gb_bench_batch_lyapunov(int argc, char **argv);

/* `gimbal bench http [--json] [--quick] [--connections N]` (bench_http.c). */
int gb_bench_http(int argc, char **argv);

/* `gimbal bench basins [--quick] [--big]` (bench_basin.c). */
int gb_bench_basin(int argc, char **argv);

/* `gimbal bench control [--quick]` (bench_control.c). */
int gb_bench_control(int argc, char **argv);

#endif
