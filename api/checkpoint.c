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
 *   - a simulate run (core/simulate.h's gb_sim_snap), see simulate_ckpt.c.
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
	if (!w.failed) {
		gb_report_checkpoint(k->rp, k->rctx, w.s, w.len);
		k->clock.saves++;
	}
	gb_wire_clear(&w);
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
