/*
 * batch_tangent.c: Lyapunov spectra of L trajectories in SIMD lanes (batch_tangent.h),
 * dispatched at run time over three builds of one kernel (batch_tangent_kernel.inc):
 * plain x86-64, AVX2, AVX-512F. Each build also includes the batched stepper's kernel
 * (batch_kernel.inc) of its path for the vector types and sincos; that file's other
 * functions are not used here (hence the unused-function pragma around it). The
 * transient is the kernel's own (state alone, landing on every period as
 * gb_section_run does), not gb_batch_section_run's, whose stage sines switch between
 * angle addition and libm for the whole group at once, so that a lane's numbers would
 * depend on its group.
 *
 * Why: a Lyapunov sweep integrates one 13-variable tangent system per value; the
 * values are independent and the arithmetic is the same, so W of them share each
 * vector operation. The step control runs on whole vectors too, under per-lane masks,
 * as batch.c's: lane by lane, with libm's pow and fmin/fmax, it took 35 % of the CPU of
 * a Lyapunov sweep (perf, AVX-512, 64 values at the defaults: the kernel's own loop
 * 18 %, pow 13 %, fmin and fmax 3.5 %; after: no pow, the loop 20 % with the error
 * norm and the QR steps). A finished lane does not hand its slot on: the callers run at
 * most 8 lanes a call (one AVX-512 group) and the lanes' step counts differ little (the
 * same 64-value sweep in calls of 8: 98.4 % of the vector slots' steps are a lane's with
 * AVX-512, 98.9 % with AVX2), so a slot idles for that little at the end of a phase.
 */
#include "core/batch_tangent.h"

#include <float.h>
#include <math.h>
#include <string.h>
#include <time.h>

#include "core/batch_prog.h"
#include "core/dop853_tableau.h"
#include "core/lyapunov_impl.h"

/* GCC's per-function target pragmas; a clang build (the fuzz preset) runs the baseline */
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define GB_BT_X86 1
#else
#define GB_BT_X86 0
#endif
#if GB_BT_X86
#include <immintrin.h>   /* the AVX paths' lane masks (BK_NAME(any)) */
#endif

static double gb_bt_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-function"
#define BK_W 4
#define BK_ISA 0
#define BK_NAME(x) bt_base_##x
#include "core/batch_kernel.inc"
#include "core/batch_tangent_kernel.inc"
#undef BK_NAME
#undef BK_ISA
#undef BK_W

#if GB_BT_X86
#pragma GCC push_options
#pragma GCC target("avx2")
#define BK_W 4
#define BK_ISA 1
#define BK_NAME(x) bt_avx2_##x
#include "core/batch_kernel.inc"
#include "core/batch_tangent_kernel.inc"
#undef BK_NAME
#undef BK_ISA
#undef BK_W
#pragma GCC pop_options

#pragma GCC push_options
#pragma GCC target("avx512f")
#define BK_W 8
#define BK_ISA 2
#define BK_NAME(x) bt_avx512_##x
#include "core/batch_kernel.inc"
#include "core/batch_tangent_kernel.inc"
#undef BK_NAME
#undef BK_ISA
#undef BK_W
#pragma GCC pop_options
#endif
#pragma GCC diagnostic pop

int gb_batch_lyapunov_supported(const gb_lyapunov_spec *s)
{
	return s->method == &gb_stepper_dop853 && s->ode.h == 0 && s->ode.hmax == 0 &&
	       s->ode.max_steps == 0;
}

/* The specs must agree in everything but model and initial state. */
static gb_status bt_check(const gb_lyapunov_spec *specs, size_t L, gb_error *err)
{
	const gb_lyapunov_spec *a = &specs[0];
	size_t l;

	if (!gb_batch_lyapunov_supported(a))
		return gb_error_set(err, GB_EINVAL, "integrator/method", "the batched run needs "
				    "dop853 with rtol and atol only");
	for (l = 0; l < L; l++) {
		const gb_lyapunov_spec *b = &specs[l];
		gb_status rc = gb_model_check(&b->model, err);

		if (rc == GB_OK)
			rc = gb_model_check_state(&b->model, b->initial, "initial", err);
		if (rc == GB_OK)
			rc = gb_torque_check(&b->torque, err);
		if (rc != GB_OK)
			return rc;
		if (b->torque.kind != a->torque.kind)
			return gb_error_set(err, GB_EINVAL, "torque", "the batched lanes' torques "
					    "must be of one kind");
		if (b->transient_periods != a->transient_periods ||
		    b->align_periods != a->align_periods || b->periods != a->periods ||
		    b->renormalize != a->renormalize || b->blocks != a->blocks ||
		    b->method != a->method || b->ode.rtol != a->ode.rtol ||
		    b->ode.atol != a->ode.atol || !gb_batch_lyapunov_supported(b))
			return gb_error_set(err, GB_EINVAL, "lanes", "the batched lanes must differ "
					    "in model and initial state only");
	}
	if (a->transient_periods < 0 || a->align_periods < 0 || a->periods < 1 ||
	    !(a->renormalize >= 0) || !isfinite(a->renormalize) || a->blocks < 0 ||
	    a->blocks > 1000)
		return gb_error_set(err, GB_EINVAL, "periods", "bad counts");
	if (!(a->ode.rtol > 0) || !(a->ode.atol > 0) || !isfinite(a->ode.rtol) ||
	    !isfinite(a->ode.atol))
		return gb_error_set(err, GB_EINVAL, "integrator/rtol", "rtol and atol must be "
				    "positive and finite");
	return GB_OK;
}

void gb_batch_lyapunov_field(const gb_lyapunov_spec *s, const gb_batch_dither *d, double tau,
			     const double y[13], double dy[13])
{
	const gb_model *m = &s->model;
	double t0 = (double)s->transient_periods * gb_model_period(m);
	gb_torque dq = { .kind = GB_TORQUE_NONE, .t_on = t0 };
	const gb_torque *q = &s->torque;
	bt_base_par p;
	bt_base_vd yv[13], dyv[13], tv;
	int i, l;

	if (d != NULL) {                  /* as bt_base_trun sets the lane up */
		dq.kind = d->averaged ? GB_TORQUE_NONE : GB_TORQUE_SQUARE;
		dq.amplitude = sin(d->amplitude);
		dq.frequency = d->frequency;
		q = &dq;
	}
	p.mper = q->kind == GB_TORQUE_PERIODIC;
	p.dith = d != NULL;
	for (l = 0; l < 4; l++) {
		p.J11[l] = m->J11;
		p.J12[l] = m->J12;
		p.J13[l] = m->J13;
		p.J22[l] = m->J22;
		p.J23[l] = m->J23;
		p.J33[l] = m->J33;
		p.k1[l] = m->k1;
		p.k2[l] = m->k2;
		p.gamma[l] = m->gamma;
		p.eta[l] = m->eta;
		p.mon[l] = bt_base_level(q, gb_torque_piece(q, tau));
		p.momega[l] = q->omega;
		p.mphase[l] = q->phase;
		p.dcos[l] = d != NULL && tau >= t0 ? cos(d->amplitude) : 1;
		tv[l] = tau;
		for (i = 0; i < 13; i++)
			yv[i][l] = y[i];
	}
	bt_base_tf(&p, &tv, yv, dyv, 13);
	for (i = 0; i < 13; i++)
		dy[i] = dyv[i][0];
}

/* The lanes' dither inside: finite, the wave's frequency > 0, no torque beside it. */
static gb_status bt_check_dither(const gb_lyapunov_spec *specs, const gb_batch_dither *d,
				 size_t L, gb_error *err)
{
	size_t l;

	for (l = 0; l < L; l++) {
		if (specs[l].torque.kind != GB_TORQUE_NONE)
			return gb_error_set(err, GB_EINVAL, "torque", "a dithered lane takes no "
					    "torque");
		if (!isfinite(d[l].amplitude) || fabs(d[l].amplitude) > GB_MODEL_VALUE_MAX)
			return gb_error_set(err, GB_EINVAL, "dither/amplitude", "must be finite");
		if (!d[l].averaged && !(d[l].frequency > 0 && isfinite(d[l].frequency)))
			return gb_error_set(err, GB_EINVAL, "dither/frequency", "must be > 0 and "
					    "finite");
	}
	return GB_OK;
}

/* Progress of one group's tangent runs inside the whole batch. */
typedef struct bt_prog {
	gb_progress_fn fn;
	void *ctx;
	double lo, span;       /* the group's share of the batch's fraction */
} bt_prog;

static int bt_progress(double f, void *ctx)
{
	bt_prog *p = ctx;

	return p->fn(p->lo + p->span * f, p->ctx);
}

gb_status gb_batch_lyapunov_run(const gb_lyapunov_spec *specs, size_t L, gb_batch_isa isa,
				gb_progress_fn progress, void *ctx, gb_lyapunov_result *res,
				gb_error *err)
{
	return gb_batch_lyapunov_run_sec(specs, L, isa, progress, ctx, res, NULL, NULL, err);
}

gb_status gb_batch_lyapunov_run_sec(const gb_lyapunov_spec *specs, size_t L,
				    gb_batch_isa isa, gb_progress_fn progress, void *ctx,
				    gb_lyapunov_result *res, double *sections,
				    const gb_batch_dither *dither, gb_error *err)
{
	double wall0 = gb_bt_now();
	gb_status rc;
	size_t l, w;
	int bad = 0;

	if (L == 0 || specs == NULL || res == NULL)
		return gb_error_set(err, GB_EINVAL, "lanes", "need at least one lane");
	memset(res, 0, L * sizeof *res);
	rc = bt_check(specs, L, err);
	if (rc == GB_OK && dither != NULL)
		rc = bt_check_dither(specs, dither, L, err);
	if (rc != GB_OK)
		return rc;
	if (isa == GB_BATCH_AUTO)
		isa = gb_batch_isa_supported(GB_BATCH_AVX512) ? GB_BATCH_AVX512
		      : gb_batch_isa_supported(GB_BATCH_AVX2) ? GB_BATCH_AVX2 : GB_BATCH_BASELINE;
	else if (!gb_batch_isa_supported(isa))
		return gb_error_set(err, GB_EINVAL, "isa", "this CPU cannot run the %s path",
				    gb_batch_isa_str(isa));
	w = isa == GB_BATCH_AVX512 ? 8 : 4;
	for (l = 0; l < L && rc == GB_OK; l += w) {
		bt_prog bp = { progress, ctx, (double)l / (double)L,
			       (double)(L - l < w ? L - l : w) / (double)L };
		int (*pf)(double, void *) = progress != NULL ? bt_progress : NULL;

		switch (isa) {
#if GB_BT_X86
		case GB_BATCH_AVX512:
			rc = bt_avx512_trun(specs, l, L, res, sections, dither, pf, &bp, &bad);
			break;
		case GB_BATCH_AVX2:
			rc = bt_avx2_trun(specs, l, L, res, sections, dither, pf, &bp, &bad);
			break;
#endif
		default:
			rc = bt_base_trun(specs, l, L, res, sections, dither, pf, &bp, &bad);
			break;
		}
		if (rc == GB_ECANCELED)
			gb_error_set(err, rc, "", "cancelled");
		else if (rc != GB_OK)
			gb_error_set(err, rc, "integrator", "lane %zu: %s", l + (size_t)bad,
				     rc == GB_ESTEP ? "step size underflow"
						    : "a tangent vector vanished or a value is "
						      "not finite");
	}
	for (l = 0; l < L; l++)
		res[l].wall_s = (gb_bt_now() - wall0) / (double)L;
	return rc;
}
