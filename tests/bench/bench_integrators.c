/*
 * bench_integrators.c: `gimbal bench integrators`, speed against error.
 *
 * Work-precision: every method at tolerances 1e-3 .. 1e-13 (RK4: steps T/64 .. T/65536)
 * on three cases,
 *   periodic      gamma = 2.7 over 20 T from (1, 3, 0): error = max over the section
 *                 points of |x - x_ref| (x_ref: dop853 at rtol 1e-14, confirmed by
 *                 dopri5 at 1e-14; their agreement is printed),
 *   chaotic       gamma = 2.6 over 2 T (inside its predictability horizon), same error,
 *   conservative  k1 = k2 = gamma = 0 over 100 T: error = max relative energy drift,
 * with RHS evaluations, steps and the median wall and CPU time of repeated runs. Each
 * method's CPU time (of the thread: a shared machine's preemption inflates the wall
 * time, not this) is compared with GSL's rk8pd at equal error (log-log interpolation of
 * rk8pd's curve, measured in the same run).
 *
 * Raw throughput: nanoseconds per RHS evaluation (through the stepper interface's
 * function pointer) and per RK4 step (through the driver), against a bare straight-line
 * loop of the same arithmetic written here.
 *
 * Batched rows: the time per trajectory of the batched dop853 (core/batch.h, the path
 * the CPU supports best) against the scalar dop853 (gb_section_run, one trajectory after
 * another) on L = 16 trajectories near each of the periodic and chaotic cases (gamma
 * evenly over [gamma, gamma + 0.02], the same horizon, a section point every T), both
 * measured side by side in one run at rtol 1e-6 .. 1e-12 (atol rtol / 100), each with
 * its error: the max over lanes and section points of |x - x_ref|, x_ref the scalar
 * dop853 at rtol 1e-14 on the same lane. Times: thread CPU time (cpu_now: the wall time
 * on a loaded machine favours the shorter run), the median of interleaved runs of the
 * whole set (at least 5, more until 0.3 s are spent), divided by L. vs_scalar: the scalar time at
 * the batched run's error (log-log interpolation of the scalar curve, measured from
 * 1e-5 to 1e-13 so that the batched errors fall inside it) over the batched time: the
 * speed-up at equal error; vs_scalar_equal_tol the plain ratio at the same rtol.
 *
 * Tangent rows (after the periodic case's batched rows): the same for the batched
 * Lyapunov run (core/batch_tangent.h, the 13-variable tangent system) against
 * gb_lyapunov_run, one trajectory after another: L = 16 lanes, gamma evenly over
 * [2.9, 2.92] from (1, 3, 0) (the stable rotating 1T orbit), 10 transient, 2 aligning
 * and 10 averaged periods, rtol 1e-6 .. 1e-12 (the scalar curve 1e-5 .. 1e-13, atol
 * rtol / 100). Error: the max over lanes and the three exponents of |lambda -
 * lambda_ref|, lambda_ref the scalar run at rtol 1e-14 on the same lane and horizon:
 * the integration error of the finite-time exponents (on chaos the runs part and the
 * difference is not the integration error: no chaotic row). Times as above, also per
 * lane-period (the 22 periods of a lane, the transient's included).
 */
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/batch.h"
#include "core/batch_tangent.h"
#include "core/section.h"
#include "core/simulate.h"
#include "tests/bench/bench.h"

#define NTOL 11

typedef struct bcase {
	const char *name;     /* as printed */
	double gamma, k1, k2; /* parameters (others the paper's) */
	double periods;       /* horizon in T */
	int energy;           /* error = energy drift instead of section error */
} bcase;

static const bcase cases[] = {
	{ "periodic", 2.7, 0.15, 0.15, 20, 0 },
	{ "chaotic", 2.6, 0.15, 0.15, 2, 0 },
	{ "conservative", 0, 0, 0, 100, 1 },
};
#define NCASE (sizeof cases / sizeof *cases)

typedef struct row {
	const char *method;   /* stepper name */
	double tol;           /* rtol, or h for rk4 */
	double error;         /* as defined by the case */
	unsigned long nfe, steps;
	double wall;          /* median seconds */
	double cpu;           /* median CPU seconds of the thread (what the ratios use: on a
			       * shared machine preemption inflates the wall time, not this) */
	int ok;               /* the run succeeded */
} row;

/* Results of the bare loops land here, so the compiler cannot drop the loops. */
static volatile double bench_sink;

static double now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static double cpu_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static int cmp_double(const void *a, const void *b)
{
	double x = *(const double *)a, y = *(const double *)b;

	return (x > y) - (x < y);
}

static void spec_for(gb_simulate_spec *s, const bcase *c, const gb_stepper_type *m, double tol)
{
	memset(s, 0, sizeof *s);
	gb_model_init_paper(&s->model);
	s->model.gamma = c->gamma;
	s->model.k1 = c->k1;
	s->model.k2 = c->k2;
	s->initial[0] = 1;
	s->initial[1] = 3;
	s->initial[2] = 0;
	s->t_end = c->periods * gb_model_period(&s->model);
	s->method = m;
	if (m->adaptive) {
		s->ode.rtol = tol;
		s->ode.atol = tol * 1e-2;
	} else {
		s->ode.h = tol;
	}
	s->max_points = 2;
}

static double section_error(const gb_simulate_result *a, const gb_simulate_result *ref)
{
	double e = 0;
	size_t i;

	if (a->n_section != ref->n_section)
		return INFINITY;
	for (i = 0; i < 3 * a->n_section; i++)
		e = fmax(e, fabs(a->section_x[i] - ref->section_x[i]));
	return e;
}

/* One cell: run until the median of up to 5 repetitions (fewer for slow runs). */
static void measure(const bcase *c, const gb_stepper_type *m, double tol,
		    const gb_simulate_result *ref, row *r)
{
	gb_simulate_spec s;
	gb_simulate_result res;
	double walls[5], cpus[5], spent = 0;
	int rep, n = 0;

	spec_for(&s, c, m, tol);
	r->method = m->name;
	r->tol = tol;
	r->ok = 0;
	for (rep = 0; rep < 5 && (rep < 3 || spent < 0.05) && spent < 0.5; rep++) {
		double t0 = now(), c0 = cpu_now();

		if (gb_simulate_run(&s, NULL, NULL, &res, NULL) != GB_OK)
			return;
		cpus[n] = cpu_now() - c0;
		walls[n++] = now() - t0;
		spent += cpus[n - 1];
		if (rep == 0) {
			r->error = c->energy ? res.E.max_rel : section_error(&res, ref);
			r->nfe = res.stats.nfe;
			r->steps = res.stats.accepted + res.stats.rejected;
		}
		gb_simulate_result_clear(&res);
	}
	qsort(walls, (size_t)n, sizeof *walls, cmp_double);
	qsort(cpus, (size_t)n, sizeof *cpus, cmp_double);
	r->wall = walls[n / 2];
	r->cpu = cpus[n / 2];
	r->ok = 1;
}

/* rk8pd's CPU time at error e by log-log interpolation of its curve; NAN outside. */
static double rk8pd_at(const row *rk, double e)
{
	int i, j;

	for (i = 0; i < NTOL; i = j) {
		const row *a = &rk[i], *b;

		for (j = i + 1; j < NTOL && !(rk[j].ok && rk[j].error > 0); j++)
			;
		if (j >= NTOL)
			break;
		b = &rk[j];
		if (!a->ok || !(a->error > 0))
			continue;
		if ((e <= a->error && e >= b->error) || (e >= a->error && e <= b->error)) {
			double la = log(a->error), lb = log(b->error);
			double w = la == lb ? 0 : (log(e) - la) / (lb - la);

			return exp(log(a->cpu) + w * (log(b->cpu) - log(a->cpu)));
		}
	}
	return NAN;
}

static double tol_of(const gb_stepper_type *m, const bcase *c, int i)
{
	if (m->adaptive)
		return pow(10.0, -3.0 - i);
	return 2 * M_PI / 0.12 / (64.0 * pow(2.0, i));  /* T / (64 2^i) */
	(void)c;
}

static void print_row(const bcase *c, const row *r, double vs, int json)
{
	const gb_stepper_type *m = gb_stepper_find(r->method);

	if (!r->ok) {
		if (json)
			printf("{\"method\":\"%s\",\"rtol\":%.3g,\"case\":\"%s\",\"error\":null,"
			       "\"rhs_evals\":null,\"steps\":null,\"wall_s\":null,\"failed\":true}\n",
			       r->method, r->tol, c->name);
		else
			printf("%-13s %-8s %9.1e  failed\n", c->name, r->method, r->tol);
		return;
	}
	if (json) {
		printf("{\"method\":\"%s\",", r->method);
		if (m->adaptive)
			printf("\"rtol\":%.3g,", r->tol);
		else
			printf("\"rtol\":null,\"h\":%.6g,", r->tol);
		printf("\"case\":\"%s\",\"error\":%.3e,\"rhs_evals\":%lu,\"steps\":%lu,"
		       "\"wall_s\":%.6e,\"cpu_s\":%.6e", c->name, r->error, r->nfe, r->steps,
		       r->wall, r->cpu);
		if (isfinite(vs))
			printf(",\"vs_rk8pd\":%.3f", vs);
		printf("}\n");
		return;
	}
	printf("%-13s %-8s %s%9.2e %10.2e %10lu %9lu %10.3f %10.3f", c->name, r->method,
	       m->adaptive ? "rtol " : "h    ", r->tol, r->error, r->nfe, r->steps,
	       1e3 * r->wall, 1e3 * r->cpu);
	if (isfinite(vs))
		printf("  %6.2fx", vs);
	printf("\n");
}

/* ---- raw throughput: the model's RHS through the interface, and a bare loop ---- */

typedef struct rhs_params {
	const gb_model *m;
} rhs_params;

static int rhs_fn(double t, const double *x, double *dx, void *p)
{
	gb_model_rhs(((const rhs_params *)p)->m, t, x, 0.0, dx);
	return 0;
}

/* The same arithmetic as gb_model_rhs, written out in the loop body. */
static double bare_rhs_loop(const gb_model *m, long n, double *sink)
{
	double x0 = 1, x1 = 3, x2 = 0.2, acc = 0, t = 0;
	const double J11 = m->J11, J12 = m->J12, J13 = m->J13, J22 = m->J22, J23 = m->J23,
		     J33 = m->J33, k1 = m->k1, k2 = m->k2, ga = m->gamma, eta = m->eta;
	double t0 = now();
	long i;

	for (i = 0; i < n; i++) {
		double s = sin(x1), c = cos(x1), s2 = 2 * s * c, c2 = c * c - s * s;
		double K = J22 * s * s + J33 * c * c - J23 * s2, B = J12 * s + J13 * c;
		double Z = (J22 - J33) * s2 - 2 * J23 * c2, J = J12 * c - J13 * s;
		double rA = 1.0 / (J11 * K - B * B), g = 1.0 + ga * sin(eta * t);
		double u = -Z * x0 * x2 + J * x2 * x2 - k1 * x0;
		double v = 0.5 * Z * x0 * x0 + J11 * g * s - k2 * x2;
		double d0 = (J11 * u + B * v) * rA, d2 = (K * v + B * u) * rA;

		acc += d0 + d2;
		x1 += 1e-7;       /* a new state each time, so nothing is hoisted */
		t += 1e-7;
	}
	*sink = acc;
	bench_sink = acc;
	return (now() - t0) / (double)n;
}

static double iface_rhs_loop(const gb_model *m, long n, double *sink)
{
	rhs_params p = { m };
	gb_ode_system sys = { rhs_fn, 3, &p, NULL, NULL };
	double x[3] = { 1, 3, 0.2 }, dx[3], acc = 0, t = 0;
	volatile gb_rhs_fn f = sys.f;    /* called through the pointer, as steppers do */
	double t0 = now();
	long i;

	for (i = 0; i < n; i++) {
		f(t, x, dx, sys.params);
		acc += dx[0] + dx[2];
		x[1] += 1e-7;
		t += 1e-7;
	}
	*sink = acc;
	return (now() - t0) / (double)n;
}

static double bare_rk4_loop(const gb_model *m, long n, double h, double *sink)
{
	double y[3] = { 1, 3, 0 }, k[4][3], z[3], t = 0;
	const double J11 = m->J11, J12 = m->J12, J13 = m->J13, J22 = m->J22, J23 = m->J23,
		     J33 = m->J33, k1 = m->k1, k2 = m->k2, ga = m->gamma, eta = m->eta;
	double t0 = now();
	long i;
	int st, j;

	for (i = 0; i < n; i++) {
		for (st = 0; st < 4; st++) {
			double cst = st == 0 ? 0 : st == 3 ? 1 : 0.5, tt = t + cst * h;
			double s, c, s2, c2, K, B, Z, J, rA, g, u, v;

			for (j = 0; j < 3; j++)
				z[j] = st == 0 ? y[j] : y[j] + cst * h * k[st - 1][j];
			s = sin(z[1]);
			c = cos(z[1]);
			s2 = 2 * s * c;
			c2 = c * c - s * s;
			K = J22 * s * s + J33 * c * c - J23 * s2;
			B = J12 * s + J13 * c;
			Z = (J22 - J33) * s2 - 2 * J23 * c2;
			J = J12 * c - J13 * s;
			rA = 1.0 / (J11 * K - B * B);
			g = 1.0 + ga * sin(eta * tt);
			u = -Z * z[0] * z[2] + J * z[2] * z[2] - k1 * z[0];
			v = 0.5 * Z * z[0] * z[0] + J11 * g * s - k2 * z[2];
			k[st][0] = (J11 * u + B * v) * rA;
			k[st][1] = z[2];
			k[st][2] = (K * v + B * u) * rA;
		}
		for (j = 0; j < 3; j++)
			y[j] += h / 6 * (k[0][j] + 2 * k[1][j] + 2 * k[2][j] + k[3][j]);
		t = (double)(i + 1) * h;
	}
	*sink = y[0] + y[1] + y[2];
	bench_sink = *sink;
	return (now() - t0) / (double)n;
}

static double driver_rk4_loop(const gb_model *m, long n, double h, double *sink)
{
	rhs_params p = { m };
	gb_ode_system sys = { rhs_fn, 3, &p, NULL, NULL };
	gb_ode_opts o = { .h = h };
	gb_ode *ode = gb_ode_new(&gb_stepper_rk4, &sys, &o, NULL);
	double x[3] = { 1, 3, 0 }, t0, t1 = (double)n * h;

	if (ode == NULL)
		return NAN;
	gb_ode_reset(ode, 0, x);
	t0 = now();
	while (gb_ode_t(ode) < t1)
		if (gb_ode_step(ode, t1) != GB_OK)
			break;
	t0 = (now() - t0) / (double)gb_ode_get_stats(ode)->accepted;
	*sink = gb_ode_x(ode)[0];
	gb_ode_free(ode);
	return t0;
}

static double median3(double a, double b, double c)
{
	return fmax(fmin(a, b), fmin(fmax(a, b), c));
}

static void throughput(const gb_model *m, int json, int quick)
{
	long n = quick ? 1000000 : 4000000;
	double sink, bare[3], ifc[3], rb[3], rd[3], h = 2 * M_PI / m->eta / 2000;
	int i;

	for (i = 0; i < 3; i++) {      /* interleaved, so both see the same machine state */
		bare[i] = bare_rhs_loop(m, n, &sink);
		ifc[i] = iface_rhs_loop(m, n, &sink);
		rb[i] = bare_rk4_loop(m, n / 4, h, &sink);
		rd[i] = driver_rk4_loop(m, n / 4, h, &sink);
	}
	{
		double b = median3(bare[0], bare[1], bare[2]), f = median3(ifc[0], ifc[1], ifc[2]);
		double sb = median3(rb[0], rb[1], rb[2]), sd = median3(rd[0], rd[1], rd[2]);

		if (json) {
			printf("{\"kind\":\"throughput\",\"rhs_ns\":%.2f,\"bare_rhs_ns\":%.2f,"
			       "\"rhs_ratio\":%.3f,\"rk4_step_ns\":%.2f,\"bare_rk4_step_ns\":%.2f,"
			       "\"rk4_ratio\":%.3f}\n", 1e9 * f, 1e9 * b, f / b, 1e9 * sd, 1e9 * sb,
			       sd / sb);
		} else {
			printf("\nraw throughput (median of 3 interleaved runs, %ld evaluations):\n", n);
			printf("  RHS evaluation through the stepper interface %7.2f ns, bare loop "
			       "%7.2f ns: ratio %.3f\n", 1e9 * f, 1e9 * b, f / b);
			printf("  RK4 step through the driver                  %7.2f ns, bare loop "
			       "%7.2f ns: ratio %.3f\n", 1e9 * sd, 1e9 * sb, sd / sb);
		}
	}
	(void)sink;
}

/* name is one of the comma-separated names of list. */
static int in_list(const char *list, const char *name)
{
	size_t n = strlen(name);
	const char *p;

	for (p = list; (p = strstr(p, name)) != NULL; p += n)
		if ((p == list || p[-1] == ',') && (p[n] == ',' || p[n] == '\0'))
			return 1;
	return 0;
}

#define BL 16     /* lanes of the batched rows */
#define BNT 9     /* tolerances 1e-5 .. 1e-13: the scalar curve; batched rows 1e-6 .. 1e-12 */
#define BREP 31   /* at most this many repetitions (at least 5, until 0.3 s are spent) */

/*
 * Times are CPU seconds of this thread (cpu_now, above): the batched rows compare two
 * steppers on one thread, and on a shared machine (load average 8-12 on 2 cores when
 * this was written) the wall time of a run depends on how often it is descheduled.
 */

/* The L lanes' section points with the scalar dop853; CPU seconds, or -1. */
static double lanes_scalar(const gb_model *m, const double (*x0)[3], long np, double rtol,
			   double atol, double *out, unsigned long *steps)
{
	double t0 = cpu_now();
	int l;

	*steps = 0;
	for (l = 0; l < BL; l++) {
		gb_section_spec s;
		gb_section_result r;

		memset(&s, 0, sizeof s);
		s.model = m[l];
		memcpy(s.initial, x0[l], sizeof s.initial);
		s.transient_periods = 0;
		s.sample_periods = np + 1;
		s.method = &gb_stepper_dop853;
		s.ode.rtol = rtol;
		s.ode.atol = atol;
		if (gb_section_run(&s, NULL, NULL, &r, NULL) != GB_OK)
			return -1;
		memcpy(out + (size_t)l * 3 * (size_t)(np + 1), r.x,
		       3 * (size_t)(np + 1) * sizeof *out);
		*steps += r.stats.accepted + r.stats.rejected;
		gb_section_result_clear(&r);
	}
	return cpu_now() - t0;
}

static double lanes_batched(const gb_model *m, const double (*x0)[3], long np, double rtol,
			    double *out, gb_batch_stats *st)
{
	gb_batch_opts o = { .rtol = rtol, .atol = rtol * 1e-2 };
	double t0 = cpu_now();

	if (gb_batch_section_run(m, x0, BL, 0, np + 1, &o, out, st, NULL) != GB_OK)
		return -1;
	return cpu_now() - t0;
}

static double lanes_error(const double *a, const double *ref, size_t n)
{
	double e = 0;
	size_t i;

	for (i = 0; i < n; i++)
		e = fmax(e, fabs(a[i] - ref[i]));
	return e;
}

static double median_n(double *w, int n)
{
	qsort(w, (size_t)n, sizeof *w, cmp_double);
	return w[n / 2];
}

/* The batched rows of case c (not the conservative one); 0 or 1. */
static int batched_rows(const bcase *c, int json, int quick)
{
	long np = (long)c->periods;
	size_t n = (size_t)BL * 3 * (size_t)(np + 1);
	double *ref = malloc(3 * n * sizeof *ref), *a = ref + n, *b = ref + 2 * n;
	gb_model m[BL];
	double x0[BL][3];
	row sc[BNT], ba[BNT];
	gb_batch_stats st = { 0 };
	unsigned long ssteps = 0;
	int l, i, rep, rc = 1;

	if (ref == NULL)
		return 1;
	for (l = 0; l < BL; l++) {
		gb_model_init_paper(&m[l]);
		m[l].gamma = c->gamma + 0.02 * (double)l / (BL - 1);
		m[l].k1 = c->k1;
		m[l].k2 = c->k2;
		x0[l][0] = 1;
		x0[l][1] = 3;
		x0[l][2] = 0;
	}
	if (lanes_scalar(m, (const double (*)[3])x0, np, 1e-14, 1e-16, ref, &ssteps) < 0)
		goto done;
	for (i = 0; i < BNT; i++) {
		double tol = pow(10.0, -5.0 - i), ws[BREP], wb[BREP], spent = 0;
		int inner = i >= 1 && i <= BNT - 2;   /* a batched row */

		sc[i].ok = ba[i].ok = 0;
		sc[i].error = ba[i].error = NAN;
		if (quick && i % 2)
			continue;
		for (rep = 0; rep < BREP && (rep < 5 || spent < 0.3 || rep % 2 == 0); rep++) {
			ws[rep] = lanes_scalar(m, (const double (*)[3])x0, np, tol, tol * 1e-2, a,
					       &ssteps);
			wb[rep] = inner ? lanes_batched(m, (const double (*)[3])x0, np, tol, b, &st)
					: 0;
			if (ws[rep] < 0 || wb[rep] < 0)
				goto done;
			spent += ws[rep] + wb[rep];
		}
		sc[i].tol = ba[i].tol = tol;
		sc[i].error = lanes_error(a, ref, n);
		sc[i].wall = median_n(ws, rep) / BL;
		sc[i].ok = 1;
		sc[i].steps = ssteps;
		if (inner) {
			ba[i].steps = st.accepted + st.rejected;
			ba[i].error = lanes_error(b, ref, n);
			ba[i].wall = median_n(wb, rep) / BL;
			ba[i].ok = 1;
		}
	}
	for (i = 0; i < BNT; i++) {
		double at = NAN;
		int k;
		row cur[NTOL];
		char vs[32];

		if (!ba[i].ok)
			continue;
		/* the scalar curve at the batched error (rk8pd_at's interpolation) */
		memset(cur, 0, sizeof cur);
		for (k = 0; k < BNT; k++) {
			cur[k] = sc[k];
			cur[k].cpu = sc[k].wall;   /* rk8pd_at reads cpu; these rows keep it in wall */
		}
		at = rk8pd_at(cur, ba[i].error);
		/* outside the scalar curve's error range: no equal-error figure (null) */
		if (isfinite(at))
			snprintf(vs, sizeof vs, "%.3f", at / ba[i].wall);
		else
			snprintf(vs, sizeof vs, "null");
		if (json)
			printf("{\"kind\":\"batched\",\"case\":\"%s\",\"method\":\"dop853\","
			       "\"lanes\":%d,\"isa\":\"%s\",\"width\":%d,\"rtol\":%.3g,"
			       "\"scalar_error\":%.3e,\"batched_error\":%.3e,"
			       "\"scalar_steps_per_traj\":%.1f,\"batched_steps_per_traj\":%.1f,"
			       "\"scalar_cpu_s_per_traj\":%.4e,\"batched_cpu_s_per_traj\":%.4e,"
			       "\"vs_scalar_equal_tol\":%.3f,\"vs_scalar\":%s}\n", c->name, BL,
			       gb_batch_isa_str(st.isa), st.width, ba[i].tol, sc[i].error,
			       ba[i].error, (double)sc[i].steps / BL, (double)ba[i].steps / BL,
			       sc[i].wall, ba[i].wall, sc[i].wall / ba[i].wall, vs);
		else
			printf("%-13s batched  rtol %8.1e  error %9.2e (scalar %9.2e)  %9.4f cpu ms/traj "
			       "(scalar %9.4f)  %5.2fx at equal tol, %s%s at equal error  [%d lanes, "
			       "%s]\n", c->name, ba[i].tol, ba[i].error, sc[i].error,
			       1e3 * ba[i].wall, 1e3 * sc[i].wall, sc[i].wall / ba[i].wall,
			       isfinite(at) ? vs : "no figure (error outside the scalar curve)",
			       isfinite(at) ? "x" : "", BL, gb_batch_isa_str(st.isa));
	}
	rc = 0;
done:
	free(ref);
	return rc;
}

#define TTR 10     /* the tangent rows' transient, aligning and averaged periods */
#define TAL 2
#define TPE 10

static void tangent_spec(gb_lyapunov_spec *s, int l, double rtol)
{
	memset(s, 0, sizeof *s);
	gb_model_init_paper(&s->model);
	s->model.gamma = 2.9 + 0.02 * (double)l / (BL - 1);
	s->initial[0] = 1;
	s->initial[1] = 3;
	s->transient_periods = TTR;
	s->align_periods = TAL;
	s->periods = TPE;
	s->method = &gb_stepper_dop853;
	s->ode.rtol = rtol;
	s->ode.atol = rtol * 1e-2;
}

/* The L lanes' exponents into lam[3 l + i], scalar or batched; CPU seconds, or -1. */
static double tangent_lanes(int batched, double rtol, double *lam, unsigned long *steps)
{
	gb_lyapunov_spec s[BL];
	gb_lyapunov_result r[BL];
	double t0;
	int l, i;

	for (l = 0; l < BL; l++)
		tangent_spec(&s[l], l, rtol);
	t0 = cpu_now();
	if (batched) {
		if (gb_batch_lyapunov_run(s, BL, GB_BATCH_AUTO, NULL, NULL, r, NULL) != GB_OK)
			return -1;
	} else {
		for (l = 0; l < BL; l++)
			if (gb_lyapunov_run(&s[l], NULL, NULL, &r[l], NULL) != GB_OK)
				return -1;
	}
	t0 = cpu_now() - t0;
	*steps = 0;
	for (l = 0; l < BL; l++) {
		for (i = 0; i < 3; i++)
			lam[3 * l + i] = r[l].exponents[i];
		*steps += r[l].stats.accepted + r[l].stats.rejected;
	}
	return t0;
}

/* The tangent rows (see the top); 0 or 1. */
static int tangent_rows(int json, int quick)
{
	const gb_batch_isa isa = gb_batch_isa_supported(GB_BATCH_AVX512) ? GB_BATCH_AVX512
				 : gb_batch_isa_supported(GB_BATCH_AVX2) ? GB_BATCH_AVX2
				 : GB_BATCH_BASELINE;
	const double lp = (double)(TTR + TAL + TPE);   /* periods a lane */
	double ref[3 * BL], a[3 * BL], b[3 * BL];
	row sc[BNT], ba[BNT];
	unsigned long ssteps = 0, bsteps = 0;
	int i, rep, k;

	if (tangent_lanes(0, 1e-14, ref, &ssteps) < 0)
		return 1;
	for (i = 0; i < BNT; i++) {
		double tol = pow(10.0, -5.0 - i), ws[BREP], wb[BREP], spent = 0;
		int inner = i >= 1 && i <= BNT - 2;   /* a batched row */

		sc[i].ok = ba[i].ok = 0;
		sc[i].error = ba[i].error = NAN;
		if (quick && i % 2)
			continue;
		for (rep = 0; rep < BREP && (rep < 5 || spent < 0.3 || rep % 2 == 0); rep++) {
			ws[rep] = tangent_lanes(0, tol, a, &ssteps);
			wb[rep] = inner ? tangent_lanes(1, tol, b, &bsteps) : 0;
			if (ws[rep] < 0 || wb[rep] < 0)
				return 1;
			spent += ws[rep] + wb[rep];
		}
		sc[i].tol = ba[i].tol = tol;
		sc[i].error = lanes_error(a, ref, 3 * BL);
		sc[i].wall = median_n(ws, rep) / BL;
		sc[i].steps = ssteps;
		sc[i].ok = 1;
		if (inner) {
			ba[i].error = lanes_error(b, ref, 3 * BL);
			ba[i].wall = median_n(wb, rep) / BL;
			ba[i].steps = bsteps;
			ba[i].ok = 1;
		}
	}
	for (i = 0; i < BNT; i++) {
		row cur[NTOL];
		double at;
		char vs[32];

		if (!ba[i].ok)
			continue;
		memset(cur, 0, sizeof cur);
		for (k = 0; k < BNT; k++) {
			cur[k] = sc[k];
			cur[k].cpu = sc[k].wall;
		}
		at = rk8pd_at(cur, ba[i].error);
		if (isfinite(at))
			snprintf(vs, sizeof vs, "%.3f", at / ba[i].wall);
		else
			snprintf(vs, sizeof vs, "null");
		if (json)
			printf("{\"kind\":\"batched_tangent\",\"case\":\"periodic\",\"method\":"
			       "\"dop853\",\"lanes\":%d,\"isa\":\"%s\",\"rtol\":%.3g,"
			       "\"scalar_error\":%.3e,\"batched_error\":%.3e,"
			       "\"scalar_steps_per_traj\":%.1f,\"batched_steps_per_traj\":%.1f,"
			       "\"scalar_cpu_s_per_traj\":%.4e,\"batched_cpu_s_per_traj\":%.4e,"
			       "\"batched_cpu_s_per_lane_period\":%.4e,"
			       "\"vs_scalar_equal_tol\":%.3f,\"vs_scalar\":%s}\n", BL,
			       gb_batch_isa_str(isa), ba[i].tol, sc[i].error, ba[i].error,
			       (double)sc[i].steps / BL, (double)ba[i].steps / BL, sc[i].wall,
			       ba[i].wall, ba[i].wall / lp, sc[i].wall / ba[i].wall, vs);
		else
			printf("%-13s tangent  rtol %8.1e  error %9.2e (scalar %9.2e)  %9.4f cpu ms/traj "
			       "(scalar %9.4f; %6.2f us/lane-period)  %5.2fx at equal tol, %s%s at "
			       "equal error  [%d lanes, %s]\n", "periodic", ba[i].tol, ba[i].error,
			       sc[i].error, 1e3 * ba[i].wall, 1e3 * sc[i].wall, 1e6 * ba[i].wall / lp,
			       sc[i].wall / ba[i].wall,
			       isfinite(at) ? vs : "no figure (error outside the scalar curve)",
			       isfinite(at) ? "x" : "", BL, gb_batch_isa_str(isa));
	}
	return 0;
}

int gb_bench_integrators(int argc, char **argv)
{
	int json = 0, quick = 0, a, ci, mi, i;
	const char *only = NULL, *cases_only = NULL;   /* comma-separated subsets */
	static row rows[NCASE][16][NTOL];
	int nmeth = 0;
	const gb_stepper_type *meth[16];
	gb_model paper;

	for (a = 0; a < argc; a++) {
		if (strcmp(argv[a], "--json") == 0) {
			json = 1;
		} else if (strcmp(argv[a], "--quick") == 0) {
			quick = 1;
		} else if (strcmp(argv[a], "--methods") == 0 && a + 1 < argc) {
			only = argv[++a];
		} else if (strcmp(argv[a], "--cases") == 0 && a + 1 < argc) {
			cases_only = argv[++a];
		} else {
			fprintf(stderr, "gimbal bench integrators: unknown option '%s' (options: "
				"--json, --quick, --methods a,b,..., --cases a,b,...)\n", argv[a]);
			return 2;
		}
	}
	for (i = 0; gb_stepper_names[i] != NULL && nmeth < 16; i++)
		if (only == NULL || in_list(only, gb_stepper_names[i]))
			meth[nmeth++] = gb_stepper_find(gb_stepper_names[i]);
	if (!json)
		printf("%-13s %-8s %14s %10s %10s %9s %10s %10s  %s\n", "case", "method",
		       "tolerance", "error", "rhs_evals", "steps", "wall_ms", "cpu_ms",
		       "rk8pd/this at equal error (CPU time)");
	for (ci = 0; ci < (int)NCASE; ci++) {
		const bcase *c = &cases[ci];
		gb_simulate_spec s;
		gb_simulate_result ref, ref2;
		int rk = -1;

		if (cases_only != NULL && !in_list(cases_only, c->name))
			continue;
		memset(&ref, 0, sizeof ref);
		if (!c->energy) {
			spec_for(&s, c, &gb_stepper_dop853, 1e-14);
			s.ode.atol = 1e-16;
			if (gb_simulate_run(&s, NULL, NULL, &ref, NULL) != GB_OK)
				return 1;
			spec_for(&s, c, &gb_stepper_dopri5, 1e-14);
			s.ode.atol = 1e-16;
			if (gb_simulate_run(&s, NULL, NULL, &ref2, NULL) == GB_OK) {
				double d = section_error(&ref2, &ref);

				if (json)
					printf("{\"kind\":\"reference\",\"case\":\"%s\",\"method\":"
					       "\"dop853\",\"rtol\":1e-14,\"check\":\"dopri5\","
					       "\"agreement\":%.3e}\n", c->name, d);
				else
					printf("# %s: reference dop853 at rtol 1e-14; dopri5 at 1e-14 "
					       "agrees to %.2e\n", c->name, d);
				gb_simulate_result_clear(&ref2);
			}
		}
		for (mi = 0; mi < nmeth; mi++) {
			if (strcmp(meth[mi]->name, "rk8pd") == 0)
				rk = mi;
			for (i = 0; i < NTOL; i++) {
				if (quick && i % 2)
					continue;
				measure(c, meth[mi], tol_of(meth[mi], c, i), &ref, &rows[ci][mi][i]);
			}
		}
		for (mi = 0; mi < nmeth; mi++)
			for (i = 0; i < NTOL; i++) {
				const row *r = &rows[ci][mi][i];
				double vs = NAN;

				if (quick && i % 2)
					continue;
				if (rk >= 0 && r->ok && r->error > 0)
					vs = rk8pd_at(rows[ci][rk], r->error) / r->cpu;
				print_row(c, r, vs, json);
			}
		gb_simulate_result_clear(&ref);
		if (!c->energy && batched_rows(c, json, quick) != 0)
			return 1;
		if (strcmp(c->name, "periodic") == 0 && tangent_rows(json, quick) != 0)
			return 1;
	}
	gb_model_init_paper(&paper);
	throughput(&paper, json, quick);
	return 0;
}
