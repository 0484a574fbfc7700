/*
 * basin.c: basins of attraction by MICM and by direct integration (basin.h).
 *
 * Where the time goes: one period of integration per node (phase 1, and the lazy nodes
 * of phase 2) and some periods per settled cell (phase 3); the interpolated map itself is
 * a few hundred flops and eight lookups a step. Every integration goes through the
 * batched dop853 in calls of at most GB_BASIN_LANES (trajectories) or GB_BASIN_LANES * 2
 * (node images) lanes, with the progress callback between calls.
 *
 * Internal labels during the computation (only GB_BASIN_UNKNOWN and attractor indices
 * survive into the result):
 *   LBL_NONE  not reached yet        LBL_EXIT  needs true integration
 *   LBL_PEND  a settle task found a new attractor (declared by the reduce)
 *   LBL_DEFER an image round left the cell for a later round (the reduce restores its
 *             label from the round's oldlab)
 * In phase 2 a label >= 0 is a group of the interpolated map; after it, an attractor.
 */
#include "core/basin.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "core/section.h"
#include "core/shooting.h"

#define LBL_DEFER (-5)
#define LBL_NONE (-4)
#define LBL_PEND (-3)
#define LBL_EXIT (-2)

#define TWO_PI (2 * M_PI)
#define U_MAX 524288.0          /* |lattice coordinate| beyond which a sequence exits */
#define PERIOD_TOL 1e-6         /* period detection of true trajectories */
#define SAME_ORBIT 1e-5         /* two orbits' points this close are the same orbit */
#define FIXED_TOL 1e-9          /* closing defect of a periodic point Newton could not refine */
#define REC_FACTOR 10.0         /* capture radius of a recurrent set, in `capture`s */
#define REJECT_MAX 64           /* unstable orbits remembered */
#define SEEDS 64                /* direct: cells integrated first to find attractors */
#define BASIN_HITS 3            /* consecutive samples on cells of one basin that label */

/* A lazily made lattice node. */
typedef struct node_ent {
	uint64_t key;           /* packed indices + 1 (0: empty slot) */
	double D[3];            /* P(x) - x, beta unwrapped */
	int16_t label;          /* phase 2: a group's label by path marking, or LBL_NONE */
	uint8_t state;          /* 0 missing, 1 requested, 2 ready, 3 failed */
} node_ent;

typedef struct node_hash {
	node_ent *e;            /* cap slots, open addressing, linear probing */
	size_t cap;             /* a power of two */
	size_t n;               /* slots in use */
} node_hash;

/* A periodic group of the interpolated map. */
typedef struct group {
	int p;                  /* points of the cycle */
	long turns;             /* turns of beta over the cycle */
	double *pts;            /* 3 p states */
	int attr;               /* the attractor it settled on, or GB_BASIN_UNKNOWN */
	int ok;                 /* 1 when that attractor lies on the group */
} group;

/* A cell of a settle task that found an attractor not in the list. */
typedef struct pend {
	long cell;              /* grid index */
	int period;             /* 1..16, or 0 (recurrent) */
	long turns;             /* at a period: turns over it */
	int nh;                 /* samples in hist */
	double hist[3 * GB_BASIN_HIST];  /* the last section samples */
} pend;

/* How trajectories were decided (gb_basin_stats' by_* and periods_hist). */
typedef struct tally {
	long by_attractor, by_basin, by_image, by_period;
	long hist[GB_BASIN_PHIST];
} tally;

typedef struct task_out {
	pend *p;                /* pending cells, in cell order */
	size_t n, cap;
	long periods;           /* periods integrated */
	unsigned long steps;    /* accepted steps */
	tally t;                /* how its cells were decided */
} task_out;

/* One trajectory of true integration. */
typedef struct lane {
	long id;                /* which start */
	double x[3];            /* current section state (beta reduced into [-pi, pi]) */
	double off;             /* the whole turns 2 pi k taken out of x[1] by that
				 * reduction: added back to the samples kept, so the history's
				 * beta is unwrapped across rounds and the turns over a period
				 * that spans two rounds are counted (period 2 and up) */
	double hist[3 * GB_BASIN_HIST];  /* last samples, oldest first, beta unwrapped */
	int nh;                 /* samples held */
	long periods;           /* periods integrated */
	int last;               /* attractor of the last sample's capture, or -1 */
	int hits;               /* consecutive captures by `last` */
	int blast;              /* label of the basin cell of the last sample, or -1 */
	int bhits;              /* consecutive samples next to cells of that label */
	int how;                /* what decided it: 0 an attractor, 1 fixed cells, 2 a
				 * period, max_periods or a failure */
} lane;

/* Unstable orbits found by shooting, so that a second start on one costs nothing. */
typedef struct rejected {
	int p;
	double x[3];
} rejected;

struct gb_basin {
	gb_basin_spec s;        /* the spec, defaults filled */
	gb_batch_opts bo;       /* the batched stepper's options (true integration) */
	gb_batch_opts bo_img;   /* the same at the node images' tolerance (image_rtol) */
	gb_torque tq[2 * GB_BASIN_LANES]; /* s.torque once per lane of a batched call (the
				 * stepper takes one per lane; bo.torques points here) */
	long n[3];              /* counts */
	long N;                 /* cells */
	double o[3], h[3];      /* lattice origin and spacing */
	int per;                /* beta periodic */
	long P;                 /* lattice period in beta (n[1] - 1) when periodic */
	double *D;              /* 3 N node images of the grid (MICM) */
	uint8_t *dstate;        /* N states of those (as node_ent.state) */
	node_hash hash;         /* off-grid nodes */
	int16_t *label;         /* N labels */
	uint8_t *mark;          /* N: 1 settled, 2 queued for the current round */
	group *grp;             /* groups of phase 2 */
	size_t ngrp, capgrp;
	gb_basin_attractor attr[GB_BASIN_ATTR_MAX];
	int nattr;
	rejected rej[REJECT_MAX];
	int nrej;
	long *list;             /* cells of the current settle round */
	int16_t *oldlab;        /* their labels before it */
	size_t nlist;
	task_out *out;          /* one per settle task of the round */
	size_t nout;
	int mapped;             /* phase 2 done */
	int basin_hits;         /* MICM after the groups: samples may land on fixed cells */
	int image_round;        /* this round decides by node images only, defers the rest */
	int pre;                /* this round settles the cells around the attractors; the
				 * reduce then lists the first round (made by list_first) */
	long *first;            /* that list, made with the map (cancel is checked there) */
	size_t nfirst;
	long image_rounds;      /* image rounds run */
	unsigned long *img_steps; /* per image task: accepted steps (tasks write only theirs) */
	long *img_nodes;        /* per image task: nodes integrated */
	gb_basin_stats st;
};

static gb_status outs_make(gb_basin *b);
static gb_status image_range(const gb_basin *b, long c0, long c1, double *D, uint8_t *state,
			     unsigned long *steps, long *nodes, gb_progress_fn progress,
			     void *ctx, gb_error *err);

static double now_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

static void tally_add_t(tally *s, const tally *t)
{
	int k;

	s->by_attractor += t->by_attractor;
	s->by_basin += t->by_basin;
	s->by_image += t->by_image;
	s->by_period += t->by_period;
	for (k = 0; k < GB_BASIN_PHIST; k++)
		s->hist[k] += t->hist[k];
}

static void tally_add(gb_basin_stats *st, const tally *t)
{
	int k;

	st->by_attractor += t->by_attractor;
	st->by_basin += t->by_basin;
	st->by_image += t->by_image;
	st->by_period += t->by_period;
	for (k = 0; k < GB_BASIN_PHIST; k++)
		st->periods_hist[k] += t->hist[k];
}

/* Max-norm distance of two states, beta modulo 2 pi. */
static double dist_state(const double *a, const double *b)
{
	double d1 = fabs(a[0] - b[0]), d3 = fabs(a[2] - b[2]);
	double d2 = fabs(remainder(a[1] - b[1], TWO_PI));

	return fmax(d1, fmax(d2, d3));
}

/* The same in lattice units. */
static double dist_lat(const gb_basin *b, const double *a, const double *c)
{
	double d1 = fabs(a[0] - c[0]) / b->h[0], d3 = fabs(a[2] - c[2]) / b->h[2];
	double d2 = fabs(remainder(a[1] - c[1], TWO_PI)) / b->h[1];

	return fmax(d1, fmax(d2, d3));
}

/* ---- the lattice ---------------------------------------------------------------- */

/* Lattice coordinates of x, beta reduced modulo 2 pi (and the lattice period). */
static void lat_coords(const gb_basin *b, const double *x, double u[3])
{
	double t = x[1] - b->o[1];

	t -= TWO_PI * floor(t / TWO_PI);
	u[0] = (x[0] - b->o[0]) / b->h[0];
	u[1] = t / b->h[1];
	u[2] = (x[2] - b->o[2]) / b->h[2];
}

/* Wrap a beta index onto the periodic lattice. */
static long wrap_beta(const gb_basin *b, long i)
{
	if (!b->per)
		return i;
	i %= b->P;
	return i < 0 ? i + b->P : i;
}

/* The grid cell of lattice node (i0, i1, i2) (i1 wrapped), or -1 when off the grid. */
static long node_cell(const gb_basin *b, long i0, long i1, long i2)
{
	if (i0 < 0 || i0 >= b->n[0] || i1 < 0 || i1 >= b->n[1] || i2 < 0 || i2 >= b->n[2])
		return -1;
	return (i0 * b->n[1] + i1) * b->n[2] + i2;
}

static uint64_t node_key(long i0, long i1, long i2)
{
	const long off = 1L << 20;

	return (((uint64_t)(i0 + off) << 42) | ((uint64_t)(i1 + off) << 21) |
		(uint64_t)(i2 + off)) + 1;
}

static uint64_t mix(uint64_t k)
{
	k ^= k >> 33;
	k *= 0xff51afd7ed558ccdULL;
	k ^= k >> 33;
	return k;
}

static node_ent *hash_find(const node_hash *h, uint64_t key)
{
	size_t i;

	if (h->cap == 0)
		return NULL;
	for (i = mix(key) & (h->cap - 1);; i = (i + 1) & (h->cap - 1)) {
		if (h->e[i].key == key)
			return &h->e[i];
		if (h->e[i].key == 0)
			return NULL;
	}
}

/* The entry of key, made (missing, LBL_NONE) when absent; NULL when out of memory. */
static node_ent *hash_get(node_hash *h, uint64_t key)
{
	node_ent *e;
	size_t i;

	if (2 * (h->n + 1) > h->cap) {
		size_t cap = h->cap ? 2 * h->cap : 4096, j;
		node_ent *ne = calloc(cap, sizeof *ne);

		if (ne == NULL)
			return NULL;
		for (j = 0; j < h->cap; j++) {
			if (h->e[j].key == 0)
				continue;
			for (i = mix(h->e[j].key) & (cap - 1); ne[i].key != 0; i = (i + 1) & (cap - 1))
				;
			ne[i] = h->e[j];
		}
		free(h->e);
		h->e = ne;
		h->cap = cap;
	}
	e = hash_find(h, key);
	if (e != NULL)
		return e;
	for (i = mix(key) & (h->cap - 1); h->e[i].key != 0; i = (i + 1) & (h->cap - 1))
		;
	h->e[i].key = key;
	h->e[i].label = LBL_NONE;
	h->n++;
	return &h->e[i];
}

/* State of lattice node (i0, i1, i2). */
static void node_state(const gb_basin *b, const long i[3], double x[3])
{
	int a;

	for (a = 0; a < 3; a++)
		x[a] = b->o[a] + (double)i[a] * b->h[a];
}

void gb_basin_cell_state(const gb_basin *b, long c, double x[3])
{
	long i[3];

	i[2] = c % b->n[2];
	i[1] = (c / b->n[2]) % b->n[1];
	i[0] = c / (b->n[2] * b->n[1]);
	node_state(b, i, x);
}

/* ---- integration of many starts --------------------------------------------------- */

/*
 * One period from each of n states (beta as given) into D[3 i] = P(x) - x. A batch that
 * fails (a lane's step size underflowed) is redone lane by lane; ok[i] = 0 marks a lane
 * that failed on its own.
 */
static gb_status images_run(const gb_basin *b, const double (*x)[3], size_t n, double *D,
			    uint8_t *ok, unsigned long *steps, gb_error *err)
{
	gb_model *models = malloc(n * sizeof *models);
	double *out = malloc(3 * n * sizeof *out);
	gb_batch_stats bs;
	gb_status rc = GB_OK;
	size_t i;

	if (models == NULL || out == NULL) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
		goto done;
	}
	for (i = 0; i < n; i++)
		models[i] = b->s.model;
	rc = gb_batch_section_run(models, x, n, 1, 1, &b->bo_img, out, &bs, NULL);
	if (rc == GB_OK) {
		*steps += bs.accepted;
		for (i = 0; i < n; i++)
			ok[i] = 1;
	} else if (rc == GB_ESTEP || rc == GB_ENONFINITE || rc == GB_EINVAL) {
		rc = GB_OK;
		for (i = 0; i < n; i++) {
			ok[i] = gb_batch_section_run(models, x + i, 1, 1, 1, &b->bo_img,
						     out + 3 * i, &bs, NULL) == GB_OK;
			if (ok[i])
				*steps += bs.accepted;
		}
	} else {
		gb_error_set(err, rc, "", "the batched stepper failed: %s", gb_status_str(rc));
		goto done;
	}
	for (i = 0; i < n; i++) {
		int a;

		for (a = 0; a < 3; a++)
			D[3 * i + a] = ok[i] ? out[3 * i + a] - x[i][a] : NAN;
	}
done:
	free(models);
	free(out);
	return rc;
}

/* The attractor (index) whose points are within r of x, or -1 (nearest first). */
static int attr_near(const gb_basin *b, const double *x, double capture)
{
	int a, best = -1;
	double dbest = INFINITY;
	long k;

	for (a = 0; a < b->nattr; a++) {
		const gb_basin_attractor *t = &b->attr[a];
		double r = t->type == GB_BASIN_PERIODIC ? capture : REC_FACTOR * capture;

		for (k = 0; k < t->npoints; k++) {
			double d = dist_state(x, t->points + 3 * k);

			if (d < r && d < dbest) {
				dbest = d;
				best = a;
			}
		}
	}
	return best;
}

static int attr_hits_needed(const gb_basin *b, int a)
{
	return b->attr[a].type == GB_BASIN_PERIODIC ? 2 : 4;
}

static gb_status attr_push(gb_basin *b, gb_basin_attractor *t, int *id, gb_error *err)
{
	if (b->nattr >= GB_BASIN_ATTR_MAX) {
		free(t->points);
		return gb_error_set(err, GB_EINVAL, "grid", "more than %d attractors",
				    GB_BASIN_ATTR_MAX);
	}
	b->attr[b->nattr] = *t;
	*id = b->nattr++;
	return GB_OK;
}

/*
 * When shooting fails on a candidate (the Newton matrix Phi - I singular to working
 * precision: an exact equilibrium of the flow on a grid node, such as (0, 0, 0), has
 * multipliers of 1e17 and more, so Phi - I is singular relative to its norm): is x
 * itself a periodic point of the true map? P^p from x at rtol 1e-10 (dop853 with the
 * variational equations, core/shooting.h) must close within FIXED_TOL; then the
 * multipliers are the eigenvalues of the monodromy there. 1 (t->points, mult_max,
 * residual and verified set: verified when every |mu| < 1), 0 (not a periodic point, or
 * the integration failed: t untouched).
 */
static int fixed_point_check(const gb_basin *b, const double *x, int p, long turns,
			     gb_basin_attractor *t)
{
	const gb_ode_opts o = { .rtol = 1e-10, .atol = 1e-12 };
	double x0[3], xe[3], phi[9], mult[3][2], d;
	double *sec = malloc(3 * (size_t)p * sizeof *sec);
	int k, stable = 1;

	if (sec == NULL)
		return 0;
	memcpy(x0, x, sizeof x0);
	x0[1] = remainder(x0[1], TWO_PI);
	if (gb_shooting_map_torque(&b->s.model, &b->s.torque, &gb_stepper_dop853, &o, b->bo.t0,
				   x0, p, sec, xe, phi, NULL, NULL, NULL, NULL) != GB_OK ||
	    gb_shooting_eigen3(phi, mult) != GB_OK) {
		free(sec);
		return 0;
	}
	d = fmax(fabs(xe[0] - x0[0]), fmax(fabs(xe[1] - x0[1] - TWO_PI * (double)turns),
					   fabs(xe[2] - x0[2])));
	if (!(d <= FIXED_TOL)) {
		free(sec);
		return 0;
	}
	for (k = 0; k < 3; k++)
		stable &= hypot(mult[k][0], mult[k][1]) < 1;
	memcpy(t->points, sec, 3 * (size_t)p * sizeof *t->points);
	t->mult_max = hypot(mult[0][0], mult[0][1]);
	t->residual = d;
	t->verified = stable;
	free(sec);
	return 1;
}

/* An unstable candidate of period p at x: dropped (and remembered, so that the same
 * orbit is not shot again); its cell's label is unknown. */
static gb_status drop_candidate(gb_basin *b, const double *x, int p, int *id)
{
	b->st.candidates_dropped++;
	if (b->nrej < REJECT_MAX) {
		b->rej[b->nrej].p = p;
		memcpy(b->rej[b->nrej].x, x, sizeof b->rej[0].x);
		b->nrej++;
	}
	*id = GB_BASIN_UNKNOWN;
	return GB_OK;
}

/*
 * Declare the periodic orbit through x (period p, turns over it): an existing attractor
 * when the same orbit, else refined by shooting and added when stable. *id is its index
 * or GB_BASIN_UNKNOWN (unstable: dropped).
 */
static gb_status declare_periodic(gb_basin *b, const double *hist, int nh, int p, long turns,
				  int *id, gb_error *err)
{
	const double *x = hist + 3 * (nh - 1);
	gb_shooting_spec sp;
	gb_shooting_result sr;
	gb_basin_attractor t;
	gb_status rc;
	int a, k, j;

	*id = attr_near(b, x, b->s.capture);
	if (*id >= 0)
		return GB_OK;
	for (k = 0; k < b->nrej; k++)
		if (b->rej[k].p == p && dist_state(b->rej[k].x, x) < SAME_ORBIT) {
			*id = GB_BASIN_UNKNOWN;
			return GB_OK;
		}
	memset(&sp, 0, sizeof sp);
	sp.model = b->s.model;
	sp.q = p;
	memcpy(sp.guess, x, sizeof sp.guess);
	sp.winding_given = 1;
	sp.winding = turns;
	sp.tol = 1e-10;
	sp.max_iter = 30;
	sp.method = &gb_stepper_dop853;
	sp.ode.rtol = 1e-10;
	sp.ode.atol = 1e-12;
	sp.torque = b->s.torque;
	sp.t0_shift = b->bo.t0;
	rc = gb_shooting_run(&sp, NULL, NULL, &sr, NULL);
	memset(&t, 0, sizeof t);
	t.type = GB_BASIN_PERIODIC;
	t.period = p;
	t.turns = turns;
	t.winding = (double)turns / p;
	t.npoints = p;
	t.points = malloc(3 * (size_t)p * sizeof *t.points);
	if (t.points == NULL) {
		gb_shooting_result_clear(&sr);
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	}
	if (rc == GB_OK) {
		if (!sr.stable) {
			free(t.points);
			gb_shooting_result_clear(&sr);
			return drop_candidate(b, x, p, id);
		}
		memcpy(t.points, sr.section, 3 * (size_t)p * sizeof *t.points);
		t.mult_max = hypot(sr.mult[0][0], sr.mult[0][1]);
		t.residual = sr.residual;
		t.verified = 1;
	} else if (fixed_point_check(b, x, p, turns, &t) == 1) {
		/* an exact periodic point that Newton could not take a step from */
		if (!(t.mult_max < 1)) {
			free(t.points);
			gb_shooting_result_clear(&sr);
			return drop_candidate(b, x, p, id);
		}
	} else {
		/* Newton failed: keep the samples, unverified */
		memcpy(t.points, hist + 3 * (nh - p), 3 * (size_t)p * sizeof *t.points);
		t.mult_max = NAN;
		t.residual = NAN;
	}
	gb_shooting_result_clear(&sr);
	for (k = 0; k < p; k++)
		t.points[3 * k + 1] = remainder(t.points[3 * k + 1], TWO_PI);
	/* the same orbit as an existing one, any shift along it */
	for (a = 0; a < b->nattr; a++) {
		if (b->attr[a].type != GB_BASIN_PERIODIC || b->attr[a].period != p)
			continue;
		for (j = 0; j < p; j++)
			if (dist_state(b->attr[a].points, t.points + 3 * j) < SAME_ORBIT) {
				free(t.points);
				*id = a;
				return GB_OK;
			}
	}
	return attr_push(b, &t, id, err);
}

/* Declare a recurrent set from the samples of a trajectory that found no period. */
static gb_status declare_recurrent(gb_basin *b, const double *hist, int nh, int *id,
				   gb_error *err)
{
	gb_basin_attractor t;
	int a, k, j, near;

	for (a = 0; a < b->nattr; a++) {
		if (b->attr[a].type != GB_BASIN_RECURRENT)
			continue;
		for (near = 0, k = 0; k < nh; k++)
			near += attr_near(b, hist + 3 * k, b->s.capture) == a;
		if (2 * near >= nh) {
			*id = a;
			return GB_OK;
		}
	}
	memset(&t, 0, sizeof t);
	t.type = GB_BASIN_RECURRENT;
	t.npoints = nh;
	t.points = malloc(3 * (size_t)nh * sizeof *t.points);
	if (t.points == NULL)
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	memcpy(t.points, hist, 3 * (size_t)nh * sizeof *t.points);
	t.winding = nh > 1 ? (hist[3 * (nh - 1) + 1] - hist[1]) / (TWO_PI * (nh - 1)) : 0;
	t.mult_max = NAN;
	t.residual = NAN;
	/* recurrence: a later sample comes back near an earlier one */
	for (k = 2; k < nh && !t.verified; k++)
		for (j = 0; j + 1 < k; j++)
			if (dist_state(hist + 3 * k, hist + 3 * j) < REC_FACTOR * b->s.capture) {
				t.verified = 1;
				break;
			}
	for (k = 0; k < nh; k++)
		t.points[3 * k + 1] = remainder(t.points[3 * k + 1], TWO_PI);
	return attr_push(b, &t, id, err);
}

/*
 * Integrate n starts x0 on the true map until each is captured, finds a period or runs
 * out of periods. labels[i] gets the attractor, GB_BASIN_UNKNOWN, or LBL_PEND (when
 * out != NULL: no attractor is declared, the pending start goes to out with cells[i]).
 * With out == NULL new attractors are declared at once, in start order within a round.
 */
/*
 * The label of the grid cell next to y (within GB_BASIN_JOIN lattice units) when that
 * label is fixed for the round (the cell is not being settled: an interior cell of the
 * interpolated map or one settled in an earlier round), else -1. Settle tasks read only
 * those, so no task reads what another writes.
 */
static int basin_cell_label(const gb_basin *b, const double *y)
{
	double u[3];
	long r[3], c;
	int a;

	lat_coords(b, y, u);
	for (a = 0; a < 3; a++) {
		if (!(fabs(u[a]) < U_MAX))
			return -1;
		r[a] = lround(u[a]);
		if (fabs(u[a] - (double)r[a]) > GB_BASIN_JOIN)
			return -1;
	}
	c = node_cell(b, r[0], wrap_beta(b, r[1]), r[2]);
	if (c < 0 || b->mark[c] == 2 || b->label[c] < 0)
		return -1;
	return b->label[c];
}

/*
 * The label of the box of lattice nodes holding y when its 8 corners are fixed cells
 * (not being settled this round, label >= 0) of one label, else -1 (always on a grid with
 * a fixed axis: a section scene's plane holds no box). The basin of y is then theirs:
 * in the first round a fixed cell has no neighbour of another label in the interpolated
 * map, so such a box lies a cell or more inside a basin of the map; later, its corners
 * are settled cells or such interior ones.
 */
static int box_label(const gb_basin *b, const double *y)
{
	double u[3];
	long i0[3];
	int a, l = -1;
	long d0, d1, d2;

	if (b->n[0] < 2 || b->n[1] < 2 || b->n[2] < 2)
		return -1;
	lat_coords(b, y, u);
	for (a = 0; a < 3; a++) {
		if (!(fabs(u[a]) < U_MAX))
			return -1;
		i0[a] = (long)floor(u[a]);
	}
	for (d0 = 0; d0 < 2; d0++)
		for (d1 = 0; d1 < 2; d1++)
			for (d2 = 0; d2 < 2; d2++) {
				long c = node_cell(b, i0[0] + d0, wrap_beta(b, i0[1] + d1), i0[2] + d2);

				if (c < 0 || b->mark[c] == 2 || b->label[c] < 0)
					return -1;
				if (l < 0)
					l = b->label[c];
				else if (b->label[c] != l)
					return -1;
			}
	return l;
}

/*
 * One section sample y of lane p: kept in its history, tested for capture. Returns the
 * attractor that captured it, GB_BASIN_UNKNOWN (not finite) or LBL_NONE.
 */
static int lane_sample(const gb_basin *b, lane *p, const double *y, int basin)
{
	int a;

	if (!isfinite(y[0]) || !isfinite(y[1]) || !isfinite(y[2])) {
		p->how = 2;
		return GB_BASIN_UNKNOWN;
	}
	if (p->nh == GB_BASIN_HIST)
		memmove(p->hist, p->hist + 3, 3 * (GB_BASIN_HIST - 1) * sizeof *p->hist);
	else
		p->nh++;
	memcpy(p->hist + 3 * (p->nh - 1), y, 3 * sizeof *y);
	p->hist[3 * (p->nh - 1) + 1] += p->off;
	p->periods++;
	a = attr_near(b, y, b->s.capture);
	p->hits = a >= 0 && a == p->last ? p->hits + 1 : (a >= 0);
	p->last = a;
	if (a >= 0 && p->hits >= attr_hits_needed(b, a)) {
		p->how = 0;
		return a;
	}
	if (basin && b->basin_hits) {
		int l = box_label(b, y);

		if (l >= 0) {
			p->how = 1;
			return l;
		}
		l = basin_cell_label(b, y);

		p->bhits = l >= 0 && l == p->blast ? p->bhits + 1 : (l >= 0);
		p->blast = l;
		if (l >= 0 && p->bhits >= BASIN_HITS) {
			p->how = 1;
			return l;
		}
	}
	return LBL_NONE;
}

/*
 * (img, when not NULL, holds each start's first image P(x0) where known, NAN where not:
 * that period is then not integrated again.)
 */
static gb_status true_run(gb_basin *b, const double (*x0)[3], const double (*img)[3],
			  const long *cells, size_t n, int basin, int16_t *labels, task_out *out,
			  gb_progress_fn progress, void *ctx, gb_error *err)
{
	const int R = GB_BASIN_ROUND_PERIODS, H = GB_BASIN_HIST;
	lane *ln = malloc(GB_BASIN_LANES * sizeof *ln);
	gb_model *models = malloc(GB_BASIN_LANES * sizeof *models);
	double (*xin)[3] = malloc(GB_BASIN_LANES * sizeof *xin);
	double *xo = malloc(3 * (size_t)R * GB_BASIN_LANES * sizeof *xo);
	size_t next = 0, nl = 0, done = 0, l;
	long periods = 0;
	unsigned long steps = 0;
	tally t;
	gb_status rc = GB_OK;

	memset(&t, 0, sizeof t);
	if (ln == NULL || models == NULL || xin == NULL || xo == NULL) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
		goto out;
	}
	for (l = 0; l < GB_BASIN_LANES; l++)
		models[l] = b->s.model;
	while (done < n) {
		gb_batch_stats bs;
		size_t keep = 0;

		while (nl < GB_BASIN_LANES && next < n) {
			lane *p = &ln[nl++];

			memset(p, 0, sizeof *p);
			p->id = (long)next;
			memcpy(p->x, x0[next], sizeof p->x);
			p->last = -1;
			p->blast = -1;
			if (img != NULL && isfinite(img[next][0])) {
				/* one hit cannot capture: the first image only starts the history */
				lane_sample(b, p, img[next], basin);
				memcpy(p->x, img[next], sizeof p->x);
			}
			{
				double r = remainder(p->x[1], TWO_PI);

				p->off = p->x[1] - r;
				p->x[1] = r;   /* as before the offset: the same start, bit for bit */
			}
			next++;
		}
		for (l = 0; l < nl; l++)
			memcpy(xin[l], ln[l].x, sizeof xin[l]);
		periods += (long)nl * R;
		rc = gb_batch_section_run(models, (const double (*)[3])xin, nl, 1, R, &b->bo, xo,
					  &bs, NULL);
		if (rc == GB_OK) {
			steps += bs.accepted;
		} else if (rc == GB_ESTEP || rc == GB_ENONFINITE || rc == GB_EINVAL) {
			/* redo lane by lane; a lane that fails alone gets NAN (unknown) */
			rc = GB_OK;
			for (l = 0; l < nl; l++) {
				if (gb_batch_section_run(models, (const double (*)[3])xin + l, 1, 1,
							 R, &b->bo, xo + 3 * R * l, &bs,
							 NULL) == GB_OK)
					steps += bs.accepted;
				else
					xo[3 * R * l] = NAN;
			}
		} else {
			gb_error_set(err, rc, "", "the batched stepper failed");
			goto out;
		}
		for (l = 0; l < nl; l++) {
			lane *p = &ln[l];
			int k, lab = LBL_NONE;

			for (k = 0; k < R && lab == LBL_NONE; k++)
				lab = lane_sample(b, p, xo + 3 * ((size_t)R * l + k), basin);
			if (lab == LBL_NONE && p->nh == H) {
				gb_section_class cls;

				gb_section_classify(p->hist, H, PERIOD_TOL, &cls);
				if (cls.period > 0 || p->periods >= b->s.max_periods) {
					int per = cls.period;

					p->how = 2;
					if (out != NULL) {
						pend *q;

						if (out->n == out->cap) {
							size_t cap = out->cap ? 2 * out->cap : 16;
							pend *np = realloc(out->p, cap * sizeof *np);

							if (np == NULL) {
								rc = gb_error_set(err, GB_ENOMEM, "",
										  "out of memory");
								goto out;
							}
							out->p = np;
							out->cap = cap;
						}
						q = &out->p[out->n++];
						q->cell = cells[p->id];
						q->period = per;
						q->turns = cls.turns;
						q->nh = p->nh;
						memcpy(q->hist, p->hist, sizeof q->hist);
						lab = LBL_PEND;
					} else {
						int id;

						rc = per > 0 ? declare_periodic(b, p->hist, p->nh, per,
										 cls.turns, &id, err)
							     : declare_recurrent(b, p->hist, p->nh,
										 &id, err);
						if (rc != GB_OK)
							goto out;
						lab = id;
					}
				}
			}
			if (lab != LBL_NONE) {
				long np = p->periods - (img != NULL && isfinite(img[p->id][0]));

				labels[p->id] = (int16_t)lab;
				done++;
				if (p->how == 2)
					t.by_period++;
				else if (p->how == 0)
					t.by_attractor++;
				else
					t.by_basin++;
				t.hist[np < GB_BASIN_PHIST - 1 ? np : GB_BASIN_PHIST - 1]++;
			} else {
				memcpy(p->x, p->hist + 3 * (p->nh - 1), sizeof p->x);
				{
					double r = remainder(p->x[1], TWO_PI);

					p->off = p->x[1] - r;
					p->x[1] = r;   /* as before the offset: the same start, bit for bit */
				}
				ln[keep++] = *p;
			}
		}
		nl = keep;
		if (progress != NULL && progress((double)done / (double)n, ctx)) {
			rc = gb_error_set(err, GB_ECANCELED, "", "canceled");
			goto out;
		}
	}
out:
	if (out != NULL) {
		out->periods += periods;
		out->steps += steps;
		tally_add_t(&out->t, &t);
	} else {
		b->st.periods += periods;
		b->st.steps += steps;
		tally_add(&b->st, &t);
	}
	free(ln);
	free(models);
	free(xin);
	free(xo);
	return rc;
}

/* ---- setup ---------------------------------------------------------------------- */

static const char *const axis_field[3] = { "grid/x1", "grid/beta", "grid/beta_dot" };

static gb_status spec_check(gb_basin_spec *s, gb_error *err)
{
	double N = 1, hmin = INFINITY;
	gb_status rc = gb_model_check(&s->model, err);
	int a;

	if (rc != GB_OK)
		return rc;
	for (a = 0; a < 3; a++) {
		const gb_basin_axis *x = &s->axis[a];

		if (x->count < 1 || !isfinite(x->from) || !isfinite(x->to) ||
		    (x->count > 1 && !(x->to > x->from)))
			return gb_error_set(err, GB_EINVAL, axis_field[a],
					    "need count >= 1 and from < to (finite)");
		if (fabs(x->from) > GB_MODEL_VALUE_MAX || fabs(x->to) > GB_MODEL_VALUE_MAX)
			return gb_error_set(err, GB_EINVAL, axis_field[a], "values too large");
		N *= (double)x->count;
		if (x->count > 1)
			hmin = fmin(hmin, (x->to - x->from) / (double)(x->count - 1));
	}
	if (N > (double)GB_BASIN_CELLS_MAX)
		return gb_error_set(err, GB_EINVAL, "grid", "more than %ld cells",
				    GB_BASIN_CELLS_MAX);
	if (s->method != GB_BASIN_MICM && s->method != GB_BASIN_DIRECT)
		return gb_error_set(err, GB_EINVAL, "method", "unknown method");
	if (s->rtol == 0)
		s->rtol = 1e-8;
	if (s->atol == 0)
		s->atol = 1e-10;
	if (!(s->rtol > 0) || !(s->atol > 0) || !(s->rtol < 1) || !isfinite(s->atol))
		return gb_error_set(err, GB_EINVAL, "integrator/rtol", "tolerances in (0, 1)");
	if (s->image_rtol == 0)
		s->image_rtol = GB_BASIN_IMAGE_RTOL;
	if (!(s->image_rtol > 0) || !(s->image_rtol <= 1e-3))
		return gb_error_set(err, GB_EINVAL, "image_rtol", "the node images' tolerance "
				    "must be in (0, 1e-3]");
	if (s->fixed_step == 0)
		s->fixed_step = isfinite(hmin) ? hmin : 0.05;
	if (!(s->fixed_step > 0) || !isfinite(s->fixed_step))
		return gb_error_set(err, GB_EINVAL, "fixed_step", "must be positive");
	if (s->capture == 0)
		s->capture = 1e-2;
	if (!(s->capture > 0) || !(s->capture < 1))
		return gb_error_set(err, GB_EINVAL, "capture", "must be in (0, 1)");
	if (s->max_periods == 0)
		s->max_periods = 400;
	if (s->max_periods < GB_BASIN_HIST || s->max_periods > 100000)
		return gb_error_set(err, GB_EINVAL, "max_periods", "must be in %d .. 100000",
				    GB_BASIN_HIST);
	if (s->max_iter == 0)
		s->max_iter = 200;
	if (s->max_iter < 2 || s->max_iter > 10000)
		return gb_error_set(err, GB_EINVAL, "max_iter", "must be in 2 .. 10000");
	if (s->task_cells < 0 || s->task_cells > 10000000)
		return gb_error_set(err, GB_EINVAL, "task_cells", "must be in 0 .. 1e7");
	if (!(s->phase >= 0) || !(s->phase < 1))
		return gb_error_set(err, GB_EINVAL, "phase", "the section phase must be in "
				    "[0, 1) (a fraction of T)");
	/* The map is the flow over one T from tau0 = phase T, restarted there every round:
	 * the torque must repeat with T from tau0 on (t_on <= tau0, whole cycles per T). */
	rc = gb_torque_check(&s->torque, err);
	if (rc == GB_OK)
		rc = gb_shooting_torque_fits(&s->torque, gb_model_period(&s->model),
					     s->phase * gb_model_period(&s->model), NULL, err);
	if (rc != GB_OK)
		return rc;
	if (s->ngiven < 0 || s->ngiven > GB_BASIN_GIVEN_MAX ||
	    (s->ngiven > 0 && s->given == NULL))
		return gb_error_set(err, GB_EINVAL, "attractors", "0 to %d given attractors",
				    GB_BASIN_GIVEN_MAX);
	return GB_OK;
}

gb_basin *gb_basin_new(const gb_basin_spec *spec, gb_error *err)
{
	gb_basin *b = calloc(1, sizeof *b);
	long c;
	int a;

	if (b == NULL) {
		gb_error_set(err, GB_ENOMEM, "", "out of memory");
		return NULL;
	}
	b->s = *spec;
	if (spec_check(&b->s, err) != GB_OK) {
		free(b);
		return NULL;
	}
	b->bo = (gb_batch_opts){ .rtol = b->s.rtol, .atol = b->s.atol, .isa = b->s.isa,
				 .t0 = b->s.phase * gb_model_period(&b->s.model) };
	if (b->s.torque.kind != GB_TORQUE_NONE) {
		for (a = 0; a < 2 * GB_BASIN_LANES; a++)
			b->tq[a] = b->s.torque;
		b->bo.torques = b->tq;
	}
	b->bo_img = b->bo;
	b->bo_img.rtol = b->s.image_rtol;
	b->bo_img.atol = b->s.image_rtol * (b->s.atol / b->s.rtol);
	b->N = 1;
	for (a = 0; a < 3; a++) {
		const gb_basin_axis *x = &b->s.axis[a];

		b->n[a] = x->count;
		b->N *= x->count;
		b->o[a] = x->from;
		b->h[a] = x->count > 1 ? (x->to - x->from) / (double)(x->count - 1)
				       : b->s.fixed_step;
	}
	b->per = b->n[1] > 2 && fabs(b->s.axis[1].to - b->s.axis[1].from - TWO_PI) <= 1e-4;
	b->P = b->n[1] - 1;
	if (b->s.images_only) {
		b->s.ngiven = 0;        /* only the node images: no attractors needed */
		b->s.given = NULL;
		return b;
	}
	b->label = malloc((size_t)b->N * sizeof *b->label);
	b->mark = calloc((size_t)b->N, 1);
	if (b->s.method == GB_BASIN_MICM) {
		size_t nt = gb_basin_image_tasks(b) + 1;

		b->D = malloc(3 * (size_t)b->N * sizeof *b->D);
		b->dstate = calloc((size_t)b->N, 1);
		b->img_steps = calloc(nt, sizeof *b->img_steps);
		b->img_nodes = calloc(nt, sizeof *b->img_nodes);
	}
	if (b->label == NULL || b->mark == NULL ||
	    (b->s.method == GB_BASIN_MICM && (b->D == NULL || b->dstate == NULL ||
					      b->img_steps == NULL || b->img_nodes == NULL))) {
		gb_error_set(err, GB_ENOMEM, "grid", "out of memory for %ld cells", b->N);
		gb_basin_free(b);
		return NULL;
	}
	for (c = 0; c < b->N; c++)
		b->label[c] = LBL_NONE;
	for (a = 0; a < b->s.ngiven; a++) {
		gb_basin_attractor t = b->s.given[a];
		int id;

		t.points = malloc(3 * (size_t)t.npoints * sizeof *t.points);
		if (t.points == NULL) {
			gb_error_set(err, GB_ENOMEM, "", "out of memory");
			gb_basin_free(b);
			return NULL;
		}
		memcpy(t.points, b->s.given[a].points, 3 * (size_t)t.npoints * sizeof *t.points);
		t.given = 1;
		t.cells = 0;
		t.fraction = 0;
		if (attr_push(b, &t, &id, err) != GB_OK) {
			gb_basin_free(b);
			return NULL;
		}
	}
	b->s.given = NULL;      /* borrowed: copied above */
	return b;
}

gb_status gb_basin_given_verify(const gb_model *m, const gb_torque *torque, double phase,
				const double *points, int p, gb_basin_attractor *out,
				gb_error *err)
{
	gb_shooting_spec sp;
	gb_shooting_result sr;
	gb_basin_attractor t;
	gb_status rc;
	int k, j;

	rc = gb_model_check(m, err);
	if (rc != GB_OK)
		return rc;
	if (p < 1 || p > GB_BASIN_GIVEN_PERIOD)
		return gb_error_set(err, GB_EINVAL, "", "an orbit of 1 to %d points, not %d",
				    GB_BASIN_GIVEN_PERIOD, p);
	if (!(phase >= 0) || !(phase < 1))
		return gb_error_set(err, GB_EINVAL, "phase", "the section phase must be in "
				    "[0, 1)");
	for (k = 0; k < 3 * p; k++)
		if (!isfinite(points[k]) || fabs(points[k]) > GB_MODEL_VALUE_MAX)
			return gb_error_set(err, GB_EINVAL, "", "point %d is not a finite "
					    "state", k / 3);
	for (k = 1; k < p; k++)
		for (j = 0; j < k; j++)
			if (dist_state(points + 3 * k, points + 3 * j) < GB_BASIN_GIVEN_TOL)
				return gb_error_set(err, GB_EINVAL, "", "points %d and %d are the "
						    "same state: give one cycle of the orbit",
						    j, k);
	memset(&sp, 0, sizeof sp);
	sp.model = *m;
	if (torque != NULL)
		sp.torque = *torque;
	sp.q = p;
	sp.t0_shift = phase * gb_model_period(m);
	memcpy(sp.guess, points, sizeof sp.guess);
	sp.winding_given = 0;
	sp.tol = 1e-10;
	sp.max_iter = 30;
	sp.method = &gb_stepper_dop853;
	sp.ode.rtol = 1e-10;
	sp.ode.atol = 1e-12;
	rc = gb_shooting_run(&sp, NULL, NULL, &sr, NULL);
	if (rc == GB_ENOMEM) {
		gb_shooting_result_clear(&sr);
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	}
	if (rc != GB_OK) {
		gb_shooting_result_clear(&sr);
		return gb_error_set(err, GB_EINVAL, "", "not a periodic orbit of period %d: "
				    "shooting from its first point did not converge (%s)", p,
				    gb_status_str(rc));
	}
	for (k = 0; k < p; k++)
		if (dist_state(sr.section + 3 * k, points + 3 * k) > GB_BASIN_GIVEN_TOL) {
			double d = dist_state(sr.section + 3 * k, points + 3 * k);

			gb_shooting_result_clear(&sr);
			return gb_error_set(err, GB_EINVAL, "", "not a periodic orbit of period "
					    "%d: point %d is %.3g (max norm) from the orbit "
					    "shooting found (more than %g)", p, k, d,
					    GB_BASIN_GIVEN_TOL);
		}
	if (!sr.stable) {
		double mu = hypot(sr.mult[0][0], sr.mult[0][1]);

		gb_shooting_result_clear(&sr);
		return gb_error_set(err, GB_EINVAL, "", "not an attractor: the orbit of period "
				    "%d is unstable (largest multiplier modulus %.6g)", p, mu);
	}
	memset(&t, 0, sizeof t);
	t.type = GB_BASIN_PERIODIC;
	t.period = p;
	t.turns = sr.winding;
	t.winding = (double)sr.winding / p;
	t.npoints = p;
	t.points = malloc(3 * (size_t)p * sizeof *t.points);
	if (t.points == NULL) {
		gb_shooting_result_clear(&sr);
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	}
	memcpy(t.points, sr.section, 3 * (size_t)p * sizeof *t.points);
	for (k = 0; k < p; k++)
		t.points[3 * k + 1] = remainder(t.points[3 * k + 1], TWO_PI);
	t.mult_max = hypot(sr.mult[0][0], sr.mult[0][1]);
	t.residual = sr.residual;
	t.verified = 1;
	t.given = 1;
	gb_shooting_result_clear(&sr);
	*out = t;
	return GB_OK;
}

static void outs_clear(gb_basin *b)
{
	size_t k;

	for (k = 0; k < b->nout; k++)
		free(b->out[k].p);
	free(b->out);
	b->out = NULL;
	b->nout = 0;
}

void gb_basin_free(gb_basin *b)
{
	size_t k;
	int a;

	if (b == NULL)
		return;
	free(b->D);
	free(b->dstate);
	free(b->hash.e);
	free(b->label);
	free(b->mark);
	for (k = 0; k < b->ngrp; k++)
		free(b->grp[k].pts);
	free(b->grp);
	for (a = 0; a < b->nattr; a++)
		free(b->attr[a].points);
	free(b->list);
	free(b->oldlab);
	free(b->first);
	free(b->img_steps);
	free(b->img_nodes);
	outs_clear(b);
	free(b);
}

/* ---- phase 1 -------------------------------------------------------------------- */

#define IMAGE_LANES (2 * GB_BASIN_LANES)
#define IMAGE_TASK_CELLS (b->s.task_cells ? b->s.task_cells : GB_BASIN_IMAGE_TASK_CELLS)
#define SETTLE_TASK_CELLS ((size_t)(b->s.task_cells ? b->s.task_cells : GB_BASIN_TASK_CELLS))

size_t gb_basin_image_tasks(const gb_basin *b)
{
	if (b->s.method != GB_BASIN_MICM || b->s.lazy)
		return 0;
	return (size_t)((b->N + IMAGE_TASK_CELLS - 1) / IMAGE_TASK_CELLS);
}

gb_status gb_basin_image_task(gb_basin *b, size_t k, gb_progress_fn progress, void *ctx,
			      gb_error *err)
{
	long c0 = (long)k * IMAGE_TASK_CELLS, c1 = c0 + IMAGE_TASK_CELLS;

	if (k >= gb_basin_image_tasks(b) || b->D == NULL)
		return gb_error_set(err, GB_EINVAL, "task", "no such image task");
	if (c1 > b->N)
		c1 = b->N;
	return image_range(b, c0, c1, b->D + 3 * c0, b->dstate + c0, &b->img_steps[k],
			   &b->img_nodes[k], progress, ctx, err);
}

/* Node images of cells [c0, c1) in lockstep blocks of IMAGE_LANES from c0 (reads b). */
static gb_status image_range(const gb_basin *b, long c0, long c1, double *D, uint8_t *state,
			     unsigned long *steps, long *nodes, gb_progress_fn progress,
			     void *ctx, gb_error *err)
{
	double x[IMAGE_LANES][3];
	uint8_t ok[IMAGE_LANES];
	gb_status rc = GB_OK;
	long c;

	for (c = c0; c < c1; c += IMAGE_LANES) {
		long m = c1 - c < IMAGE_LANES ? c1 - c : IMAGE_LANES, i;

		for (i = 0; i < m; i++)
			gb_basin_cell_state(b, c + i, x[i]);
		rc = images_run(b, (const double (*)[3])x, (size_t)m, D + 3 * (c - c0), ok,
				steps, err);
		if (rc != GB_OK)
			return rc;
		for (i = 0; i < m; i++)
			state[c - c0 + i] = ok[i] ? 2 : 3;
		*nodes += m;
		if (progress != NULL && progress((double)(c + m - c0) / (double)(c1 - c0), ctx))
			return gb_error_set(err, GB_ECANCELED, "", "canceled");
	}
	return rc;
}

/* Is [c0, c1) a piece of phase 1 (gb_basin_image_range)? */
static int image_range_ok(const gb_basin *b, long c0, long c1)
{
	return b->s.method == GB_BASIN_MICM && !b->s.lazy && c0 >= 0 && c0 < c1 &&
	       c1 <= b->N && c0 % GB_BASIN_IMAGE_ALIGN == 0 &&
	       (c1 % GB_BASIN_IMAGE_ALIGN == 0 || c1 == b->N);
}

gb_status gb_basin_image_range(const gb_basin *b, long c0, long c1, double *D,
			       uint8_t *state, unsigned long *steps, gb_progress_fn progress,
			       void *ctx, gb_error *err)
{
	long nodes = 0;

	if (!image_range_ok(b, c0, c1))
		return gb_error_set(err, GB_EINVAL, "range", "cells [%ld, %ld) are not a piece "
				    "of this grid's node images", c0, c1);
	return image_range(b, c0, c1, D, state, steps, &nodes, progress, ctx, err);
}

gb_status gb_basin_image_load(gb_basin *b, long c0, long c1, const double *D,
			      const uint8_t *state, unsigned long steps, gb_error *err)
{
	long c;

	if (!image_range_ok(b, c0, c1) || b->D == NULL || b->mapped)
		return gb_error_set(err, GB_EINVAL, "range", "cells [%ld, %ld) are not a piece "
				    "of this grid's node images", c0, c1);
	for (c = 0; c < c1 - c0; c++)
		if (state[c] != 2 && state[c] != 3)
			return gb_error_set(err, GB_EINVAL, "range", "cell %ld: no node image",
					    c0 + c);
	memcpy(b->D + 3 * c0, D, 3 * (size_t)(c1 - c0) * sizeof *D);
	memcpy(b->dstate + c0, state, (size_t)(c1 - c0));
	b->st.node_images += c1 - c0;
	b->st.steps += steps;
	return GB_OK;
}

/* ---- phase 2 -------------------------------------------------------------------- */

/* A node of the lattice, dense or hashed: its image, state and label. */
typedef struct nref {
	double *D;              /* 3 values */
	uint8_t *state;
	int16_t *label;
	long cell;              /* grid cell, or -1 */
} nref;

static int node_ref(gb_basin *b, long i0, long i1, long i2, int make, nref *r)
{
	long c;

	i1 = wrap_beta(b, i1);
	c = node_cell(b, i0, i1, i2);
	if (c >= 0) {
		r->D = b->D + 3 * c;
		r->state = &b->dstate[c];
		r->label = &b->label[c];
		r->cell = c;
		return 1;
	} else {
		uint64_t key = node_key(i0, i1, i2);
		node_ent *e = make ? hash_get(&b->hash, key) : hash_find(&b->hash, key);

		if (e == NULL)
			return 0;
		r->D = e->D;
		r->state = &e->state;
		r->label = &e->label;
		r->cell = -1;
		return 1;
	}
}

/* A request for a node image. */
typedef struct req {
	long i[3];              /* lattice indices (beta wrapped) */
	long cell;              /* grid cell or -1 */
} req;

typedef struct reqs {
	req *r;
	size_t n, cap;
} reqs;

static gb_status reqs_add(reqs *q, const long i[3], long cell)
{
	if (q->n == q->cap) {
		size_t cap = q->cap ? 2 * q->cap : 1024;
		req *nr = realloc(q->r, cap * sizeof *nr);

		if (nr == NULL)
			return GB_ENOMEM;
		q->r = nr;
		q->cap = cap;
	}
	memcpy(q->r[q->n].i, i, sizeof q->r[0].i);
	q->r[q->n].cell = cell;
	q->n++;
	return GB_OK;
}

/* Compute the requested nodes (their state is 1) in batches, cancel between them. */
static gb_status reqs_run(gb_basin *b, reqs *q, gb_progress_fn progress, void *ctx,
			  double frac, gb_error *err)
{
	double x[IMAGE_LANES][3], D[3 * IMAGE_LANES];
	uint8_t ok[IMAGE_LANES];
	size_t j, m, i;
	gb_status rc;

	for (j = 0; j < q->n; j += m) {
		m = q->n - j < IMAGE_LANES ? q->n - j : IMAGE_LANES;
		for (i = 0; i < m; i++)
			node_state(b, q->r[j + i].i, x[i]);
		rc = images_run(b, (const double (*)[3])x, m, D, ok, &b->st.steps, err);
		if (rc != GB_OK)
			return rc;
		for (i = 0; i < m; i++) {
			const req *r = &q->r[j + i];
			nref nr;

			if (!node_ref(b, r->i[0], r->i[1], r->i[2], 0, &nr))
				return gb_error_set(err, GB_EINTERNAL, "", "lost a node");
			memcpy(nr.D, D + 3 * i, 3 * sizeof *D);
			*nr.state = ok[i] ? 2 : 3;
			b->st.node_images++;
			if (r->cell < 0)
				b->st.lazy_images++;
		}
		if (progress != NULL && progress(frac, ctx))
			return gb_error_set(err, GB_ECANCELED, "", "canceled");
	}
	q->n = 0;
	return GB_OK;
}

/* One sequence of the interpolated map. */
typedef struct seq {
	long cell;              /* start */
	int n;                  /* points */
	double *x;              /* 3 (max_iter + 1) */
} seq;

/* The corners of the box of x with non-zero weight: indices and weights. */
static int box_corners(const gb_basin *b, const double *x, long idx[8][3], double w[8])
{
	double u[3], f[3];
	long i0[3];
	int a, k, m = 0;

	lat_coords(b, x, u);
	for (a = 0; a < 3; a++) {
		if (!(fabs(u[a]) < U_MAX))
			return -1;
		i0[a] = (long)floor(u[a]);
		f[a] = u[a] - (double)i0[a];
	}
	for (k = 0; k < 8; k++) {
		double wk = 1;

		for (a = 0; a < 3; a++)
			wk *= (k >> a & 1) ? f[a] : 1 - f[a];
		if (wk == 0)
			continue;
		for (a = 0; a < 3; a++)
			idx[m][a] = i0[a] + (k >> a & 1);
		w[m++] = wk;
	}
	return m;
}

/* The label of the node nearest to x when within GB_BASIN_JOIN (else NULL). */
static int16_t *near_label(gb_basin *b, const double *x)
{
	double u[3];
	long r[3];
	nref nr;
	int a;

	lat_coords(b, x, u);
	for (a = 0; a < 3; a++) {
		if (!(fabs(u[a]) < U_MAX))
			return NULL;
		r[a] = lround(u[a]);
		if (fabs(u[a] - (double)r[a]) > GB_BASIN_JOIN)
			return NULL;
	}
	if (!node_ref(b, r[0], r[1], r[2], 0, &nr))
		return NULL;
	return nr.label;
}

/* The group of a closed cycle: an existing one within GB_BASIN_MERGE, or a new one. */
static gb_status group_of(gb_basin *b, const double *cyc, int p, long turns, int *g)
{
	size_t k;
	int i, j;

	for (k = 0; k < b->ngrp; k++)
		for (i = 0; i < b->grp[k].p; i++)
			for (j = 0; j < p; j++)
				if (dist_lat(b, b->grp[k].pts + 3 * i, cyc + 3 * j) < GB_BASIN_MERGE) {
					*g = (int)k;
					return GB_OK;
				}
	if (b->ngrp >= 30000)
		return GB_EINVAL;
	if (b->ngrp == b->capgrp) {
		size_t cap = b->capgrp ? 2 * b->capgrp : 16;
		group *ng = realloc(b->grp, cap * sizeof *ng);

		if (ng == NULL)
			return GB_ENOMEM;
		b->grp = ng;
		b->capgrp = cap;
	}
	b->grp[b->ngrp].p = p;
	b->grp[b->ngrp].turns = turns;
	b->grp[b->ngrp].pts = malloc(3 * (size_t)p * sizeof(double));
	if (b->grp[b->ngrp].pts == NULL)
		return GB_ENOMEM;
	memcpy(b->grp[b->ngrp].pts, cyc, 3 * (size_t)p * sizeof(double));
	b->grp[b->ngrp].attr = GB_BASIN_UNKNOWN;
	b->grp[b->ngrp].ok = 0;
	*g = (int)b->ngrp++;
	b->st.groups++;
	return GB_OK;
}

/* Label a finished sequence and mark the nodes along its path. */
static void seq_label(gb_basin *b, const seq *s, int16_t lab)
{
	int k;

	b->label[s->cell] = lab;
	if (lab < 0)
		return;
	for (k = 1; k < s->n; k++) {
		int16_t *l = near_label(b, s->x + 3 * k);

		if (l != NULL && *l == LBL_NONE)
			*l = lab;
	}
}

/* One step of every active sequence (their nodes ready); 1 in fin[i] when finished. */
static gb_status seq_step(gb_basin *b, seq *s, int *fin)
{
	const double *x = s->x + 3 * (s->n - 1);
	double *y = s->x + 3 * s->n, w[8];
	long idx[8][3];
	int m, k, a, j, g;
	gb_status rc;

	*fin = 0;
	if (s->n == 1) {
		const double *D = b->D + 3 * s->cell;

		if (b->dstate[s->cell] != 2)
			goto exit;
		for (a = 0; a < 3; a++)
			y[a] = x[a] + D[a];
	} else {
		m = box_corners(b, x, idx, w);
		if (m < 0)
			goto exit;
		for (a = 0; a < 3; a++)
			y[a] = x[a];
		for (k = 0; k < m; k++) {
			nref nr;

			if (!node_ref(b, idx[k][0], idx[k][1], idx[k][2], 0, &nr) || *nr.state != 2)
				goto exit;
			for (a = 0; a < 3; a++)
				y[a] += w[k] * nr.D[a];
		}
	}
	s->n++;
	b->st.interp_steps++;
	/* closure: back near an earlier point of its own sequence */
	for (j = 0; j < s->n - 1; j++)
		if (dist_lat(b, y, s->x + 3 * j) < GB_BASIN_CLOSE) {
			int p = s->n - 1 - j;
			long turns = lround((y[1] - s->x[3 * j + 1]) / TWO_PI);

			rc = group_of(b, s->x + 3 * j, p, turns, &g);
			if (rc != GB_OK)
				return rc;
			seq_label(b, s, (int16_t)g);
			*fin = 1;
			return GB_OK;
		}
	/* join: next to a node on a classified path */
	{
		int16_t *l = near_label(b, y);

		if (l != NULL && *l >= 0) {
			seq_label(b, s, *l);
			*fin = 1;
			return GB_OK;
		}
	}
	if (s->n <= b->s.max_iter)
		return GB_OK;
exit:
	b->label[s->cell] = LBL_EXIT;
	*fin = 1;
	return GB_OK;
}

/* Request the nodes that the next step of s needs and that are missing. */
static gb_status seq_request(gb_basin *b, const seq *s, reqs *q)
{
	const double *x = s->x + 3 * (s->n - 1);
	double w[8];
	long idx[8][3];
	int m, k;

	if (s->n == 1) {
		if (b->dstate[s->cell] == 0) {
			long i[3];

			i[2] = s->cell % b->n[2];
			i[1] = (s->cell / b->n[2]) % b->n[1];
			i[0] = s->cell / (b->n[2] * b->n[1]);
			b->dstate[s->cell] = 1;
			return reqs_add(q, i, s->cell);
		}
		return GB_OK;
	}
	m = box_corners(b, x, idx, w);
	for (k = 0; k < m; k++) {
		nref nr;

		idx[k][1] = wrap_beta(b, idx[k][1]);
		if (!node_ref(b, idx[k][0], idx[k][1], idx[k][2], 1, &nr))
			return GB_ENOMEM;
		if (*nr.state == 0) {
			*nr.state = 1;
			if (reqs_add(q, idx[k], nr.cell) != GB_OK)
				return GB_ENOMEM;
		}
	}
	return GB_OK;
}

/* The grid neighbours of cell c (3^d - 1 over the ranged axes, beta wrapping). */
static int neighbours(const gb_basin *b, long c, long *nb)
{
	long i[3], j[3];
	int m = 0, d0, d1, d2;

	i[2] = c % b->n[2];
	i[1] = (c / b->n[2]) % b->n[1];
	i[0] = c / (b->n[2] * b->n[1]);
	for (d0 = -1; d0 <= 1; d0++)
		for (d1 = -1; d1 <= 1; d1++)
			for (d2 = -1; d2 <= 1; d2++) {
				long cc;

				if (d0 == 0 && d1 == 0 && d2 == 0)
					continue;
				j[0] = i[0] + d0;
				j[1] = i[1] + d1;
				j[2] = i[2] + d2;
				if (b->per) {
					if (j[1] < 0)
						j[1] += b->P;
					else if (j[1] > b->P)
						j[1] -= b->P;
				}
				cc = node_cell(b, j[0], j[1], j[2]);
				if (cc >= 0 && cc != c)
					nb[m++] = cc;
			}
	return m;
}

static gb_status list_add(gb_basin *b, long c, size_t *cap)
{
	if (b->nlist == *cap) {
		size_t nc = *cap ? 2 * *cap : 1024;
		long *nl = realloc(b->list, nc * sizeof *nl);
		int16_t *no = realloc(b->oldlab, nc * sizeof *no);

		if (nl != NULL)
			b->list = nl;
		if (no != NULL)
			b->oldlab = no;
		if (nl == NULL || no == NULL)
			return GB_ENOMEM;
		*cap = nc;
	}
	b->list[b->nlist] = c;
	b->oldlab[b->nlist] = b->label[c];
	b->nlist++;
	b->mark[c] = 2;
	return GB_OK;
}

static int cmp_long(const void *a, const void *b)
{
	long x = *(const long *)a, y = *(const long *)b;

	return (x > y) - (x < y);
}

/* Sort the round's list (with its old labels) by cell. */
static void list_sort(gb_basin *b)
{
	size_t k;

	if (b->nlist == 0)
		return;
	qsort(b->list, b->nlist, sizeof *b->list, cmp_long);
	for (k = 0; k < b->nlist; k++)
		b->oldlab[k] = b->label[b->list[k]];
}

/*
 * A few cells spread over the grid (SEEDS of them, evenly in index), integrated first and
 * declaring attractors, so that settle tasks (which declare none) rarely meet one that
 * is not known: a cell that does waits for 32 samples to repeat. They count as settled.
 */
static gb_status seed_cells(gb_basin *b, gb_progress_fn progress, void *ctx, gb_error *err)
{
	long ns = b->N < SEEDS ? b->N : SEEDS, k;
	double (*x)[3] = malloc((size_t)ns * sizeof *x);
	long *cells = calloc((size_t)ns, sizeof *cells);
	int16_t *lab = malloc((size_t)ns * sizeof *lab);
	gb_status rc = GB_OK;

	if (x == NULL || cells == NULL || lab == NULL) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
		goto out;
	}
	for (k = 0; k < ns; k++) {
		cells[k] = (long)(((double)k + 0.5) * (double)b->N / (double)ns);
		gb_basin_cell_state(b, cells[k], x[k]);
	}
	rc = true_run(b, (const double (*)[3])x, NULL, cells, (size_t)ns, 1, lab, NULL, progress,
		      ctx, err);
	if (rc != GB_OK)
		goto out;
	for (k = 0; k < ns; k++) {
		b->label[cells[k]] = lab[k];
		b->mark[cells[k]] = 1;
		b->st.settled++;
	}
out:
	free(x);
	free(cells);
	free(lab);
	return rc;
}

/* Direct: the seeds, then every other cell in one round. */
static gb_status direct_seed(gb_basin *b, gb_progress_fn progress, void *ctx, gb_error *err)
{
	gb_status rc = seed_cells(b, progress, ctx, err);
	size_t cap = 0;
	long c;

	for (c = 0; c < b->N && rc == GB_OK; c++)
		if (b->mark[c] == 0 && list_add(b, c, &cap) != GB_OK)
			rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
	return rc;
}

/* The first round: unsettled cells and both sides of every label difference. */
static gb_status list_first(gb_basin *b, gb_progress_fn progress, void *ctx, size_t *cap,
			    gb_error *err)
{
	long c;

	b->image_round = b->n[0] > 1 && b->n[1] > 1 && b->n[2] > 1; /* a box per sample */
	for (c = 0; c < b->N; c++) {
		long nb[26];
		int m, i, add = b->label[c] == LBL_EXIT;

		if ((c & 0xffff) == 0 && progress != NULL && progress(0.5, ctx))
			return gb_error_set(err, GB_ECANCELED, "", "canceled");
		if (b->mark[c] != 0)
			continue;
		if (!add) {
			m = neighbours(b, c, nb);
			for (i = 0; i < m && !add; i++)
				add = b->label[nb[i]] != b->label[c];
		}
		if (add && list_add(b, c, cap) != GB_OK)
			return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	}
	return GB_OK;
}

/* MICM after the sequences: settle the groups, relabel, list the first round. */
static gb_status micm_settle_groups(gb_basin *b, gb_progress_fn progress, void *ctx,
				    gb_error *err)
{
	double (*x)[3] = malloc((b->ngrp + 1) * sizeof *x);
	int16_t *lab = malloc((b->ngrp + 1) * sizeof *lab);
	size_t k, cap = 0;
	gb_status rc = GB_OK;
	long c;

	if (x == NULL || lab == NULL) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
		goto out;
	}
	for (k = 0; k < b->ngrp; k++)
		memcpy(x[k], b->grp[k].pts, sizeof x[k]);
	if (b->ngrp > 0) {
		rc = true_run(b, (const double (*)[3])x, NULL, NULL, b->ngrp, 1, lab, NULL, progress,
			      ctx, err);
		if (rc != GB_OK)
			goto out;
	}
	for (k = 0; k < b->ngrp; k++) {
		group *g = &b->grp[k];
		int i;

		g->attr = lab[k];
		g->ok = g->attr >= 0;
		if (g->ok && b->attr[g->attr].type == GB_BASIN_PERIODIC)
			for (i = 0; i < g->p && g->ok; i++) {
				const gb_basin_attractor *t = &b->attr[g->attr];
				double dmin = INFINITY;
				long j;

				for (j = 0; j < t->npoints; j++)
					dmin = fmin(dmin, dist_lat(b, g->pts + 3 * i,
								   t->points + 3 * j));
				g->ok = dmin <= GB_BASIN_MERGE;
			}
		if (!g->ok)
			b->st.groups_dropped++;
	}
	for (c = 0; c < b->N; c++) {
		int16_t l = b->label[c];

		if (l >= 0)
			b->label[c] = b->grp[l].ok ? (int16_t)b->grp[l].attr : LBL_EXIT;
		else if (l != LBL_EXIT)
			b->label[c] = LBL_EXIT;
	}
	/* attractors that no group found: the seeds (their cells are then settled) */
	rc = seed_cells(b, progress, ctx, err);
	if (rc != GB_OK)
		goto out;
	b->basin_hits = 1;
	/* 3-D: first the corners of the boxes holding the periodic attractors' points, so
	 * that trajectories coming near an attractor meet fixed boxes of its label */
	if (b->n[0] > 1 && b->n[1] > 1 && b->n[2] > 1) {
		int a;

		for (a = 0; a < b->nattr && rc == GB_OK; a++) {
			const gb_basin_attractor *t = &b->attr[a];
			long j;

			if (t->type != GB_BASIN_PERIODIC)
				continue;
			for (j = 0; j < t->npoints && rc == GB_OK; j++) {
				double u[3];
				long i0[3];
				int d, e, ok = 1;

				lat_coords(b, t->points + 3 * j, u);
				for (e = 0; e < 3; e++) {
					ok &= fabs(u[e]) < U_MAX;
					i0[e] = ok ? (long)floor(u[e]) : 0;
				}
				for (d = 0; d < 8 && ok && rc == GB_OK; d++) {
					c = node_cell(b, i0[0] + (d & 1), wrap_beta(b, i0[1] + (d >> 1 & 1)),
						      i0[2] + (d >> 2 & 1));
					if (c >= 0 && b->mark[c] == 0)
						rc = list_add(b, c, &cap);
				}
			}
		}
		if (rc != GB_OK) {
			rc = gb_error_set(err, rc, "", "out of memory");
			goto out;
		}
		b->pre = b->nlist > 0;
	}
	if (b->pre) {
		/* the first round's list aside (the pre-round's cells, marked 2, are not in it) */
		long *pl = b->list;
		int16_t *po = b->oldlab;
		size_t pn = b->nlist, pc = cap, i;

		b->list = NULL;
		b->oldlab = NULL;
		b->nlist = 0;
		cap = 0;
		rc = list_first(b, progress, ctx, &cap, err);
		for (i = 0; i < b->nlist; i++)
			b->mark[b->list[i]] = 0;
		b->first = b->list;
		b->nfirst = b->nlist;
		free(b->oldlab);
		b->list = pl;
		b->oldlab = po;
		b->nlist = pn;
		cap = pc;
		b->image_round = 0;     /* the pre-round integrates */
		if (rc != GB_OK)
			goto out;
	} else {
		rc = list_first(b, progress, ctx, &cap, err);
	}
	if (rc == GB_OK && b->nlist > 0)
		list_sort(b);
out:
	free(x);
	free(lab);
	return rc;
}

gb_status gb_basin_map(gb_basin *b, gb_progress_fn progress, void *ctx, gb_error *err)
{
	double t0 = now_s();
	seq *act = NULL;
	double *xs = NULL;
	reqs q = { NULL, 0, 0 };
	size_t na = 0, k;
	long next = 0, started = 0;
	gb_status rc = GB_OK;

	if (b->mapped || b->label == NULL)
		return gb_error_set(err, GB_EINVAL, "", b->mapped ? "already mapped"
				    : "a basin of node images only");
	b->mapped = 1;
	if (b->s.method == GB_BASIN_DIRECT) {
		rc = direct_seed(b, progress, ctx, err);
		b->st.wall_map_s += now_s() - t0;
		if (rc == GB_OK && outs_make(b) != GB_OK)
			rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
		return rc;
	}
	act = malloc(GB_BASIN_BLOCK * sizeof *act);
	xs = malloc((size_t)GB_BASIN_BLOCK * 3 * ((size_t)b->s.max_iter + 2) * sizeof *xs);
	if (act == NULL || xs == NULL) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
		goto out;
	}
	/* each slot owns its buffer; finished slots are swapped behind the active ones */
	for (k = 0; k < GB_BASIN_BLOCK; k++)
		act[k].x = xs + k * 3 * ((size_t)b->s.max_iter + 2);
	for (;;) {
		size_t keep = 0;

		/* refill in cell order, skipping cells a path has labelled */
		while (na < GB_BASIN_BLOCK && next < b->N) {
			if (b->label[next] == LBL_NONE) {
				seq *s = &act[na];

				s->cell = next;
				s->n = 1;
				gb_basin_cell_state(b, next, s->x);
				na++;
				started++;
			}
			next++;
		}
		if (na == 0)
			break;
		for (k = 0; k < na; k++)
			if (seq_request(b, &act[k], &q) != GB_OK) {
				rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
				goto out;
			}
		rc = reqs_run(b, &q, progress, ctx, 0.5 * (double)next / (double)b->N, err);
		if (rc != GB_OK)
			goto out;
		/* a round with every node ready integrates nothing: ask here too (a round is
		 * at most GB_BASIN_BLOCK steps of the interpolated map, about a millisecond) */
		if (progress != NULL && progress(0.5 * (double)next / (double)b->N, ctx)) {
			rc = gb_error_set(err, GB_ECANCELED, "", "canceled");
			goto out;
		}
		for (k = 0; k < na; k++) {
			int fin;

			rc = seq_step(b, &act[k], &fin);
			if (rc != GB_OK) {
				rc = gb_error_set(err, rc, "grid", rc == GB_EINVAL
						  ? "too many groups of the interpolated map"
						  : "out of memory");
				goto out;
			}
			if (!fin) {
				/* keep its buffer: swap the structs, not the points */
				seq t = act[keep];

				act[keep] = act[k];
				act[k] = t;
				keep++;
			}
		}
		na = keep;
	}
	b->st.wall_map_s += now_s() - t0;
	t0 = now_s();
	rc = micm_settle_groups(b, progress, ctx, err);
	b->st.wall_settle_s += now_s() - t0;
	if (rc == GB_OK && outs_make(b) != GB_OK)
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
out:
	free(act);
	free(xs);
	free(q.r);
	return rc;
}

/* ---- phase 3 -------------------------------------------------------------------- */

size_t gb_basin_settle_tasks(const gb_basin *b)
{
	return (b->nlist + SETTLE_TASK_CELLS - 1) / SETTLE_TASK_CELLS;
}

static gb_status outs_make(gb_basin *b)
{
	size_t n = gb_basin_settle_tasks(b);

	if (b->out != NULL)
		return GB_OK;
	b->out = calloc(n ? n : 1, sizeof *b->out);
	if (b->out == NULL)
		return GB_ENOMEM;
	b->nout = n;
	return GB_OK;
}

gb_status gb_basin_settle_task(gb_basin *b, size_t k, gb_progress_fn progress, void *ctx,
			       gb_error *err)
{
	size_t c0 = k * SETTLE_TASK_CELLS, c1 = c0 + SETTLE_TASK_CELLS, i;
	double (*x)[3], (*img)[3];
	int16_t *lab;
	long *cl;
	size_t m;
	gb_status rc;

	if (!b->mapped || k >= gb_basin_settle_tasks(b))
		return gb_error_set(err, GB_EINVAL, "task", "no such settle task");
	if (b->out == NULL || b->nout != gb_basin_settle_tasks(b))
		return gb_error_set(err, GB_EINTERNAL, "task", "the round's outputs are missing");
	if (c1 > b->nlist)
		c1 = b->nlist;
	x = malloc((c1 - c0) * sizeof *x);
	img = malloc((c1 - c0) * sizeof *img);
	lab = malloc((c1 - c0) * sizeof *lab);
	cl = calloc(c1 - c0, sizeof *cl);      /* (gcc 12 warns on malloc here) */
	if (x == NULL || img == NULL || lab == NULL || cl == NULL) {
		free(x);
		free(img);
		free(lab);
		free(cl);
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	}
	for (i = c0, m = 0; i < c1; i++) {
		long c = b->list[i];
		double xc[3], y[3];
		int a, l = -1;

		gb_basin_cell_state(b, c, xc);
		if (b->D != NULL && b->dstate[c] == 2 && b->basin_hits) {
			for (a = 0; a < 3; a++)
				y[a] = xc[a] + b->D[3 * c + a];
			l = box_label(b, y);
		}
		if (l >= 0) {
			/* a cell of this round: no task reads it (box_label reads fixed cells) */
			b->label[c] = (int16_t)l;
			b->out[k].t.by_image++;
			b->out[k].t.hist[0]++;
			continue;
		}
		if (b->image_round) {
			b->label[c] = LBL_DEFER;    /* the reduce puts it in the next round */
			continue;
		}
		memcpy(x[m], xc, sizeof xc);
		for (a = 0; a < 3; a++)
			img[m][a] = b->D != NULL && b->dstate[c] == 2 &&
				    b->s.image_rtol <= b->s.rtol ? xc[a] + b->D[3 * c + a] : NAN;
		cl[m++] = c;
	}
	rc = true_run(b, (const double (*)[3])x, (const double (*)[3])img, cl, m, 1, lab,
		      &b->out[k], progress, ctx, err);
	if (rc == GB_OK)
		for (i = 0; i < m; i++)
			b->label[cl[i]] = lab[i];
	free(cl);
	free(x);
	free(img);
	free(lab);
	return rc;
}

gb_status gb_basin_settle_reduce(gb_basin *b, gb_progress_fn progress, void *ctx,
				 gb_error *err)
{
	long *old = NULL, *dfr = NULL, by_image = 0;
	int16_t *oldl = NULL;
	size_t n = b->nlist, k, j, cap = 0, ndef = 0;
	gb_status rc = GB_OK;

	(void)progress;
	(void)ctx;
	/* deferred cells (an image round): back to their labels, to the next round */
	for (k = 0; k < n; k++)
		ndef += b->label[b->list[k]] == LBL_DEFER;
	if (ndef > 0) {
		dfr = malloc(ndef * sizeof *dfr);
		if (dfr == NULL)
			return gb_error_set(err, GB_ENOMEM, "", "out of memory");
		for (k = 0, ndef = 0; k < n; k++)
			if (b->label[b->list[k]] == LBL_DEFER) {
				b->label[b->list[k]] = b->oldlab[k];
				dfr[ndef++] = b->list[k];
			}
	}
	/* pending cells: declare in task order, which is cell order */
	for (k = 0; k < b->nout; k++) {
		task_out *o = &b->out[k];

		by_image += o->t.by_image;
		b->st.periods += o->periods;
		b->st.steps += o->steps;
		tally_add(&b->st, &o->t);
		for (j = 0; j < o->n; j++) {
			const pend *p = &o->p[j];
			int id;

			rc = p->period > 0 ? declare_periodic(b, p->hist, p->nh, p->period,
							      p->turns, &id, err)
					   : declare_recurrent(b, p->hist, p->nh, &id, err);
			if (rc != GB_OK) {
				free(dfr);
				return rc;
			}
			b->label[p->cell] = (int16_t)id;
		}
	}
	outs_clear(b);
	b->st.settled += (long)(n - ndef);
	if (n > 0)
		b->st.settle_rounds++;
	if (b->image_round)
		b->image_rounds++;
	for (k = 0; k < n; k++)
		b->mark[b->list[k]] = 1;
	for (k = 0; k < ndef; k++)
		b->mark[dfr[k]] = 0;
	/* next round: unsettled neighbours of the cells whose label changed */
	old = b->list;
	oldl = b->oldlab;
	b->list = NULL;
	b->oldlab = NULL;
	b->nlist = 0;
	for (k = 0; k < n; k++)
		b->st.relabelled += b->label[old[k]] != oldl[k];
	if (b->image_round)
		b->image_round = ndef > 0 && by_image * 100 >= (long)n &&
				 b->image_rounds < GB_BASIN_IMAGE_ROUNDS;
	if (b->pre) {
		b->pre = 0;
		b->image_round = 1;     /* (a pre-round is made on 3-D grids only) */
		for (k = 0; k < b->nfirst && rc == GB_OK; k++)
			if (b->mark[b->first[k]] == 0 && list_add(b, b->first[k], &cap) != GB_OK)
				rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
		free(b->first);
		b->first = NULL;
		b->nfirst = 0;
	}
	if (b->s.method == GB_BASIN_MICM && b->st.settle_rounds < GB_BASIN_ROUNDS)
		for (k = 0; k < n && rc == GB_OK; k++) {
			long c = old[k], nb[26];
			int m, i;

			if (b->label[c] == oldl[k])
				continue;
			m = neighbours(b, c, nb);
			for (i = 0; i < m; i++)
				if (b->mark[nb[i]] == 0 && b->label[nb[i]] != b->label[c]) {
					rc = list_add(b, nb[i], &cap);
					if (rc != GB_OK) {
						rc = gb_error_set(err, rc, "", "out of memory");
						break;
					}
				}
		}
	/* the deferred cells: another image round while those decide cells, then integrated */
	for (k = 0; k < ndef && rc == GB_OK; k++)
		if (b->mark[dfr[k]] == 0 && list_add(b, dfr[k], &cap) != GB_OK)
			rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
	free(dfr);
	free(old);
	free(oldl);
	if (rc == GB_OK) {
		list_sort(b);
		if (outs_make(b) != GB_OK)
			rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
	}
	return rc;
}

/* ---- result --------------------------------------------------------------------- */

void gb_basin_result_clear(gb_basin_result *res)
{
	int a;

	if (res == NULL)
		return;
	free(res->labels);
	for (a = 0; a < res->nattr; a++)
		free(res->attr[a].points);
	free(res->attr);
	memset(res, 0, sizeof *res);
}

gb_status gb_basin_result_get(const gb_basin *b, gb_basin_result *res, gb_error *err)
{
	long c;
	int a;

	memset(res, 0, sizeof *res);
	res->labels = malloc((size_t)b->N * sizeof *res->labels);
	res->attr = calloc(b->nattr ? (size_t)b->nattr : 1, sizeof *res->attr);
	if (res->labels == NULL || res->attr == NULL)
		goto nomem;
	memcpy(res->shape, b->n, sizeof res->shape);
	res->ncells = b->N;
	res->beta_periodic = b->per;
	res->nattr = b->nattr;
	for (a = 0; a < b->nattr; a++) {
		res->attr[a] = b->attr[a];
		res->attr[a].cells = 0;
		res->attr[a].points = malloc(3 * (size_t)b->attr[a].npoints * sizeof(double));
		if (res->attr[a].points == NULL)
			goto nomem;
		memcpy(res->attr[a].points, b->attr[a].points,
		       3 * (size_t)b->attr[a].npoints * sizeof(double));
	}
	for (c = 0; c < b->N; c++) {
		int16_t l = b->label[c] >= 0 ? b->label[c] : GB_BASIN_UNKNOWN;
		long nb[26];
		int m, i;

		res->labels[c] = l;
		if (l >= 0)
			res->attr[l].cells++;
		else
			res->unknown++;
		m = neighbours(b, c, nb);
		for (i = 0; i < m; i++)
			if ((b->label[nb[i]] >= 0 ? b->label[nb[i]] : GB_BASIN_UNKNOWN) != l) {
				res->boundary++;
				break;
			}
	}
	for (a = 0; a < b->nattr; a++)
		res->attr[a].fraction = (double)res->attr[a].cells / (double)b->N;
	res->boundary_share = (double)res->boundary / (double)b->N;
	res->stats = b->st;
	if (b->img_nodes != NULL) {
		size_t k, nt = gb_basin_image_tasks(b);

		for (k = 0; k < nt; k++) {
			res->stats.node_images += b->img_nodes[k];
			res->stats.steps += b->img_steps[k];
		}
	}
	return GB_OK;
nomem:
	gb_basin_result_clear(res);
	return gb_error_set(err, GB_ENOMEM, "", "out of memory");
}

gb_status gb_basin_classify_state(gb_basin *b, const double x[3], int *label, gb_error *err)
{
	int16_t l = GB_BASIN_UNKNOWN;
	task_out o;
	long cell = -1;
	gb_status rc;

	memset(&o, 0, sizeof o);
	rc = true_run(b, (const double (*)[3])x, NULL, &cell, 1, 0, &l, &o, NULL, NULL, err);
	free(o.p);
	*label = l >= 0 ? l : GB_BASIN_UNKNOWN;
	return rc;
}

gb_status gb_basin_run(const gb_basin_spec *spec, gb_progress_fn progress, void *ctx,
		       gb_basin_result *res, gb_error *err)
{
	double t0 = now_s(), t;
	gb_basin *b;
	gb_status rc = GB_OK;
	size_t k, n;

	memset(res, 0, sizeof *res);
	b = gb_basin_new(spec, err);
	if (b == NULL)
		return err != NULL ? err->code : GB_EINVAL;
	t = now_s();
	n = gb_basin_image_tasks(b);
	for (k = 0; k < n && rc == GB_OK; k++)
		rc = gb_basin_image_task(b, k, progress, ctx, err);
	b->st.wall_image_s = now_s() - t;
	if (rc == GB_OK)
		rc = gb_basin_map(b, progress, ctx, err);
	t = now_s();
	while (rc == GB_OK && (n = gb_basin_settle_tasks(b)) > 0) {
		for (k = 0; k < n && rc == GB_OK; k++)
			rc = gb_basin_settle_task(b, k, progress, ctx, err);
		if (rc == GB_OK)
			rc = gb_basin_settle_reduce(b, progress, ctx, err);
	}
	b->st.wall_settle_s += now_s() - t;
	if (rc == GB_OK)
		rc = gb_basin_result_get(b, res, err);
	if (rc == GB_OK)
		res->wall_s = now_s() - t0;
	gb_basin_free(b);
	return rc;
}

/* settle tasks' outputs as bytes (basin.h): reads the structs above */
#include "core/basin_bytes.inc"
