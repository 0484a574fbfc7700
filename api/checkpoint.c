/*
 * checkpoint.c: the byte forms of the states that long single-task jobs keep while they
 * run (api.h, gb_task_sink.checkpoint), so that the attempt after a crash or a kill goes
 * on from the last one instead of from zero:
 *
 *   - an ihb job's continuation on the shooting equations (core/continuation.h's
 *     gb_cont_snap: the branches so far, their points with tangents, multipliers and
 *     monodromy, the bifurcations, the step size and the counters), taken at the start of
 *     a step along a branch; what comes before the continuation (the solution and its
 *     orbit, a tenth of the work or less) is computed again, the same bits;
 *   - an ihb job's continuation on the IHB equations (core/ihb.h's gb_ihb_cont_snap: the
 *     side under way with its current coefficients and tangent, the finished side, the
 *     bifurcations and counters), the same way;
 *   - a simulate run (core/simulate.h's gb_sim_snap: the outputs of the integrations
 *     that finished, and the one under way at a section time with its output so far and
 *     its driver), saved by the restorable methods (rk4, dopri5, dop853, taylor) only.
 *
 * Format: as wire.c's, the raw bytes of the C structs (exact, cheap, valid for this build
 * only), after a header (magic, what the state is of, the sizes of the structs), with
 * every count checked against the bytes left and the spec before anything is allocated.
 * The store keys a checkpoint by the job's id, which hashes the canonical spec and the
 * core version, so a state is never offered to another job; bytes that still do not fit
 * (another build, a corrupt row) are refused and the task runs from its start.
 *
 * Cost: a save is an encode (memcpy of the state: 0.6 KB a continuation point) and the
 * store's commit; the api saves at most every checkpoint_every_s seconds of the task.
 */
#include "api/checkpoint.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define GB_CKPT_MAGIC 0x4b434247u     /* "GBCK" little-endian */

static double gb_ckpt_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void gb_ckpt_header_put(gb_wire *w, uint32_t tag, uint32_t size_a, uint32_t size_b)
{
	uint32_t h[4] = { GB_CKPT_MAGIC, tag, size_a, size_b };

	gb_wire_put(w, h, sizeof h);
}

int gb_ckpt_header_get(gb_wire_rd *r, uint32_t tag, uint32_t size_a, uint32_t size_b)
{
	uint32_t h[4];

	return gb_wire_get(r, h, sizeof h) == 0 && h[0] == GB_CKPT_MAGIC && h[1] == tag &&
	       h[2] == size_a && h[3] == size_b ? 0 : -1;
}

int gb_ckpt_due(gb_ckpt_clock *c)
{
	double now;

	if (!(c->every > 0))
		return 0;
	now = gb_ckpt_now();
	if (now - c->last < c->every)
		return 0;
	c->last = now;
	return 1;
}

void gb_ckpt_clock_start(gb_ckpt_clock *c, double every)
{
	c->every = every;
	c->last = gb_ckpt_now();
	c->saves = 0;
}

/* The save hooks' end: an encoded state w to the sink (counted), then w cleared. */
static void gb_ckpt_keep(gb_progress_fn rp, void *rctx, gb_ckpt_clock *c, gb_wire *w)
{
	if (!w->failed) {
		gb_report_checkpoint(rp, rctx, w->s, w->len);
		c->saves++;
	}
	gb_wire_clear(w);
}

/* ---- the continuation ----------------------------------------------------------- */

/* The points of branch k that a snapshot holds. */
static int gb_ckpt_cont_npts(const gb_cont_snap *sn, int k)
{
	if (sn->stage == GB_CONT_SNAP_SWITCH && k == sn->res->nbranch - 1)
		return sn->n + 1;
	return sn->res->br[k].n;
}

static void gb_ckpt_cont_encode(const gb_cont_snap *sn, gb_wire *w)
{
	const gb_cont_result *r = sn->res;
	int32_t ints[8] = { sn->stage, sn->bif_k, sn->n, sn->nd, sn->ed, sn->b1, r->nbranch,
			    r->nbif };
	int k;

	gb_ckpt_header_put(w, GB_CKPT_CONT, sizeof(gb_cont_point), sizeof(gb_cont_bif));
	gb_wire_put(w, ints, sizeof ints);
	gb_wire_put(w, &sn->ds, sizeof sn->ds);
	gb_wire_put(w, &sn->half_max, sizeof sn->half_max);
	gb_wire_put(w, &sn->done, sizeof sn->done);
	gb_wire_put(w, &sn->budget, sizeof sn->budget);
	gb_wire_put(w, &r->dropped, sizeof r->dropped);
	gb_wire_put(w, &r->maps, sizeof r->maps);
	gb_wire_put(w, &r->stats, sizeof r->stats);
	gb_wire_put(w, r->bif, (size_t)r->nbif * sizeof *r->bif);
	for (k = 0; k < r->nbranch; k++) {
		const gb_cont_branch *b = &r->br[k];
		int32_t bi[6] = { b->q, b->parent, b->n, b->end[0], b->end[1],
				  gb_ckpt_cont_npts(sn, k) };

		gb_wire_put(w, bi, sizeof bi);
		gb_wire_put(w, &b->winding, sizeof b->winding);
		gb_wire_put(w, b->pt, (size_t)bi[5] * sizeof *b->pt);
	}
	if (sn->stage != GB_CONT_SNAP_SWITCH)
		gb_wire_put(w, sn->buf, (size_t)sn->n * sizeof *sn->buf);
	if (sn->stage == GB_CONT_SNAP_UP)
		gb_wire_put(w, sn->dn, (size_t)sn->nd * sizeof *sn->dn);
}

/* n points of r into a new array of cap (>= n) points; NULL on a short read or ENOMEM. */
static gb_cont_point *gb_ckpt_points(gb_wire_rd *r, int n, int cap)
{
	gb_cont_point *p;

	if (n < 0 || cap < n || cap < 1 || !gb_wire_has(r, (size_t)n, sizeof *p))
		return NULL;
	p = calloc((size_t)cap, sizeof *p);
	if (p != NULL && gb_wire_get(r, p, (size_t)n * sizeof *p) != 0) {
		free(p);
		p = NULL;
	}
	return p;
}

/* The snapshot in bytes into k (its arrays k's); 0, or -1 for bytes that are not one of
 * a continuation of s (core checks the rest: gb_cont_run refuses a state that does not
 * fit with EINVAL at "resume"). */
static int gb_ckpt_cont_decode(const void *bytes, size_t len, const gb_cont_spec *s,
			       gb_ckpt_cont *k)
{
	gb_wire_rd r = { bytes, len, 0, 0 };
	gb_cont_snap *sn = &k->snap;
	gb_cont_result *res = &k->res;
	int32_t ints[8];
	int b;

	memset(sn, 0, sizeof *sn);
	sn->res = res;
	if (gb_ckpt_header_get(&r, GB_CKPT_CONT, sizeof(gb_cont_point), sizeof(gb_cont_bif)) ||
	    gb_wire_get(&r, ints, sizeof ints) != 0)
		return -1;
	sn->stage = ints[0];
	sn->bif_k = ints[1];
	sn->n = ints[2];
	sn->nd = ints[3];
	sn->ed = ints[4];
	sn->b1 = ints[5];
	res->nbranch = ints[6];
	res->nbif = ints[7];
	if (sn->stage < GB_CONT_SNAP_DOWN || sn->stage > GB_CONT_SNAP_SWITCH ||
	    res->nbranch < 1 || res->nbranch > GB_CONT_BRANCH_MAX || res->nbif < 0 ||
	    res->nbif > GB_CONT_BIF_MAX || sn->n < 1 || sn->n > s->max_points)
		return -1;
	if (gb_wire_get(&r, &sn->ds, sizeof sn->ds) || gb_wire_get(&r, &sn->half_max,
	    sizeof sn->half_max) || gb_wire_get(&r, &sn->done, sizeof sn->done) ||
	    gb_wire_get(&r, &sn->budget, sizeof sn->budget) ||
	    gb_wire_get(&r, &res->dropped, sizeof res->dropped) ||
	    gb_wire_get(&r, &res->maps, sizeof res->maps) ||
	    gb_wire_get(&r, &res->stats, sizeof res->stats) ||
	    gb_wire_get(&r, res->bif, (size_t)res->nbif * sizeof *res->bif))
		return -1;
	for (b = 0; b < res->nbranch; b++) {
		gb_cont_branch *br = &res->br[b];
		int32_t bi[6];
		int cap;

		if (gb_wire_get(&r, bi, sizeof bi) != 0 ||
		    gb_wire_get(&r, &br->winding, sizeof br->winding) != 0)
			return -1;
		br->q = bi[0];
		br->parent = bi[1];
		br->n = bi[2];
		br->end[0] = bi[3];
		br->end[1] = bi[4];
		cap = b == 0 ? 2 * s->max_points - 1 : s->max_points;
		if (bi[5] < 0 || bi[5] > cap)
			return -1;
		if (bi[5] > 0 && (br->pt = gb_ckpt_points(&r, bi[5], bi[5])) == NULL)
			return -1;
	}
	if (sn->stage == GB_CONT_SNAP_SWITCH) {
		gb_cont_branch *last = &res->br[res->nbranch - 1];

		if (last->pt == NULL)
			return -1;
		sn->buf = last->pt + 1;
	} else {
		sn->buf = k->buf = gb_ckpt_points(&r, sn->n, sn->n);
		if (sn->buf == NULL)
			return -1;
	}
	if (sn->stage == GB_CONT_SNAP_UP) {
		if (sn->nd < 1 || sn->nd > s->max_points)
			return -1;
		sn->dn = k->dn = gb_ckpt_points(&r, sn->nd, sn->nd);
		if (sn->dn == NULL)
			return -1;
	}
	return r.at == len ? 0 : -1;
}

/* gb_cont_spec.save: the state as bytes to the sink, when a save is due. */
static void gb_ckpt_cont_save(const gb_cont_snap *sn, void *ctx)
{
	gb_ckpt_cont *k = ctx;
	gb_wire w;

	if (!gb_ckpt_due(&k->clock))
		return;
	gb_wire_init(&w);
	gb_ckpt_cont_encode(sn, &w);
	gb_ckpt_keep(k->rp, k->rctx, &k->clock, &w);
}

void gb_ckpt_cont_init(gb_ckpt_cont *k, gb_cont_spec *s, gb_progress_fn rp, void *rctx)
{
	size_t len;
	const void *bytes;

	memset(k, 0, sizeof *k);
	k->rp = rp;
	k->rctx = rctx;
	gb_ckpt_clock_start(&k->clock, gb_report_ckpt_every(rp, rctx));
	if (k->clock.every > 0) {
		s->save = gb_ckpt_cont_save;
		s->save_ctx = k;
	}
	bytes = gb_report_resume(rp, rctx, &len);
	if (bytes == NULL)
		return;
	if (gb_ckpt_cont_decode(bytes, len, s, k) == 0) {
		s->resume = &k->snap;
		k->resumed = 1;
	} else {
		gb_ckpt_cont_clear(k);
		k->rp = rp;
		k->rctx = rctx;
		gb_ckpt_clock_start(&k->clock, gb_report_ckpt_every(rp, rctx));
		gb_report_note(rp, rctx, "its checkpoint (%zu bytes) is not one of this job's "
			       "continuation: it runs from the start", len);
	}
}

void gb_ckpt_cont_resumed(gb_ckpt_cont *k, const gb_error *err, gb_status rc)
{
	if (!k->resumed)
		return;
	if (rc == GB_EINVAL && strcmp(err->field, "resume") == 0)
		gb_report_note(k->rp, k->rctx, "its checkpoint does not fit this job's "
			       "continuation: it runs from the start");
	else
		gb_report_note(k->rp, k->rctx, "resumed from a checkpoint: %ld points and %lu "
			       "flows of the continuation made by an earlier attempt",
			       k->snap.done, k->res.maps);
}

void gb_ckpt_cont_clear(gb_ckpt_cont *k)
{
	gb_cont_result_clear(&k->res);
	free(k->buf);
	free(k->dn);
	memset(k, 0, sizeof *k);
}

/* ---- the simulate run --------------------------------------------------------------- */

static void gb_ckpt_sim_encode(const gb_sim_snap *sn, gb_wire *w)
{
	int32_t nruns = sn->nruns;
	int i;

	gb_ckpt_header_put(w, GB_CKPT_SIM, sizeof(gb_sim_run), sizeof(gb_simulate_result));
	gb_wire_put(w, &nruns, sizeof nruns);
	for (i = 0; i < sn->nruns; i++) {
		const gb_sim_run *r = &sn->runs[i];

		gb_wire_put(w, r, sizeof *r);
		gb_wire_put(w, r->res.t, r->res.n * sizeof(double));
		gb_wire_put(w, r->res.x, 3 * r->res.n * sizeof(double));
		gb_wire_put(w, r->res.section_t, r->res.n_section * sizeof(double));
		gb_wire_put(w, r->res.section_x, 3 * r->res.n_section * sizeof(double));
		gb_wire_put(w, r->res.spectrum_x, r->res.spectrum_n * sizeof(double));
		gb_wire_put(w, r->probe, 3 * (size_t)r->nprobe * sizeof(double));
	}
}

/* n doubles of r into *out (malloc'd; NULL for n = 0); -1 on a short read or ENOMEM. */
static int gb_ckpt_doubles(gb_wire_rd *r, size_t n, double **out)
{
	*out = NULL;
	if (n == 0)
		return 0;
	if (!gb_wire_has(r, n, sizeof(double)) || (*out = malloc(n * sizeof **out)) == NULL)
		return -1;
	return gb_wire_get(r, *out, n * sizeof **out);
}

static void gb_ckpt_sim_runs_free(gb_sim_run *runs, int n)
{
	int i;

	for (i = 0; runs != NULL && i < n; i++) {
		free(runs[i].res.t);
		free(runs[i].res.x);
		free(runs[i].res.section_t);
		free(runs[i].res.section_x);
		free(runs[i].res.spectrum_x);
		free(runs[i].probe);
	}
	free(runs);
}

/* The bytes into k's runs; 0, or -1 for bytes that are not a simulate run's state (core
 * checks each integration against the run's own: EINVAL at "resume"). */
static int gb_ckpt_sim_decode(const void *bytes, size_t len, gb_ckpt_sim *k)
{
	gb_wire_rd r = { bytes, len, 0, 0 };
	int32_t nruns;
	int i;

	if (gb_ckpt_header_get(&r, GB_CKPT_SIM, sizeof(gb_sim_run),
			       sizeof(gb_simulate_result)) != 0 ||
	    gb_wire_get(&r, &nruns, sizeof nruns) != 0 || nruns < 1 ||
	    nruns > GB_SIM_RUNS_MAX || !gb_wire_has(&r, (size_t)nruns, sizeof(gb_sim_run)))
		return -1;
	k->runs = calloc((size_t)nruns, sizeof *k->runs);
	if (k->runs == NULL)
		return -1;
	k->nruns = nruns;
	for (i = 0; i < nruns; i++) {
		gb_sim_run *u = &k->runs[i];
		gb_simulate_result *res = &u->res;

		if (gb_wire_get(&r, u, sizeof *u) != 0)
			return -1;
		/* the pointers of the raw bytes are meaningless: none until read */
		res->t = res->x = res->section_t = res->section_x = res->spectrum_x = NULL;
		memset(&res->spectrum, 0, sizeof res->spectrum);
		res->has_spectrum = 0;
		res->method = NULL;
		res->global.check_method = NULL;
		u->probe = NULL;
		u->method[sizeof u->method - 1] = '\0';
		if (res->n > u->cap_points || res->n_section > u->cap_section ||
		    res->spectrum_n > u->cap_spectrum || u->nprobe < 0 ||
		    u->nprobe > u->cap_probe ||
		    gb_ckpt_doubles(&r, res->n, &res->t) ||
		    gb_ckpt_doubles(&r, 3 * res->n, &res->x) ||
		    gb_ckpt_doubles(&r, res->n_section, &res->section_t) ||
		    gb_ckpt_doubles(&r, 3 * res->n_section, &res->section_x) ||
		    gb_ckpt_doubles(&r, res->spectrum_n, &res->spectrum_x) ||
		    gb_ckpt_doubles(&r, 3 * (size_t)u->nprobe, &u->probe))
			return -1;
	}
	k->snap.nruns = nruns;
	k->snap.runs = k->runs;
	return r.at == len ? 0 : -1;
}

/* gb_simulate_spec.save: the state as bytes to the sink, when a save is due. */
static void gb_ckpt_sim_save(const gb_sim_snap *sn, void *ctx)
{
	gb_ckpt_sim *k = ctx;
	gb_wire w;

	if (!gb_ckpt_due(&k->clock))
		return;
	gb_wire_init(&w);
	gb_ckpt_sim_encode(sn, &w);
	gb_ckpt_keep(k->rp, k->rctx, &k->clock, &w);
}

void gb_ckpt_sim_init(gb_ckpt_sim *k, gb_simulate_spec *s, gb_progress_fn rp, void *rctx)
{
	size_t len;
	const void *bytes;

	memset(k, 0, sizeof *k);
	k->rp = rp;
	k->rctx = rctx;
	gb_ckpt_clock_start(&k->clock, gb_report_ckpt_every(rp, rctx));
	if (k->clock.every > 0) {
		s->save = gb_ckpt_sim_save;
		s->save_ctx = k;
	}
	bytes = gb_report_resume(rp, rctx, &len);
	if (bytes == NULL)
		return;
	if (gb_ckpt_sim_decode(bytes, len, k) == 0) {
		s->resume = &k->snap;
		k->resumed = 1;
		return;
	}
	gb_ckpt_sim_runs_free(k->runs, k->nruns);
	k->runs = NULL;
	k->nruns = 0;
	gb_report_note(rp, rctx, "its checkpoint (%zu bytes) is not one of this job's run: it "
		       "runs from the start", len);
}

void gb_ckpt_sim_resumed(gb_ckpt_sim *k, const gb_error *err, gb_status rc)
{
	const gb_sim_run *u;
	unsigned long nfe = 0;
	int i;

	if (!k->resumed)
		return;
	if (rc == GB_EINVAL && strcmp(err->field, "resume") == 0) {
		gb_report_note(k->rp, k->rctx, "its checkpoint does not fit this job's run: it "
			       "runs from the start");
		return;
	}
	for (i = 0; i < k->nruns; i++) {
		u = &k->runs[i];
		nfe += u->finished ? u->res.stats.nfe : u->drv.stats.nfe;
	}
	u = &k->runs[k->nruns - 1];
	gb_report_note(k->rp, k->rctx, "resumed from a checkpoint: %d integrations (%lu RHS "
		       "evaluations) made by an earlier attempt, the last at tau %.17g",
		       k->nruns, nfe, u->finished ? u->t_end : u->drv.t);
}

void gb_ckpt_sim_clear(gb_ckpt_sim *k)
{
	gb_ckpt_sim_runs_free(k->runs, k->nruns);
	memset(k, 0, sizeof *k);
}

/* ---- the continuation on the IHB equations ----------------------------------------- */

static void gb_ckpt_ihbc_encode(const gb_ihb_cont_snap *sn, gb_wire *w)
{
	const gb_cont_result *r = sn->res;
	int32_t ints[6] = { sn->side, sn->np, sn->n0, sn->e0, sn->done, r->nbif };
	uint64_t n = sn->n;

	gb_ckpt_header_put(w, GB_CKPT_IHBC, sizeof(gb_cont_point), sizeof(gb_cont_bif));
	gb_wire_put(w, ints, sizeof ints);
	gb_wire_put(w, &n, sizeof n);
	gb_wire_put(w, &sn->ds, sizeof sn->ds);
	gb_wire_put(w, &r->dropped, sizeof r->dropped);
	gb_wire_put(w, &r->maps, sizeof r->maps);
	gb_wire_put(w, &r->stats, sizeof r->stats);
	gb_wire_put(w, r->bif, (size_t)r->nbif * sizeof *r->bif);
	gb_wire_put(w, sn->bside, (size_t)r->nbif * sizeof *sn->bside);
	gb_wire_put(w, sn->pts, (size_t)sn->np * sizeof *sn->pts);
	if (sn->side == 1)
		gb_wire_put(w, sn->p0, (size_t)sn->n0 * sizeof *sn->p0);
	gb_wire_put(w, sn->y, sn->n * sizeof *sn->y);
	gb_wire_put(w, sn->t, sn->n * sizeof *sn->t);
}

static int gb_ckpt_ihbc_decode(const void *bytes, size_t len, const gb_ihb_cont_spec *s,
			       gb_ckpt_ihbc *k)
{
	gb_wire_rd r = { bytes, len, 0, 0 };
	gb_ihb_cont_snap *sn = &k->snap;
	gb_cont_result *res = &k->res;
	int32_t ints[6];
	uint64_t n;

	memset(sn, 0, sizeof *sn);
	sn->res = res;
	sn->bside = k->bside;
	if (gb_ckpt_header_get(&r, GB_CKPT_IHBC, sizeof(gb_cont_point), sizeof(gb_cont_bif)) ||
	    gb_wire_get(&r, ints, sizeof ints) != 0 || gb_wire_get(&r, &n, sizeof n) != 0)
		return -1;
	sn->side = ints[0];
	sn->np = ints[1];
	sn->n0 = ints[2];
	sn->e0 = ints[3];
	sn->done = ints[4];
	res->nbif = ints[5];
	sn->n = (size_t)n;
	if ((sn->side != 0 && sn->side != 1) || sn->np < 1 || sn->np > s->max_points ||
	    res->nbif < 0 || res->nbif > GB_CONT_BIF_MAX ||
	    n != 2 * (uint64_t)(2 * s->N + 1) + 1 ||
	    (sn->side == 1 && (sn->n0 < 1 || sn->n0 > s->max_points)))
		return -1;
	if (gb_wire_get(&r, &sn->ds, sizeof sn->ds) ||
	    gb_wire_get(&r, &res->dropped, sizeof res->dropped) ||
	    gb_wire_get(&r, &res->maps, sizeof res->maps) ||
	    gb_wire_get(&r, &res->stats, sizeof res->stats) ||
	    gb_wire_get(&r, res->bif, (size_t)res->nbif * sizeof *res->bif) ||
	    gb_wire_get(&r, k->bside, (size_t)res->nbif * sizeof *k->bside))
		return -1;
	sn->pts = k->pts = gb_ckpt_points(&r, sn->np, sn->np);
	if (sn->pts == NULL)
		return -1;
	if (sn->side == 1 && (sn->p0 = k->p0 = gb_ckpt_points(&r, sn->n0, sn->n0)) == NULL)
		return -1;
	if (gb_ckpt_doubles(&r, sn->n, &k->y) || gb_ckpt_doubles(&r, sn->n, &k->t))
		return -1;
	sn->y = k->y;
	sn->t = k->t;
	return r.at == len ? 0 : -1;
}

static void gb_ckpt_ihbc_save(const gb_ihb_cont_snap *sn, void *ctx)
{
	gb_ckpt_ihbc *k = ctx;
	gb_wire w;

	if (!gb_ckpt_due(&k->clock))
		return;
	gb_wire_init(&w);
	gb_ckpt_ihbc_encode(sn, &w);
	gb_ckpt_keep(k->rp, k->rctx, &k->clock, &w);
}

void gb_ckpt_ihbc_init(gb_ckpt_ihbc *k, gb_ihb_cont_spec *s, gb_progress_fn rp, void *rctx)
{
	size_t len;
	const void *bytes;

	memset(k, 0, sizeof *k);
	k->rp = rp;
	k->rctx = rctx;
	gb_ckpt_clock_start(&k->clock, gb_report_ckpt_every(rp, rctx));
	if (k->clock.every > 0) {
		s->save = gb_ckpt_ihbc_save;
		s->save_ctx = k;
	}
	bytes = gb_report_resume(rp, rctx, &len);
	if (bytes == NULL)
		return;
	if (gb_ckpt_ihbc_decode(bytes, len, s, k) == 0) {
		s->resume = &k->snap;
		k->resumed = 1;
		return;
	}
	free(k->pts);
	free(k->p0);
	free(k->y);
	free(k->t);
	k->pts = k->p0 = NULL;
	k->y = k->t = NULL;
	gb_report_note(rp, rctx, "its checkpoint (%zu bytes) is not one of this job's "
		       "continuation: it runs from the start", len);
}

void gb_ckpt_ihbc_resumed(gb_ckpt_ihbc *k, const gb_error *err, gb_status rc)
{
	if (!k->resumed)
		return;
	if (rc == GB_EINVAL && strcmp(err->field, "resume") == 0)
		gb_report_note(k->rp, k->rctx, "its checkpoint does not fit this job's "
			       "continuation: it runs from the start");
	else
		gb_report_note(k->rp, k->rctx, "resumed from a checkpoint: %d steps and %lu "
			       "monodromies of the continuation on the ihb equations made by an "
			       "earlier attempt", k->snap.done, k->res.maps);
}

void gb_ckpt_ihbc_clear(gb_ckpt_ihbc *k)
{
	free(k->pts);
	free(k->p0);
	free(k->y);
	free(k->t);
	memset(k, 0, sizeof *k);
}
