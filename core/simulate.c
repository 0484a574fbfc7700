/*
 * simulate.c: integrate one trajectory and reduce it to what was asked for: evenly
 * spaced samples by dense output, the stroboscopic section, the drift of the invariants,
 * and the counts behind the accuracy and cost blocks.
 *
 * Steps stop exactly on every tau = n T up to t_end (also inside the transient, so the
 * step sequence does not depend on the transient), on every switch time of the torque
 * (so no step straddles a discontinuity: the RHS uses the torque of the current piece)
 * and on t_end. When t_end is within rounding of a multiple of T, the two are one stop.
 */
#include "core/simulate.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/shooting.h"

/* How often (accepted steps) the clock is read to decide on a progress call. */
#define CHECK_EVERY 64
/* Least time between two progress calls, seconds. */
#define PROGRESS_EVERY 0.005

typedef struct sim_params {
	const gb_model *model;   /* borrowed */
	const gb_torque *torque; /* borrowed */
	long piece;              /* the torque piece the integrator is on */
	gb_forcing forcing;      /* sin(eta tau) of the stages, one sincos a step */
} sim_params;

static int sim_rhs(double t, const double *x, double *dxdt, void *params)
{
	sim_params *p = params;
	double g = 1.0 + p->model->gamma * gb_forcing_sin(&p->forcing, t);

	gb_model_rhs_g(p->model, g, x, gb_torque_value(p->torque, p->piece, t), dxdt);
	return 0;
}

/* Taylor coefficients (the taylor method): the torque's series on the current piece. */
static int sim_series(double t, const double *x, int order, double *coef, void *params)
{
	const sim_params *p = params;

	return gb_torque_model_series(p->model, p->torque, p->piece, t, x, order, coef);
}

/* Jacobian for implicit methods: gb_model_jacobian, and d f / d tau through g(tau). */
static int sim_jac(double t, const double *x, double *dfdx, double *dfdt, void *params)
{
	const sim_params *p = params;
	const gb_model *m = p->model;
	gb_beta_fns b;
	double dv;

	gb_model_jacobian(m, t, x, gb_torque_value(p->torque, p->piece, t), dfdx, NULL);
	gb_model_beta_fns(m, x[1], &b);
	dv = m->J11 * m->gamma * m->eta * cos(m->eta * t) * b.s;
	dfdt[0] = b.B * dv / b.A;
	dfdt[1] = 0;
	dfdt[2] = b.K * dv / b.A;
	return 0;
}

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void gb_simulate_result_clear(gb_simulate_result *res)
{
	if (res == NULL)
		return;
	free(res->t);
	free(res->x);
	free(res->section_t);
	free(res->section_x);
	free(res->spectrum_x);
	gb_spectrum_clear(&res->spectrum);
	memset(res, 0, sizeof *res);
}

size_t gb_simulate_spectrum_default_samples(const gb_simulate_spec *spec)
{
	double want = GB_SPECTRUM_PER_PERIOD * (spec->t_end - spec->transient) /
		      gb_model_period(&spec->model);
	size_t n = GB_SPECTRUM_DEFAULT_SAMPLES_MIN;

	while (n < GB_SPECTRUM_MAX_SAMPLES && (double)n < want)
		n *= 2;
	return n;
}

gb_status gb_simulate_spectrum_check(const gb_simulate_spec *spec, gb_error *err)
{
	const gb_simulate_spectrum *q = &spec->spectrum;
	double T = gb_model_period(&spec->model), D = spec->t_end - spec->transient, dt;
	size_t L, S;
	gb_error e;

	if (q->samples == 0)
		return GB_OK;
	if (q->component < 0 || q->component > 2)
		return gb_error_set(err, GB_EINVAL, "output/spectrum/component", "component must "
				    "be 0 (alpha_dot), 1 (beta) or 2 (beta_dot), not %d", q->component);
	if (q->samples < GB_SPECTRUM_MIN_SAMPLES || q->samples > GB_SPECTRUM_MAX_SAMPLES)
		return gb_error_set(err, GB_EINVAL, "output/spectrum/samples", "samples must be "
				    "in [%d, %d]", GB_SPECTRUM_MIN_SAMPLES, GB_SPECTRUM_MAX_SAMPLES);
	dt = D / (double)(q->samples - 1);
	if (T / dt < GB_SPECTRUM_MIN_PER_PERIOD)
		return gb_error_set(err, GB_EINVAL, "output/spectrum/samples", "%zu samples over "
				    "%.6g forcing periods are %.3g per period, fewer than %g (the "
				    "Nyquist frequency would be below %g eta / (2 pi))", q->samples,
				    D / T, T / dt, GB_SPECTRUM_MIN_PER_PERIOD,
				    GB_SPECTRUM_MIN_PER_PERIOD / 2);
	if (q->segments < 1 || q->segments > GB_SPECTRUM_SEGMENTS_MAX)
		return gb_error_set(err, GB_EINVAL, "output/spectrum/segments", "segments must "
				    "be in [1, %d]", GB_SPECTRUM_SEGMENTS_MAX);
	if (!(q->overlap >= 0 && q->overlap <= 0.95))
		return gb_error_set(err, GB_EINVAL, "output/spectrum/overlap",
				    "overlap must be in [0, 0.95]");
	if (q->max_bins < 16 || q->max_bins > GB_SPECTRUM_MAX_BINS_LIMIT)
		return gb_error_set(err, GB_EINVAL, "output/spectrum/max_bins", "max_bins must "
				    "be in [16, %d]", GB_SPECTRUM_MAX_BINS_LIMIT);
	if (gb_spectrum_plan(q->samples, q->segments, q->overlap, &L, &S, &e) != GB_OK)
		return gb_error_set(err, GB_EINVAL, "output/spectrum/segments", "%s", e.msg);
	if ((double)L * dt < GB_SPECTRUM_MIN_PERIODS * T)
		return gb_error_set(err, GB_EINVAL, "output/spectrum/segments", "a segment of "
				    "%zu samples spans %.3g forcing periods, fewer than %g (the "
				    "harmonic bands of +-%g bins would cover most frequencies): use "
				    "fewer segments, less overlap or a longer t_end - transient",
				    L, (double)L * dt / T, GB_SPECTRUM_MIN_PERIODS,
				    GB_SPECTRUM_HARMONIC_BINS);
	return GB_OK;
}

static gb_status check_spec(const gb_simulate_spec *s, gb_error *err)
{
	gb_status rc;

	rc = gb_model_check(&s->model, err);
	if (rc != GB_OK)
		return rc;
	rc = gb_torque_check(&s->torque, err);
	if (rc != GB_OK)
		return rc;
	rc = gb_model_check_state(&s->model, s->initial, "initial", err);
	if (rc != GB_OK)
		return rc;
	if (!(s->t_end > 0) || !isfinite(s->t_end))
		return gb_error_set(err, GB_EINVAL, "t_end", "t_end must be positive and finite");
	if (!(s->transient >= 0 && s->transient < s->t_end))
		return gb_error_set(err, GB_EINVAL, "transient",
				    "transient must be in [0, t_end)");
	if (s->method == NULL)
		return gb_error_set(err, GB_EINVAL, "integrator/method", "no integration method");
	if (s->max_points < 2 || s->max_points > GB_SIMULATE_MAX_POINTS_LIMIT)
		return gb_error_set(err, GB_EINVAL, "output/max_points",
				    "max_points must be in [2, %d]", GB_SIMULATE_MAX_POINTS_LIMIT);
	return gb_simulate_spectrum_check(s, err);
}

static void drift_init(gb_invariant_drift *d, int applies, double v0)
{
	d->applies = applies;
	d->initial = v0;
	d->max_abs = 0;
	d->max_rel = 0;
}

static void drift_update(gb_invariant_drift *d, double v)
{
	double a = fabs(v - d->initial);

	if (a > d->max_abs) {
		d->max_abs = a;
		d->max_rel = d->initial != 0 ? a / fabs(d->initial) : a;
	}
}

/* Progress of one run mapped into [lo, lo + span] of the job's progress. */
typedef struct prog_map {
	gb_progress_fn fn;   /* the caller's callback, may be NULL */
	void *ctx;           /* its context */
	double lo, span;     /* the slice */
	const char *stage;   /* spec->stage's name of the run (NULL: a main run's, by tau) */
} prog_map;

/* Tell spec->stage where a run of pm is, at tau = t (see simulate.h). */
static void report_stage(const gb_simulate_spec *spec, const prog_map *pm, double t, double T)
{
	if (spec->stage != NULL)
		spec->stage(pm->stage != NULL ? pm->stage
			    : t < spec->transient ? "transient" : "recording", t / T,
			    spec->stage_ctx);
}

/*
 * The checkpoints of one call (simulate.h): the integrations are numbered in the order
 * they run; kept[0 .. nkept - 1] are copies of the finished ones' outputs (what a
 * snapshot holds), kept[nkept] describes the one under way when a snapshot is given to
 * save (its arrays the run's own).
 */
typedef struct sim_ck {
	const gb_simulate_spec *top;   /* the call's spec: save, save_ctx, resume */
	int next;                      /* the index of the next integration */
	int nkept;                     /* finished integrations kept */
	int off;                       /* 1: no more saves (out of room or memory) */
	gb_sim_run kept[GB_SIM_RUNS_MAX];
} sim_ck;

static void sim_run_free(gb_sim_run *r)
{
	gb_simulate_result_clear(&r->res);
	free(r->probe);
	memset(r, 0, sizeof *r);
}

static void sim_ck_clear(sim_ck *ck)
{
	int i;

	for (i = 0; i < ck->nkept; i++)
		sim_run_free(&ck->kept[i]);
	ck->nkept = 0;
}

/* n doubles of src into a new array (NULL when n is 0); -1 on ENOMEM. */
static int sim_dup(double **dst, const double *src, size_t n)
{
	*dst = NULL;
	if (n == 0)
		return 0;
	*dst = malloc(n * sizeof **dst);
	if (*dst == NULL)
		return -1;
	memcpy(*dst, src, n * sizeof **dst);
	return 0;
}

/* dst = src's output with its arrays copied (as many as filled); -1 on ENOMEM (dst then
 * holds nothing to free). */
static int sim_result_dup(gb_simulate_result *dst, const gb_simulate_result *src)
{
	*dst = *src;
	dst->t = dst->x = dst->section_t = dst->section_x = dst->spectrum_x = NULL;
	memset(&dst->spectrum, 0, sizeof dst->spectrum);
	dst->has_spectrum = 0;
	if (sim_dup(&dst->t, src->t, src->n) || sim_dup(&dst->x, src->x, 3 * src->n) ||
	    sim_dup(&dst->section_t, src->section_t, src->n_section) ||
	    sim_dup(&dst->section_x, src->section_x, 3 * src->n_section) ||
	    sim_dup(&dst->spectrum_x, src->spectrum_x, src->spectrum_n)) {
		gb_simulate_result_clear(dst);
		return -1;
	}
	return 0;
}

/* Is the saved integration r the one described by id (same method, options, times and
 * sizes)? */
static int sim_run_same(const gb_sim_run *r, const gb_sim_run *id)
{
	return strcmp(r->method, id->method) == 0 && r->ode.rtol == id->ode.rtol &&
	       r->ode.atol == id->ode.atol && r->ode.h == id->ode.h &&
	       r->ode.hmax == id->ode.hmax && r->ode.max_steps == id->ode.max_steps &&
	       r->t_end == id->t_end && r->transient == id->transient &&
	       r->cap_points == id->cap_points && r->cap_section == id->cap_section &&
	       r->cap_spectrum == id->cap_spectrum && r->cap_probe == id->cap_probe &&
	       r->nprobe >= 0 && r->nprobe <= r->cap_probe && r->res.n <= r->cap_points &&
	       r->res.n_section <= r->cap_section && r->res.spectrum_n <= r->cap_spectrum;
}

/* Keep a copy of a finished integration (id, its output and probe) for the snapshots. */
static void sim_keep(sim_ck *ck, const gb_sim_run *id, const gb_simulate_result *res,
		     const double *probe, long nprobe)
{
	gb_sim_run *k;

	if (ck == NULL || ck->top->save == NULL || ck->off)
		return;
	if (ck->nkept == GB_SIM_RUNS_MAX - 1) {
		ck->off = 1;
		return;
	}
	k = &ck->kept[ck->nkept];
	*k = *id;
	k->finished = 1;
	k->nprobe = nprobe;
	k->probe = NULL;
	if (sim_result_dup(&k->res, res) != 0 ||
	    sim_dup(&k->probe, probe, 3 * (size_t)nprobe) != 0) {
		gb_simulate_result_clear(&k->res);
		memset(k, 0, sizeof *k);
		ck->off = 1;
		return;
	}
	ck->nkept++;
}

/*
 * One integration of spec (method and ode as given). When nprobe > 0, probe receives the
 * states at the section times n T, n = 1..nprobe, whatever the transient. ck (NULL:
 * none): the call's checkpoints; a resumed integration that finished is copied from
 * there, one under way goes on from its state.
 */
static gb_status integrate(const gb_simulate_spec *spec, sim_ck *ck, const prog_map *pm,
			   long nprobe, double *probe, gb_simulate_result *res, gb_error *err)
{
	const gb_model *m = &spec->model;
	sim_params par = { m, &spec->torque, gb_torque_piece(&spec->torque, 0.0),
			   { m->eta, 0, 0, 1, 0 } };
	gb_ode_system sys = { sim_rhs, 3, &par, sim_jac, sim_series };
	gb_ode *ode = NULL;
	double T, t_end, t0_wall, last_report, dt_sample, t_switch, dt_spec = 0;
	long n_first, n_last, n_sec, n;
	size_t k = 0, nsec = 0, npts, ks = 0, nspec = spec->spectrum.samples;
	int comp = spec->spectrum.component;
	unsigned long steps = 0;
	const gb_sim_run *rs = NULL;   /* this integration in the resumed state */
	gb_sim_run id, *live = NULL;
	int idx = ck != NULL ? ck->next++ : -1;
	gb_status rc;

	memset(res, 0, sizeof *res);
	t0_wall = now_s();
	T = gb_model_period(m);
	t_end = spec->t_end;
	n_last = (long)floor(t_end / T);
	if (fabs((double)(n_last + 1) * T - t_end) <= 1e-12 * t_end)
		n_last++;
	if (fabs((double)n_last * T - t_end) <= 1e-12 * t_end)
		t_end = (double)n_last * T;          /* t_end is a section time */
	n_first = (long)ceil(spec->transient / T * (1 - 1e-15) - 1e-12);
	n_sec = n_last >= n_first ? n_last - n_first + 1 : 0;
	npts = spec->max_points;
	dt_sample = (t_end - spec->transient) / (double)(npts - 1);
	memset(&id, 0, sizeof id);
	snprintf(id.method, sizeof id.method, "%s", spec->method->name);
	id.ode = spec->ode;
	id.t_end = spec->t_end;
	id.transient = spec->transient;
	id.cap_points = npts;
	id.cap_section = (size_t)n_sec + 1;
	id.cap_spectrum = nspec;
	id.cap_probe = nprobe > 0 ? nprobe : 0;
	if (ck != NULL && ck->top->resume != NULL && idx < ck->top->resume->nruns) {
		rs = &ck->top->resume->runs[idx];
		if (!sim_run_same(rs, &id))
			return gb_error_set(err, GB_EINVAL, "resume", "the state to resume from "
					    "does not fit integration %d of this run", idx);
		if (rs->finished) {
			if (sim_result_dup(res, &rs->res) != 0)
				return gb_error_set(err, GB_ENOMEM, "", "out of memory");
			res->method = spec->method;     /* this build's type, not the saved one */
			if (rs->nprobe > 0)
				memcpy(probe, rs->probe, 3 * (size_t)rs->nprobe * sizeof *probe);
			sim_keep(ck, &id, res, probe, rs->nprobe);
			return GB_OK;
		}
	}

	res->t = malloc(npts * sizeof *res->t);
	res->x = malloc(3 * npts * sizeof *res->x);
	res->section_t = malloc(((size_t)n_sec + 1) * sizeof *res->section_t);
	res->section_x = malloc(3 * ((size_t)n_sec + 1) * sizeof *res->section_x);
	if (!res->t || !res->x || !res->section_t || !res->section_x) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory for %zu samples", npts);
		goto fail;
	}
	if (nspec > 0) {
		dt_spec = (t_end - spec->transient) / (double)(nspec - 1);
		res->spectrum_x = malloc(nspec * sizeof *res->spectrum_x);
		if (res->spectrum_x == NULL) {
			rc = gb_error_set(err, GB_ENOMEM, "", "out of memory for %zu spectrum "
					  "samples", nspec);
			goto fail;
		}
	}
	ode = gb_ode_new(spec->method, &sys, &spec->ode, err);
	if (ode == NULL) {
		rc = err ? err->code : GB_ENOMEM;
		goto fail;
	}
	rc = gb_ode_reset(ode, 0.0, spec->initial);
	if (rc != GB_OK) {
		rc = gb_error_set(err, rc, "initial", "the right-hand side is not finite at the "
				  "initial state");
		goto fail;
	}
	n = 1;                                   /* next section index to stop at */
	if (rs != NULL) {
		/* Under way in the resumed state: its output so far, its loop and driver. */
		k = rs->res.n;
		nsec = rs->res.n_section;
		ks = rs->res.spectrum_n;
		if (k > 0) {    /* (a resumed array of no element is NULL) */
			memcpy(res->t, rs->res.t, k * sizeof *res->t);
			memcpy(res->x, rs->res.x, 3 * k * sizeof *res->x);
		}
		if (nsec > 0) {
			memcpy(res->section_t, rs->res.section_t, nsec * sizeof *res->section_t);
			memcpy(res->section_x, rs->res.section_x,
			       3 * nsec * sizeof *res->section_x);
		}
		if (ks > 0)
			memcpy(res->spectrum_x, rs->res.spectrum_x, ks * sizeof *res->spectrum_x);
		if (rs->nprobe > 0)
			memcpy(probe, rs->probe, 3 * (size_t)rs->nprobe * sizeof *probe);
		res->p = rs->res.p;
		res->E = rs->res.E;
		res->switches = rs->res.switches;
		n = rs->n;
		steps = rs->steps;
		par.piece = rs->piece;
		par.forcing = rs->forcing;
		if (n < 1 || gb_ode_snap_set(ode, &rs->drv) != GB_OK) {
			rc = gb_error_set(err, GB_EINVAL, "resume", "the state to resume from "
					  "does not fit integration %d of this run", idx);
			goto fail;
		}
	} else {
		drift_init(&res->p, m->k1 == 0, gb_model_momentum(m, spec->initial));
		drift_init(&res->E, m->k1 == 0 && m->k2 == 0 && m->gamma == 0 &&
			   spec->torque.kind == GB_TORQUE_NONE,
			   gb_model_energy(m, spec->initial));
		if (spec->transient == 0) {
			res->t[0] = 0;
			memcpy(res->x, spec->initial, 3 * sizeof(double));
			k = 1;
		}
		if (n_first == 0) {
			res->section_t[0] = 0;
			memcpy(res->section_x, spec->initial, 3 * sizeof(double));
			nsec = 1;
		}
	}
	t_switch = gb_torque_switch_after(&spec->torque, par.piece);
	if (ck != NULL && ck->top->save != NULL && !ck->off && spec->method->restorable)
		live = &ck->kept[ck->nkept];
	last_report = t0_wall;
	while (gb_ode_t(ode) < t_end) {
		double t;
		const double *x;
		long piece0 = par.piece;

		/* to the next section time or the end, stopping on a switch of the torque
		 * (one within rounding of the stop is taken there) */
		rc = gb_shooting_step(ode, &spec->torque, &par.piece, &t_switch,
				      fmin((double)n * T, t_end));
		if (rc != GB_OK) {
			rc = gb_error_set(err, rc, "integrator",
					  "integration failed at tau = %.17g: %s",
					  gb_ode_t(ode), gb_status_str(rc));
			goto fail;
		}
		t = gb_ode_t(ode);
		x = gb_ode_x(ode);
		/* Samples inside (t_prev, t]; the last one is exactly t_end. */
		while (k < npts) {
			double ts = (k == npts - 1) ? t_end
						    : spec->transient + (double)k * dt_sample;

			if (ts > t)
				break;
			res->t[k] = ts;
			rc = gb_ode_dense(ode, ts, res->x + 3 * k);
			if (rc != GB_OK) {
				rc = gb_error_set(err, rc, "integrator", "dense output failed at "
						  "tau = %.17g", ts);
				goto fail;
			}
			k++;
		}
		/* The spectrum's samples inside (t_prev, t] (one component kept). */
		while (ks < nspec) {
			double ts = (ks == nspec - 1) ? t_end
						      : spec->transient + (double)ks * dt_spec;
			double xs[3];

			if (ts > t)
				break;
			rc = gb_ode_dense(ode, ts, xs);
			if (rc != GB_OK) {
				rc = gb_error_set(err, rc, "integrator", "dense output failed at "
						  "tau = %.17g", ts);
				goto fail;
			}
			res->spectrum_x[ks++] = xs[comp];
		}
		res->switches += (unsigned long)(par.piece - piece0);
		if (t == (double)n * T) {        /* landed on a section time */
			if (n <= nprobe)
				memcpy(probe + 3 * (n - 1), x, 3 * sizeof(double));
			if (n >= n_first && nsec < (size_t)n_sec) {
				res->section_t[nsec] = t;
				memcpy(res->section_x + 3 * nsec, x, 3 * sizeof(double));
				nsec++;
			}
			n++;
		}
		if (res->p.applies)
			drift_update(&res->p, gb_model_momentum(m, x));
		if (res->E.applies)
			drift_update(&res->E, gb_model_energy(m, x));
		if (live != NULL && t == (double)(n - 1) * T && t < t_end) {
			/* A section time: the state under way to save (its arrays this run's). */
			gb_sim_snap snap = { ck->nkept + 1, ck->kept };

			*live = id;
			live->res = *res;
			live->res.n = k;
			live->res.n_section = nsec;
			live->res.spectrum_n = ks;
			live->probe = probe;
			live->nprobe = n - 1 < nprobe ? n - 1 : nprobe > 0 ? nprobe : 0;
			live->n = n;
			live->steps = steps + 1;
			live->piece = par.piece;
			live->forcing = par.forcing;
			if (gb_ode_snap_get(ode, &live->drv) == 0)
				ck->top->save(&snap, ck->top->save_ctx);
			memset(live, 0, sizeof *live);
		}
		if (++steps % CHECK_EVERY == 0) {
			double w = now_s();

			if (pm->fn != NULL && w - last_report >= PROGRESS_EVERY) {
				last_report = w;
				report_stage(spec, pm, t, T);
				if (pm->fn(pm->lo + pm->span * t / t_end, pm->ctx) != 0) {
					rc = gb_error_set(err, GB_ECANCELED, "", "cancelled at tau = %g", t);
					goto fail;
				}
			}
		}
	}
	res->n = k;
	res->n_section = nsec;
	res->spectrum_n = ks;
	res->stats = *gb_ode_get_stats(ode);
	res->h_used = spec->method->adaptive ? 0 : res->stats.h_max;
	res->method = spec->method;
	res->ode = spec->ode;
	res->attempts = 1;
	gb_ode_free(ode);
	res->wall_s = now_s() - t0_wall;
	if (k != npts || ks != nspec) {
		rc = gb_error_set(err, GB_EINTERNAL, "", "sampled %zu of %zu points and %zu of "
				  "%zu spectrum samples", k, npts, ks, nspec);
		gb_simulate_result_clear(res);
		return rc;
	}
	sim_keep(ck, &id, res, probe, n - 1 < nprobe ? n - 1 : nprobe > 0 ? nprobe : 0);
	return GB_OK;
fail:
	gb_ode_free(ode);
	gb_simulate_result_clear(res);
	return rc;
}

/*
 * One run of the estimate (companion or check): c integrated from 0 with its states at
 * the first np section times into fine and its end state into end; its evaluations
 * added to *nfe.
 */
static gb_status estimate_run(const gb_simulate_spec *c, sim_ck *ck, const prog_map *pm,
			      long np, double *fine, double end[3], unsigned long *nfe,
			      gb_error *err)
{
	gb_simulate_result r;
	gb_status rc = integrate(c, ck, pm, np, fine, &r, err);

	if (rc != GB_OK)
		return rc;
	*nfe += r.stats.nfe;
	memcpy(end, r.x + 3 * (r.n - 1), 3 * sizeof(double));
	gb_simulate_result_clear(&r);
	return GB_OK;
}

/* d[n] = fac max_i |a_i - b_i| over the np section states and the end (d[np]). */
static void state_diffs(const double *a, const double *b, const double *a_end,
			const double *b_end, long np, double fac, double *d)
{
	long n;
	int i;

	for (n = 0; n <= np; n++) {
		const double *u = n < np ? a + 3 * n : a_end, *v = n < np ? b + 3 * n : b_end;
		double e = 0;

		if (u == NULL) {
			d[n] = 0;
			continue;
		}
		for (i = 0; i < 3; i++)
			e = fmax(e, fabs(u[i] - v[i]));
		d[n] = fac * e;
	}
}

/*
 * The check run's spec (see simulate.h) from the companion's c: an independent method
 * at the companion's rtol, not below GB_CHECK_RTOL_MIN.
 */
static gb_simulate_spec check_spec_of(const gb_simulate_spec *c)
{
	gb_simulate_spec k = *c;

	k.method = c->method == &gb_stepper_dop853 ? &gb_stepper_rk8pd : &gb_stepper_dop853;
	k.ode.rtol = c->method->adaptive ? fmax(c->ode.rtol, GB_CHECK_RTOL_MIN)
					 : GB_CHECK_RTOL_MIN;
	k.ode.atol = k.ode.rtol / 100;
	k.ode.h = 0;
	return k;
}

/*
 * The running maxima of e over the np sections (and the end, e[np], when with_end): the
 * max, the max up to section np / 2, and the first section (1-based) above
 * GB_HORIZON_ERROR (0: none; np + 1: only the end).
 */
static void error_stats(const double *e, long np, int with_end, double *emax, double *ehalf,
			long *first)
{
	long n;

	*emax = 0;
	*ehalf = 0;
	*first = 0;
	for (n = 1; n <= np; n++) {
		*emax = fmax(*emax, e[n - 1]);
		if (n == np / 2)
			*ehalf = *emax;
		if (e[n - 1] > GB_HORIZON_ERROR && *first == 0)
			*first = n;
	}
	if (with_end) {
		*emax = fmax(*emax, e[np]);
		if (e[np] > GB_HORIZON_ERROR && *first == 0)
			*first = np + 1;
	}
}

/*
 * The global error estimate (see simulate.h): the main run probed its section states
 * over the first np sections (and gives x_end when the companion goes to t_end); run the
 * companion, and the check run when check_below >= GB_GLOBAL_MARGIN times the
 * companion's difference (FULL; INFINITY: always) or on exponential growth (PREFIX);
 * compare, extrapolate.
 */
static gb_status estimate(const gb_simulate_spec *spec, sim_ck *ck, int kind,
			  const double *probe, long np, const double *x_end, double check_below,
			  const prog_map *pm, gb_global_error *g, gb_error *err)
{
	gb_simulate_spec c = *spec, k;
	double T = gb_model_period(&spec->model), *fine = NULL, *fine2 = NULL, *d = NULL;
	double *d2 = NULL, end[3], end2[3], emax, ehalf, t0 = now_s(), fac = 1;
	prog_map pk = { pm->fn, pm->ctx, pm->lo + pm->span, 0, pm->stage };  /* the check */
	long n, first;
	int check;
	gb_status rc;

	memset(g, 0, sizeof *g);
	g->horizon = INFINITY;
	fine = malloc(3 * ((size_t)np + 1) * sizeof *fine);
	fine2 = malloc(3 * ((size_t)np + 1) * sizeof *fine2);
	d = malloc(2 * ((size_t)np + 1) * sizeof *d);
	if (fine == NULL || fine2 == NULL || d == NULL) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory for the error estimate");
		goto out;
	}
	d2 = d + np + 1;
	/* x_end given: the companion goes to t_end and the end states are compared too. */
	c.t_end = x_end != NULL ? spec->t_end : (double)np * T;
	c.transient = 0;
	c.max_points = 2;
	c.spectrum.samples = 0;                 /* the companion's samples are not kept */
	if (c.method->adaptive) {
		c.ode.rtol = fmax(spec->ode.rtol / 100, 1e-15);
		c.ode.atol = spec->ode.atol / 100;
		c.ode.h = 0;
	} else {
		c.ode.h = spec->ode.h / 2;
		fac = 1 / (1 - pow(2.0, -c.method->order));   /* Richardson */
	}
	rc = estimate_run(&c, ck, pm, np, fine, end, &g->nfe, err);
	if (rc != GB_OK)
		goto out;
	state_diffs(probe, fine, x_end, end, np, fac, d);
	error_stats(d, np, x_end != NULL, &emax, &ehalf, &first);
	g->companion = emax;
	if (kind == GB_ESTIMATE_FULL)
		check = GB_GLOBAL_MARGIN * emax <= check_below;
	else
		check = spec->t_end > c.t_end && np >= 2 && ehalf > 0 && emax > 4 * ehalf;
	if (check && emax <= GB_HORIZON_ERROR) {
		k = check_spec_of(&c);
		rc = estimate_run(&k, ck, &pk, np, fine2, end2, &g->nfe, err);
		if (rc != GB_OK)
			goto out;
		state_diffs(fine, fine2, x_end != NULL ? end : NULL, end2, np, 1, d2);
		for (n = 0; n <= np; n++) {
			g->check = fmax(g->check, d2[n]);
			d[n] += d2[n];
		}
		g->checked = 1;
		g->check_method = k.method;
		g->check_rtol = k.ode.rtol;
		error_stats(d, np, x_end != NULL, &emax, &ehalf, &first);
	}
	if (first > 0 && first <= np) {
		g->horizon = (double)first * T;
		g->horizon_kind = GB_HORIZON_AT;
	} else if (first > np) {
		g->horizon = spec->t_end;
		g->horizon_kind = GB_HORIZON_BEFORE;
	}
	g->done = kind;
	g->prefix = emax;
	g->t_prefix = c.t_end;
	g->value = GB_GLOBAL_MARGIN * emax;
	if (kind == GB_ESTIMATE_PREFIX && spec->t_end > g->t_prefix) {
		g->value = GB_GLOBAL_MARGIN * emax * spec->t_end / g->t_prefix;
		if (np >= 2 && ehalf > 0 && emax > 4 * ehalf) {
			double dt = g->t_prefix - (double)(np / 2) * T;

			g->exponential = 1;
			g->rate = log(emax / ehalf) / dt;
			if (g->horizon_kind == GB_HORIZON_NONE) {
				g->horizon = g->t_prefix + log(GB_HORIZON_ERROR / emax) / g->rate;
				g->horizon_kind = GB_HORIZON_EXTRAPOLATED;
			}
			g->value = GB_GLOBAL_MARGIN * emax *
				   exp(fmin(700, g->rate * (spec->t_end - g->t_prefix)));
		}
	}
out:
	g->wall_s = now_s() - t0;
	free(fine);
	free(fine2);
	free(d);
	return rc;
}

/*
 * Sections compared by the estimate: all of them (FULL, or a run of at most 4 T, whose
 * end state is then compared too), or max(4 T, t_end / 4); -1 for no estimate.
 */
static long estimate_sections(const gb_simulate_spec *spec, int kind)
{
	double T = gb_model_period(&spec->model);
	long N = (long)floor(spec->t_end / T * (1 + 1e-12));

	if (kind == GB_ESTIMATE_NONE)
		return -1;
	if (kind == GB_ESTIMATE_FULL || N <= 4)
		return N;
	return (long)fmin((double)N, fmax(4.0, ceil(0.25 * (double)N)));
}

static gb_status run_with_estimate(const gb_simulate_spec *spec, sim_ck *ck,
				   gb_progress_fn progress, void *ctx, double lo, double span,
				   double check_below, gb_simulate_result *res, gb_error *err)
{
	long np = estimate_sections(spec, spec->estimate);
	double w_main = np >= 0 ? 0.6 : 1.0, T = gb_model_period(&spec->model);
	prog_map pm = { progress, ctx, lo, span * w_main, NULL };
	double *probe = NULL;
	gb_status rc;

	if (np >= 0) {
		probe = malloc(3 * ((size_t)np + 1) * sizeof *probe);
		if (probe == NULL)
			return gb_error_set(err, GB_ENOMEM, "", "out of memory for the error estimate");
	}
	rc = integrate(spec, ck, &pm, np, probe, res, err);
	if (rc == GB_OK && np >= 0) {
		prog_map pc = { progress, ctx, lo + span * w_main, span * (1 - w_main),
				"error estimate" };
		int to_end = (double)np * T < spec->t_end * (1 - 1e-12) &&
			     (spec->estimate == GB_ESTIMATE_FULL || np <= 4);

		rc = estimate(spec, ck, spec->estimate, probe, np,
			      to_end ? res->x + 3 * (res->n - 1) : NULL, check_below, &pc,
			      &res->global, err);
		if (rc != GB_OK)
			gb_simulate_result_clear(res);
	}
	free(probe);
	return rc;
}

/*
 * The spectrum of the kept run from its samples, which are then freed. Their spacing is
 * the one integrate used: (t_end - transient) / (n - 1) with t_end as snapped onto a
 * section time, which the trajectory's first and last sample times hold exactly.
 */
static gb_status make_spectrum(const gb_simulate_spec *spec, gb_simulate_result *res,
			       gb_error *err)
{
	const gb_simulate_spectrum *q = &spec->spectrum;
	double T = gb_model_period(&spec->model), dt;
	gb_spectrum_opts o;
	gb_status rc;

	if (q->samples == 0)
		return GB_OK;
	if (spec->stage != NULL)
		spec->stage("spectrum", -1, spec->stage_ctx);
	dt = (res->t[res->n - 1] - res->t[0]) / (double)(res->spectrum_n - 1);
	o.segments = q->segments;
	o.overlap = q->overlap;
	o.f_force = 1 / T;
	o.harmonic_bins = GB_SPECTRUM_HARMONIC_BINS;
	o.flat_lo = 0;
	o.flat_hi = GB_SPECTRUM_FLAT_HARMONICS / T;
	o.max_bins = q->max_bins;
	rc = gb_spectrum_run(res->spectrum_x, res->spectrum_n, dt, &o, &res->spectrum, err);
	free(res->spectrum_x);
	res->spectrum_x = NULL;
	if (rc != GB_OK) {
		gb_simulate_result_clear(res);
		return rc;
	}
	res->has_spectrum = 1;
	return GB_OK;
}

/*
 * The pick, from `gimbal bench integrators --methods dop853,rk8pd,taylor --cases
 * periodic,chaotic` (CPU time of the thread, median of 3-5 runs, machine shared with
 * other jobs; 2026-12-17, after the series took the momentum form): dop853's time over
 * taylor's at equal error (log-log interpolation of dop853's curve),
 *   periodic (20 T): 1.36 at error 1.3e-4, 1.51 at 6e-6, 1.47 at 6e-7, 1.94 at 3.7e-8,
 *                    2.14 at 5.7e-9, 2.21 at 1.6e-9, 2.51 at 1.7e-10, 2.56 at 4.5e-11;
 *                    at 3.9e-3 the two are even (taylor 0.70 ms at 3.9e-3, dop853 0.75 ms
 *                    at 2.2e-3);
 *   chaotic (2 T):   1.12 at 5.6e-2, 1.42 at 5e-3, 1.76 at 3.6e-4, 1.79 at 3.9e-5,
 *                    1.73 at 6.2e-6, 1.91 at 1.8e-7, 1.50 at 3e-8, 1.69 at 3.5e-9,
 *                    1.42 at 1e-9, 3.54 at 1.1e-10.
 * So taylor from 1e-3 down; above 1e-3 the curves are within their scatter of each other
 * and the loosest targets (to 0.1) are off them: dop853, the method picked before.
 *
 * The start tolerance (GB_SIMULATE_START_RATIO), measured 2026-12-25 against dop853 at
 * rtol 1e-13 on the section points (the bench's cases, from (1, 3, 0)): taylor's error
 * over its rtol is 0.4-4.2 on the periodic case (gamma 2.7, 20 T; 0.2-3.2 at 2.9) but
 * 18-97 on the chaotic one (2.6, 2 T: exp(lambda t) amplifies the local errors), so the
 * former start rtol = target / 10 overshot the request there on its first run (errors of
 * 2-10 targets: 2 or 3 runs for every target of 1e-6 .. 1e-9). At target / 100 the first
 * run meets 1e-6 .. 1e-8 on the chaotic case (achieved 0.18-0.35 of the target) and 1e-6
 * .. 1e-11 on the periodic ones (0.01-0.17); the chaotic 1e-9 still takes a second run
 * (its check run, dop853 at 1e-13, is itself only good to some 1e-10 there), and nothing
 * below 1e-10 is verifiable on it. The price on a periodic run is the tighter first
 * run and its companion (some 1.2-1.5x the work of a run at target / 10), against
 * the 2-3 runs the chaotic case took.
 */
const gb_stepper_type *gb_simulate_pick(double target_error)
{
	return target_error <= GB_SIMULATE_TAYLOR_MAX_ERROR ? &gb_stepper_taylor
							    : &gb_stepper_dop853;
}

static gb_status simulate_run(const gb_simulate_spec *spec, sim_ck *ck,
			       gb_progress_fn progress, void *ctx, gb_simulate_result *res,
			       gb_error *err);

gb_status gb_simulate_run(const gb_simulate_spec *spec, gb_progress_fn progress, void *ctx,
			  gb_simulate_result *res, gb_error *err)
{
	sim_ck ck;
	gb_status rc;

	memset(&ck, 0, sizeof ck);
	ck.top = spec;
	if (spec->resume != NULL && (spec->resume->nruns < 1 ||
				     spec->resume->nruns > GB_SIM_RUNS_MAX ||
				     spec->resume->runs == NULL)) {
		memset(res, 0, sizeof *res);
		return gb_error_set(err, GB_EINVAL, "resume", "the state to resume from does "
				    "not fit this run");
	}
	rc = simulate_run(spec, spec->save != NULL || spec->resume != NULL ? &ck : NULL,
			  progress, ctx, res, err);
	sim_ck_clear(&ck);
	return rc;
}

static gb_status simulate_run(const gb_simulate_spec *spec, sim_ck *ck,
			       gb_progress_fn progress, void *ctx, gb_simulate_result *res,
			       gb_error *err)
{
	gb_simulate_spec s;
	double target = spec->target_error, t0 = now_s();
	unsigned long nfe_before = 0;
	int attempt;
	gb_status rc;

	memset(res, 0, sizeof *res);
	if (!(target >= 0) || !isfinite(target) || (target > 0 && (target < 1e-13 ||
						     target > 0.1)))
		return gb_error_set(err, GB_EINVAL, "integrator/error",
				    "the requested error must be in [1e-13, 0.1]");
	if (spec->estimate < GB_ESTIMATE_NONE || spec->estimate > GB_ESTIMATE_FULL)
		return gb_error_set(err, GB_EINVAL, "integrator/estimate", "unknown estimate kind");
	s = *spec;
	if (target == 0) {
		rc = check_spec(&s, err);
		if (rc != GB_OK)
			return rc;
		rc = run_with_estimate(&s, ck, progress, ctx, 0, 1, INFINITY, res, err);
		if (rc == GB_OK)
			rc = make_spectrum(&s, res, err);
		res->nfe_total = res->stats.nfe + res->global.nfe;
		res->wall_total = now_s() - t0;
		return rc;
	}
	s.method = gb_simulate_pick(target);
	s.estimate = GB_ESTIMATE_FULL;
	s.ode.rtol = fmax(1e-13, target / GB_SIMULATE_START_RATIO);
	s.ode.atol = s.ode.rtol / 100;
	s.ode.h = 0;
	rc = check_spec(&s, err);
	if (rc != GB_OK)
		return rc;
	for (attempt = 1;; attempt++) {
		double lo = 1 - pow(0.5, attempt - 1), span = attempt == 4 ? 1 - lo : pow(0.5, attempt);
		double est;

		rc = run_with_estimate(&s, ck, progress, ctx, lo, span, target, res, err);
		if (rc != GB_OK)
			return rc;
		res->attempts = attempt;
		nfe_before += res->stats.nfe + res->global.nfe;
		res->nfe_total = nfe_before;
		res->wall_total = now_s() - t0;
		est = res->global.value;
		res->target_met = res->global.checked && est <= target;
		/* Met; or chaos: the run outlives twice its predictability horizon, which a
		 * 100-fold tighter tolerance moves out by only ln(100) / lambda; or out of
		 * tolerance or runs. */
		res->unmet = res->target_met ? GB_UNMET_NONE
			     : res->global.horizon < 0.5 * s.t_end ? GB_UNMET_HORIZON
			     : s.ode.rtol <= 1e-13 ? GB_UNMET_TOLERANCE
			     : attempt == 4 ? GB_UNMET_ATTEMPTS : GB_UNMET_NONE;
		if (res->target_met || res->unmet != GB_UNMET_NONE) {
			rc = make_spectrum(&s, res, err);
			if (rc == GB_OK)
				res->wall_total = now_s() - t0;
			return rc;
		}
		/* the error scales about like rtol (both methods): aim at a third of the target */
		s.ode.rtol = fmax(1e-13, s.ode.rtol * fmax(0.01, target / (3 * est)));
		s.ode.atol = s.ode.rtol / 100;
		gb_simulate_result_clear(res);
	}
}
