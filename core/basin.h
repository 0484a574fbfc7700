/*
 * basin.h: basins of attraction of the stroboscopic map P (one forcing period T from
 * tau0 = phase T, tau0 = 0 by default) on a grid of states (x1, beta, beta_dot), by
 * modified interpolated cell mapping (MICM: Tongue 1987, Ge and Lee 1997) or by direct
 * integration of every cell.
 *
 * The grid. Each axis is a range {from, to, count} (count evenly spaced points, both ends
 * included) or one fixed value (count 1). A cell is one grid point; labels are per cell,
 * in the order index = (i_x1 n_beta + i_beta) n_betadot + i_betadot. A beta range of width
 * 2 pi (within 1e-4) is periodic: its first and last points are the same state modulo 2 pi.
 *
 * The lattice. Node images are kept on a 3-D lattice aligned with the grid: origin the
 * axes' `from`, spacing their step; a fixed axis of a section scene gets the spacing
 * fixed_step (default: the smallest step of the ranged axes), so a scene is a plane of
 * lattice nodes. The grid's nodes are stored densely (3 doubles a cell); any other node
 * that an interpolated trajectory needs (off a scene's plane, outside the box) is made
 * lazily and kept in a hash table. beta is reduced modulo 2 pi before the lookup (the
 * map is 2 pi-periodic in beta); the displacement D(x) = P(x) - x of a node is stored with
 * beta unwrapped, so the interpolated map carries the winding.
 *
 * MICM, in three phases:
 *   1. node images (tasks): D at every grid node by the batched dop853 (core/batch.h),
 *      gb_basin_image_task(k) for k < gb_basin_image_tasks(), in any order or in
 *      parallel (distinct tasks write distinct nodes).
 *   2. the interpolated map (sequential, memory lookups): from every cell, in index order
 *      and in lockstep blocks of GB_BASIN_BLOCK starts (their missing lattice nodes are
 *      integrated together), x <- x + D(x) with D trilinear over the lattice box holding
 *      x, until the sequence closes (a point within GB_BASIN_CLOSE lattice units, max-norm,
 *      beta modulo 2 pi, of an earlier point: a periodic group with its period and turns)
 *      or joins a classified path (its nearest node, within GB_BASIN_JOIN, holds a label;
 *      the nodes next to a classified sequence's points get its label). Groups closer than
 *      GB_BASIN_MERGE lattice units are one group. Each group is then settled by true
 *      integration from its first point (below); a group whose attractor lies farther
 *      than GB_BASIN_MERGE from it (an interpolated saddle, an artefact of the
 *      interpolation) is dropped and its cells are integrated.
 *      Then SEEDS (64) cells spread evenly over the grid are integrated (declaring
 *      attractors), so that attractors no group found are known before settling.
 *   3. settling (tasks, rounds): the cells that have a neighbour (the 3^d - 1 around it
 *      on the grid, beta wrapping when periodic) of another label, and the cells of
 *      dropped groups or whose sequence failed, are settled on the true map; after a
 *      round, the unsettled neighbours of every cell whose label changed are added, until
 *      no cell is added (or GB_BASIN_ROUNDS rounds). On a 3-D grid a round before
 *      these integrates the corners of the lattice boxes that hold the periodic
 *      attractors' points (so that trajectories coming near an attractor meet fixed
 *      boxes of its label even where the map's cells there are to be settled, as after
 *      a dropped group); then come image rounds: a cell whose node image lies in a lattice box whose 8 corners are
 *      fixed cells of one label (fixed: not in the round, label >= 0; in the first round
 *      those have no neighbour of another label, so the box lies a cell or more inside a
 *      basin of the map) takes that label with no integration; the others wait for the
 *      next round, when the cells decided so far are fixed too. Image rounds repeat while
 *      one decides >= 1 % of its cells (at most GB_BASIN_IMAGE_ROUNDS); then the rest is
 *      integrated. gb_basin_settle_task(k) for k < gb_basin_settle_tasks() in any order or
 *      in parallel, then gb_basin_settle_reduce() (sequential), which says whether
 *      another round is needed.
 *      Measured (`gimbal bench basins --settle 101`, x1 in [-2, 2], 2 workers, CPU
 *      seconds on a loaded machine, against the settling before the boxes, which took
 *      2 periods a call and decided only near an attractor or by 3 basin hits): at
 *      gamma 2.9 settling 105.2 -> 35.9 s, periods 3,423,776 -> 1,155,619 (5.06 -> 1.71
 *      a settled cell; 264,280 cells decided by their image, 411,691 by a box); at
 *      gamma 2.91 79.6 -> 29.8 s, periods 2,581,586 -> 956,053; the labels of 3000
 *      random cells agree with true integration (gb_basin_classify_state) on 3000
 *      before and after, at both gammas.
 *
 * `direct` skips phases 1 and 2: a few cells spread over the grid are integrated first
 * to find attractors (sequentially), then every cell is one settle task's work.
 *
 * Node images' tolerance. A node image only has to land in the right lattice box for
 * the interpolated map, so phase 1 and the lazy nodes integrate at spec.image_rtol
 * (default GB_BASIN_IMAGE_RTOL), looser than the true integration's rtol. Measured at
 * gamma 2.9 against `direct` at rtol 1e-8 (the scenes of tests/bench): the labels of
 * the 101^2 section scene agree on 99.94 % of the cells with images at 1e-8 and on
 * 99.96 .. 99.99 % with images at 1e-7 .. 1e-3; those of the 31^3 grid on 99.99 % and
 * 100 %. One period at rtol 1e-5 costs 91 steps against 206 at 1e-8 (2.0 times the node
 * images per CPU second); its error exceeds 0.1 cell of the 303^3 lattice for 0.27 % of
 * random states (1e-6: 0.02 %), near-boundary states whose cells are settled. Settling
 * starts from the cell's own state when image_rtol > rtol (a loose image as its first
 * sample lost 0.2 .. 3 % of the labels), and it and every verification integrate at
 * rtol.
 *
 * True integration of a cell (settling): from its node image P(x) when phase 2 made one
 * at the true tolerance (image_rtol <= rtol: that period is not integrated again), else
 * from x, the batched dop853 in calls of
 * GB_BASIN_ROUND_PERIODS periods (each call restarts at tau0 from the section state,
 * since the flow is T-periodic; a lane that is decided is refilled with the next cell),
 * until the state is within `capture` (max-norm, beta
 * modulo 2 pi) of a point of a known attractor on two consecutive section samples (four
 * for a recurrent set, within 10 capture), or (MICM, 3-D) one sample lies in a lattice box
 * whose 8 corners are fixed cells of one label (as the image rounds' test), or (MICM) it
 * is next to grid cells of one
 * label on 3 consecutive samples (within GB_BASIN_JOIN lattice units of a cell whose label
 * is fixed for the round: an interior cell of the interpolated map or one settled in an
 * earlier round; the basin hits of Attractors.jl), or its last 32 samples repeat with a period
 * p <= 16 within 1e-6 (gb_section_classify), or max_periods pass (a recurrent set). A
 * periodic candidate is refined by shooting (core/shooting.h, q = p, its turns): kept when
 * Newton converges and every multiplier is inside the unit circle (verified), dropped
 * when it is unstable (an exact unstable orbit such as the equilibria (0, 0, 0) and
 * (0, pi, 0), which sit on grid nodes: their own cell is labelled GB_BASIN_UNKNOWN). The
 * same orbit is never counted twice: a candidate is an existing attractor when it has the
 * same period and one of its points is within 1e-5 of one of the existing one's points
 * (beta modulo 2 pi: any shift along the orbit). Within a settle task no attractor is
 * declared: a cell that finds a new one is kept pending and the reduce declares the
 * pending cells in cell order, so the labels do not depend on the tasks' order, their
 * number or the number of workers.
 *
 * Given attractors (spec.given, e.g. those of a larger region for a zoom window, whose
 * attractors may lie outside it): attractors 0 .. ngiven - 1 before anything runs, so
 * trajectories are captured by them as by found ones and a group or a candidate on one of
 * them is that one (the same-orbit test); attractors the given ones miss are still found
 * and follow them.
 *
 * Each lane of the batched stepper has its own step control and no lane reads another,
 * so a cell's trajectory is the same in any block; every ISA path gives bitwise the same
 * numbers (batch.h). Results are therefore identical for any task order and worker count.
 *
 * Section phase: spec.phase (a fraction of T): P is the flow over one period from
 * tau0 = phase T, states and node images are section states at tau0 + n T, every
 * integration (the batched stepper's lanes, gb_batch_opts.t0; each settling round; the
 * shooting of candidates and of given attractors, gb_shooting_spec.t0_shift) starts at
 * tau0. Phase 0 gives the numbers of the build before phases, bit for bit. Torque: the
 * spec's open-loop torque (core/torque.h) in every integration; the map must stay that of
 * a T-periodic system, so the torque must repeat with T from tau0 on
 * (gb_shooting_torque_fits with t0 = tau0: t_on <= tau0; a constant, omega = k eta, or a
 * square wave of k / T cycles per tau unit).
 * Cancel: the progress callback is called between batched calls (at most 2
 * GB_BASIN_LANES node images, or GB_BASIN_LANES trajectories over GB_BASIN_ROUND_PERIODS
 * periods: a few ms each; an image round's task integrates nothing), after every round of the interpolated map and every 65536
 * cells of a pass over the grid; a non-zero return stops with GB_ECANCELED.
 * gb_basin_result_get's pass over the grid (the boundary count) takes no callback.
 *
 * Thread-safety: one gb_basin; image tasks may run concurrently with each other, settle
 * tasks with each other; everything else is sequential. No global state.
 */
#ifndef GB_BASIN_H
#define GB_BASIN_H

#include <stddef.h>
#include <stdint.h>

#include "core/batch.h"
#include "core/model.h"
#include "core/status.h"
#include "core/torque.h"

#define GB_BASIN_CELLS_MAX 100000000L /* cells of one grid */
#define GB_BASIN_ATTR_MAX 250         /* attractors of one map */
#define GB_BASIN_UNKNOWN (-1)         /* label: no attractor (an unstable orbit, a failure) */

#define GB_BASIN_CLOSE 0.15           /* closure radius of a sequence, lattice units */
#define GB_BASIN_JOIN 0.3             /* join / path-marking radius, lattice units */
#define GB_BASIN_MERGE 1.0            /* merge radius of groups, lattice units */
#define GB_BASIN_BLOCK 1024           /* starts iterated in lockstep (phase 2) */
#define GB_BASIN_LANES 64             /* trajectories per batched call */
#define GB_BASIN_ROUND_PERIODS 1      /* periods per batched call of settling */
#define GB_BASIN_IMAGE_ROUNDS 50      /* settling rounds by node images, at most */
#define GB_BASIN_ROUNDS 200           /* settling rounds, at most */
#define GB_BASIN_TASK_CELLS 2048      /* cells per settle task (default) */
#define GB_BASIN_IMAGE_TASK_CELLS 8192 /* cells per image task (default) */
#define GB_BASIN_IMAGE_ALIGN 128      /* cells of phase 1's lockstep block: pieces of
				       * phase 1 start at multiples of it */
#define GB_BASIN_HIST 32              /* section samples kept for period detection */
#define GB_BASIN_IMAGE_RTOL 1e-5      /* default rtol of the node images */
#define GB_BASIN_GIVEN_MAX 32         /* attractors given in a spec */
#define GB_BASIN_GIVEN_PERIOD 16      /* points of a given orbit, at most */
#define GB_BASIN_GIVEN_TOL 1e-2       /* given points vs the refined orbit (max norm) */
#define GB_BASIN_PHIST 8              /* bins of gb_basin_stats.periods_hist */

typedef enum gb_basin_method {
	GB_BASIN_MICM = 0,     /* interpolated map, true integration where it matters */
	GB_BASIN_DIRECT        /* every cell integrated */
} gb_basin_method;

typedef enum gb_basin_type {
	GB_BASIN_PERIODIC = 0, /* a periodic point of the map (modulo 2 pi in beta) */
	GB_BASIN_RECURRENT     /* no period <= 16 found: a chaotic set, an invariant circle */
} gb_basin_type;

typedef struct gb_basin_axis {
	double from;           /* first value (the value, when count is 1) */
	double to;             /* last value, > from when count > 1 */
	long count;            /* points, >= 1 */
} gb_basin_axis;

struct gb_basin_attractor;

typedef struct gb_basin_spec {
	gb_model model;              /* parameters (checked) */
	gb_basin_axis axis[3];       /* x1, beta, beta_dot */
	gb_basin_method method;      /* MICM or direct */
	double rtol, atol;           /* batched dop853's tolerances (0: 1e-8, 1e-10) */
	double image_rtol;           /* the node images' rtol, in (0, 1e-3] (atol scaled
				      * as atol / rtol; 0: GB_BASIN_IMAGE_RTOL) */
	gb_batch_isa isa;            /* its path (AUTO: the widest) */
	double fixed_step;           /* lattice spacing of a fixed axis (0: the smallest
				      * step of the ranged axes) */
	double capture;              /* capture radius of a known attractor (0: 1e-2) */
	long max_periods;            /* periods a cell is integrated at most (0: 400) */
	int max_iter;                /* steps of an interpolated sequence (0: 200) */
	int lazy;                    /* MICM: skip phase 1, make every node on demand */
	long task_cells;             /* cells per image task and per settle task (0: 8192
				      * and 2048); the labels do not depend on it */
	gb_torque torque;            /* open-loop torque (zeroed: none), T-periodic from
				      * tau0 = phase T on */
	double phase;                /* section phase in [0, 1): the map samples at
				      * tau = (phase + n) T (0: tau = n T) */
	int ngiven;                  /* attractors given, 0 .. GB_BASIN_GIVEN_MAX */
	int images_only;             /* 1: for gb_basin_image_range only (a process that
				      * computes node images for another): no per-cell
				      * arrays, no attractors; every other phase refuses */
	const struct gb_basin_attractor *given; /* ngiven verified attractors (made by
				      * gb_basin_given_verify; copied by gb_basin_new): they
				      * are attractors 0 .. ngiven - 1, found ones follow */
} gb_basin_spec;

typedef struct gb_basin_attractor {
	gb_basin_type type;    /* periodic or recurrent */
	int period;            /* periods of T (0 for a recurrent set) */
	long turns;            /* turns of beta over one cycle of `period` periods */
	double winding;        /* turns of beta per period (turns / period, or the mean) */
	long npoints;          /* section points held */
	double *points;        /* 3 npoints, beta in [-pi, pi) */
	double mult_max;       /* largest multiplier modulus (periodic; NAN otherwise) */
	double residual;       /* shooting's closing residual (periodic) */
	int verified;          /* 1: shooting converged, every |mu| < 1 (or a recurrent set
				* that revisited itself) */
	int given;             /* 1: given in the spec (gb_basin_given_verify) */
	long cells;            /* cells labelled with it */
	double fraction;       /* cells / all cells */
} gb_basin_attractor;

typedef struct gb_basin_stats {
	long node_images;      /* nodes integrated over one period, grid nodes */
	long lazy_images;      /* of them, off-grid nodes made on demand */
	long groups;           /* periodic groups of the interpolated map */
	long groups_dropped;   /* groups whose attractor lay elsewhere or was unstable */
	long candidates_dropped; /* unstable or failed candidates of true integration */
	long settled;          /* cells integrated on the true map */
	long settle_rounds;    /* settling rounds */
	long periods;          /* periods integrated, over every trajectory */
	long interp_steps;     /* steps of the interpolated map */
	unsigned long steps;   /* accepted steps of the batched stepper */
	double wall_image_s;   /* time in phase 1 */
	double wall_map_s;     /* time in phase 2 (with its lazy images) */
	double wall_settle_s;  /* time in phase 3 */
	/* how the settled cells (and the groups' and seeds' starts) were decided */
	long by_attractor;     /* captured near a known attractor's points */
	long by_basin;         /* next to cells of one fixed label (basin hits) */
	long by_image;         /* MICM: the node image alone (no period integrated) */
	long by_period;        /* a period found, or max_periods (a recurrent set), or a
				* failed integration */
	long periods_hist[GB_BASIN_PHIST]; /* trajectories by periods integrated: 0 .. 6,
				* the last bin 7 or more */
	long relabelled;       /* settled cells whose label changed (MICM: the map's was
				* wrong, or a cell of a dropped group) */
} gb_basin_stats;

typedef struct gb_basin_result {
	long shape[3];               /* counts of x1, beta, beta_dot */
	long ncells;                 /* product of shape */
	int16_t *labels;             /* ncells labels: attractor index or GB_BASIN_UNKNOWN */
	int nattr;                   /* attractors */
	gb_basin_attractor *attr;    /* nattr of them, in the order found */
	long unknown;                /* cells labelled GB_BASIN_UNKNOWN */
	long boundary;               /* cells with a neighbour of another label */
	double boundary_share;       /* boundary / ncells */
	int beta_periodic;           /* 1 when the beta range spans 2 pi */
	gb_basin_stats stats;        /* cost */
	double wall_s;               /* wall time of gb_basin_run (or up to get) */
} gb_basin_result;

typedef struct gb_basin gb_basin;

/*
 * A basin computation for spec (copied). Allocates the labels and the grid's node
 * images (24 bytes a cell for MICM). Returns NULL with err filled: GB_EINVAL (err->field
 * "model/...", "grid/x1", "grid/beta", "grid/beta_dot" or the option's name) or GB_ENOMEM.
 */
gb_basin *gb_basin_new(const gb_basin_spec *spec, gb_error *err);
void gb_basin_free(gb_basin *b);

/* Phase 1: the number of image tasks (0 for direct and lazy), and one of them. */
size_t gb_basin_image_tasks(const gb_basin *b);
gb_status gb_basin_image_task(gb_basin *b, size_t k, gb_progress_fn progress, void *ctx,
			      gb_error *err);

/*
 * Phase 1 in pieces that can run in another process (`gimbal run --mpi` slabs): the node
 * images of cells [c0, c1) into D (3 (c1 - c0) doubles: P(x) - x, beta unwrapped; NAN
 * where the integration failed) and state (c1 - c0 bytes: 2 made, 3 failed), the
 * accepted steps added to *steps. c0 a multiple of GB_BASIN_IMAGE_ALIGN, c1 one too or
 * the grid's cells: the lockstep blocks are then those of the image tasks (which start at
 * multiples of it), so any split gives the image tasks' bits and step count. Reads b
 * only (any gb_basin of the spec, images_only or not): concurrent calls are safe. No
 * allocation beyond images_run's. GB_EINVAL for a range that is not such a piece (or a
 * method without phase 1: direct, lazy), GB_ECANCELED, GB_ENOMEM.
 *
 * gb_basin_image_load: such a piece (from gb_basin_image_range of the same spec) into b's
 * grid instead of running the image tasks that cover it; counts node images and steps as
 * those tasks would. Before gb_basin_map only; GB_EINVAL for a bad range or a state byte
 * other than 2 or 3 (the bytes are copied, nothing else is checked: they are trusted to
 * come from this build, which the caller checks).
 */
gb_status gb_basin_image_range(const gb_basin *b, long c0, long c1, double *D,
			       uint8_t *state, unsigned long *steps, gb_progress_fn progress,
			       void *ctx, gb_error *err);
gb_status gb_basin_image_load(gb_basin *b, long c0, long c1, const double *D,
			      const uint8_t *state, unsigned long steps, gb_error *err);

/* Phase 2 (MICM; a no-op for direct, which seeds its attractors here instead). */
gb_status gb_basin_map(gb_basin *b, gb_progress_fn progress, void *ctx, gb_error *err);

/* Phase 3: the tasks of the current round (0: done), one of them, and the reduce. */
size_t gb_basin_settle_tasks(const gb_basin *b);
gb_status gb_basin_settle_task(gb_basin *b, size_t k, gb_progress_fn progress, void *ctx,
			       gb_error *err);
gb_status gb_basin_settle_reduce(gb_basin *b, gb_progress_fn progress, void *ctx,
				 gb_error *err);

/*
 * A settle task's output as bytes (core/basin_bytes.inc), for processes that each hold a
 * copy of the basin in the same state (same spec and node images, the same rounds so
 * far: `gimbal run --mpi` ranks) and share a round's tasks. gb_basin_settle_task_save,
 * after gb_basin_settle_task(b, k) returned GB_OK: the labels it gave its cells and what
 * the reduce needs of it into *bytes (malloc'd, *len bytes; native byte order).
 * gb_basin_settle_task_load: such bytes of task k of this round into b in place of
 * running it (loading a task that ran here puts back the same); once every task of the
 * round ran or was loaded, gb_basin_settle_reduce gives the state of a process that ran
 * them all, bit for bit. GB_EINVAL for a task that is not the round's or bytes that are
 * not its output (sizes, cells, labels checked; nothing is changed then), GB_ENOMEM.
 * Not concurrently with a settle task of the same k.
 */
gb_status gb_basin_settle_task_save(const gb_basin *b, size_t k, unsigned char **bytes,
				    size_t *len, gb_error *err);
gb_status gb_basin_settle_task_load(gb_basin *b, size_t k, const unsigned char *bytes,
				    size_t len, gb_error *err);

/* The result (caller-owned; free with gb_basin_result_clear). GB_OK or GB_ENOMEM. */
gb_status gb_basin_result_get(const gb_basin *b, gb_basin_result *res, gb_error *err);
void gb_basin_result_clear(gb_basin_result *res);

/* Every phase in order on the calling thread. Returns as the phases. */
gb_status gb_basin_run(const gb_basin_spec *spec, gb_progress_fn progress, void *ctx,
		       gb_basin_result *res, gb_error *err);

/*
 * A given attractor: p states (1 <= p <= GB_BASIN_GIVEN_PERIOD) of a periodic orbit of the
 * map at section phase `phase` (in [0, 1), as gb_basin_spec.phase) of model m with torque
 * (NULL: none; the job's, T-periodic from phase T) in map order (P(x_k) = x_{k+1 mod p},
 * beta modulo 2 pi), checked on the true map: shooting (core/shooting.h, q = p, the
 * winding inferred from P^p of x_0, dop853 at rtol 1e-10) from x_0 must converge, every
 * multiplier must lie inside the unit circle, and each refined point must be within
 * GB_BASIN_GIVEN_TOL (max norm, beta modulo 2 pi) of the given one (so p is the orbit's
 * least period: no point repeats an earlier one). Fills *out (points refined, beta in
 * [-pi, pi); verified = given = 1; free out->points). A few ms a period; no callback.
 * Returns GB_OK; GB_EINVAL with err->msg saying which test failed (out untouched);
 * GB_ENOMEM.
 */
gb_status gb_basin_given_verify(const gb_model *m, const gb_torque *torque, double phase,
				const double *points, int p, struct gb_basin_attractor *out,
				gb_error *err);

/* The state of cell index (its grid point). */
void gb_basin_cell_state(const gb_basin *b, long index, double x[3]);

/*
 * The attractor of a state by true integration against the attractors found so far (no
 * new one is declared): its index, or GB_BASIN_UNKNOWN when none captured it within
 * max_periods. Only the capture near an attractor's points decides (not the labels of
 * the grid's cells, as settling may): an independent label for cross-checks (the direct
 * label of a random cell). Sequential.
 */
gb_status gb_basin_classify_state(gb_basin *b, const double x[3], int *label, gb_error *err);

#endif
