/*
 * batch.c: the batched dop853 (batch.h), dispatched at run time over three builds of
 * one kernel (batch_kernel.inc): plain x86-64, AVX2, AVX-512F.
 *
 * Why lanes of trajectories, not of components: the state has three components and the
 * RHS is a chain of dependent operations with two sincos and one division, so a single
 * trajectory leaves vector units idle; L trajectories of a bifurcation sweep are the
 * same arithmetic on different numbers. The step control runs on whole vectors too,
 * each lane under its own masks: lane by lane, with libm's pow and fmin/fmax calls, it
 * took 44 % of the CPU of node images at rtol 1e-5 (perf, AVX-512: pow alone 24 %).
 */
#include "core/batch.h"

#include <float.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/dop853_tableau.h"

#include "core/batch_prog.h"

/* The AVX paths use GCC's per-function target pragmas; a clang build (the fuzz preset)
 * runs the baseline path only. */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define GB_BATCH_X86 1
#else
#define GB_BATCH_X86 0
#endif
#if GB_BATCH_X86
#include <immintrin.h>   /* the AVX paths' lane masks (BK_NAME(any)) */
#endif

#define BK_W 4
#define BK_ISA 0
#define BK_NAME(x) bk_base_##x
#include "core/batch_kernel.inc"
#undef BK_NAME
#undef BK_ISA
#undef BK_W

#if GB_BATCH_X86
#pragma GCC push_options
#pragma GCC target("avx2")
#define BK_W 4
#define BK_ISA 1
#define BK_NAME(x) bk_avx2_##x
#include "core/batch_kernel.inc"
#undef BK_NAME
#undef BK_ISA
#undef BK_W
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f")
#define BK_W 8
#define BK_ISA 2
#define BK_NAME(x) bk_avx512_##x
#include "core/batch_kernel.inc"
#undef BK_NAME
#undef BK_ISA
#undef BK_W
#pragma GCC pop_options
#endif

int gb_batch_isa_supported(gb_batch_isa isa)
{
	switch (isa) {
	case GB_BATCH_AUTO:
	case GB_BATCH_BASELINE:
		return 1;
#if GB_BATCH_X86
	case GB_BATCH_AVX2:
		__builtin_cpu_init();
		return __builtin_cpu_supports("avx2");
	case GB_BATCH_AVX512:
		__builtin_cpu_init();
		return __builtin_cpu_supports("avx512f");
#else
	case GB_BATCH_AVX2:
	case GB_BATCH_AVX512:
		return 0;
#endif
	}
	return 0;
}

const char *gb_batch_isa_str(gb_batch_isa isa)
{
	switch (isa) {
	case GB_BATCH_AUTO:
		return "auto";
	case GB_BATCH_BASELINE:
		return "baseline";
	case GB_BATCH_AVX2:
		return "avx2";
	case GB_BATCH_AVX512:
		return "avx512";
	}
	return "unknown";
}

/* The path to run: the one asked for (GB_EINVAL when the CPU lacks it), or the widest. */
static gb_status batch_pick(gb_batch_isa want, gb_batch_isa *isa, gb_error *err)
{
	if (want == GB_BATCH_AUTO) {
		*isa = gb_batch_isa_supported(GB_BATCH_AVX512) ? GB_BATCH_AVX512
		       : gb_batch_isa_supported(GB_BATCH_AVX2) ? GB_BATCH_AVX2
		       : GB_BATCH_BASELINE;
		return GB_OK;
	}
	if (want < GB_BATCH_AUTO || want > GB_BATCH_AVX512 || !gb_batch_isa_supported(want))
		return gb_error_set(err, GB_EINVAL, "isa", "this CPU cannot run the %s path",
				    gb_batch_isa_str(want));
	*isa = want;
	return GB_OK;
}

gb_status gb_batch_sincos(const double *x, size_t n, gb_batch_isa want, double *s, double *c)
{
	gb_batch_isa isa;
	gb_status rc = batch_pick(want, &isa, NULL);

	if (rc != GB_OK)
		return rc;
	if (n == 0)
		return GB_OK;
	switch (isa) {
#if GB_BATCH_X86
	case GB_BATCH_AVX512:
		bk_avx512_sincos_array(x, n, s, c);
		break;
	case GB_BATCH_AVX2:
		bk_avx2_sincos_array(x, n, s, c);
		break;
#endif
	default:
		bk_base_sincos_array(x, n, s, c);
		break;
	}
	return GB_OK;
}

gb_status gb_batch_pow(const double *x, size_t n, double y, gb_batch_isa want, double *out)
{
	gb_batch_isa isa;
	gb_status rc = batch_pick(want, &isa, NULL);

	if (rc != GB_OK)
		return rc;
	if (n == 0)
		return GB_OK;
	switch (isa) {
#if GB_BATCH_X86
	case GB_BATCH_AVX512:
		bk_avx512_pow_array(x, n, y, out);
		break;
	case GB_BATCH_AVX2:
		bk_avx2_pow_array(x, n, y, out);
		break;
#endif
	default:
		bk_base_pow_array(x, n, y, out);
		break;
	}
	return GB_OK;
}

gb_status gb_batch_section_run(const gb_model *models, const double (*initial)[3], size_t L,
			       long transient_periods, long sample_periods,
			       const gb_batch_opts *opts, double *out, gb_batch_stats *stats,
			       gb_error *err)
{
	gb_batch_stats st = { 0, 0, 0, GB_BATCH_BASELINE, 0, 0, 4 };
	bk_prog pg = { NULL, NULL, 0, 0, 0 };
	gb_status rc;
	size_t l, w;

	if (stats != NULL)
		memset(stats, 0, sizeof *stats);
	if (L == 0 || models == NULL || initial == NULL || out == NULL || opts == NULL)
		return gb_error_set(err, GB_EINVAL, "lanes", "need at least one lane and buffers");
	if (transient_periods < 0 || sample_periods < 1)
		return gb_error_set(err, GB_EINVAL, "sample_periods",
				    "need transient_periods >= 0 and sample_periods >= 1");
	if (!(opts->rtol > 0) || !(opts->atol > 0) || !isfinite(opts->rtol) ||
	    !isfinite(opts->atol))
		return gb_error_set(err, GB_EINVAL, "rtol", "tolerances must be positive");
	if (!(fabs(opts->t0) <= 1e6))
		return gb_error_set(err, GB_EINVAL, "t0", "the start time must be finite, "
				    "|t0| <= 1e6");
	for (l = 0; l < L; l++) {
		/* a model equal to the lane before's (a basin's lanes: all) is checked once */
		rc = l > 0 && memcmp(&models[l], &models[l - 1], sizeof models[l]) == 0 ? GB_OK
		     : gb_model_check(&models[l], err);
		if (rc == GB_OK)
			rc = gb_model_check_state(&models[l], initial[l], "initial", err);
		if (rc == GB_OK && opts->torques != NULL)
			rc = gb_torque_check(&opts->torques[l], err);
		if (rc != GB_OK)
			return rc;
		if (opts->torques != NULL && opts->torques[l].kind != opts->torques[0].kind)
			return gb_error_set(err, GB_EINVAL, "torque", "the lanes' torques must be "
					    "of one kind");
	}
	rc = batch_pick(opts->isa, &st.isa, err);
	if (rc != GB_OK)
		return rc;
	w = st.isa == GB_BATCH_AVX512 ? 8 : 4;
	st.width = (int)w;
	pg.fn = opts->progress;
	pg.ctx = opts->progress_ctx;
	pg.last = pg.fn != NULL ? bk_now() : 0;
	pg.total = (double)L * (double)(transient_periods + sample_periods - 1);
	if (opts->lanes != NULL)
		memset(opts->lanes, 0, L * sizeof *opts->lanes);
	pg.before = 0;
	switch (st.isa) {
#if GB_BATCH_X86
	case GB_BATCH_AVX512:
		rc = bk_avx512_group(models, initial, opts->torques, L, transient_periods,
				     sample_periods, opts->t0, opts->rtol, opts->atol, out, &st,
				     opts->lanes, &pg);
		break;
	case GB_BATCH_AVX2:
		rc = bk_avx2_group(models, initial, opts->torques, L, transient_periods,
				   sample_periods, opts->t0, opts->rtol, opts->atol, out, &st,
				   opts->lanes, &pg);
		break;
#endif
	default:
		rc = bk_base_group(models, initial, opts->torques, L, transient_periods,
				   sample_periods, opts->t0, opts->rtol, opts->atol, out, &st,
				   opts->lanes, &pg);
		break;
	}
	if (stats != NULL)
		*stats = st;
	if (rc == GB_ECANCELED)
		return gb_error_set(err, rc, "", "cancelled");
	if (rc == GB_ENONFINITE)
		return gb_error_set(err, rc, "torque", "a lane's right-hand side is not finite "
				    "after a switch of its torque");
	if (rc != GB_OK)
		return gb_error_set(err, rc, "integrator", "a lane's step size underflowed");
	return GB_OK;
}
