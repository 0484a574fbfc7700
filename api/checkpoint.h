/*
 * checkpoint.h: the checkpoints of long single-task jobs as bytes (checkpoint.c), private
 * to api/: a kind's task sets them up from its sink (api.h, gb_task_sink) and core's
 * hooks do the rest.
 */
#ifndef GB_API_CHECKPOINT_H
#define GB_API_CHECKPOINT_H

#include <stdint.h>

#include "api/internal.h"
#include "core/continuation.h"
#include "core/ihb.h"
#include "core/simulate.h"

/* What a checkpoint's bytes hold (their header's tag). */
enum { GB_CKPT_CONT = 1, GB_CKPT_SIM = 2, GB_CKPT_IHBC = 3 };

/* The header of a checkpoint: magic, tag and two struct sizes of this build; get: 0 when
 * the bytes start with exactly that header, else -1. */
void gb_ckpt_header_put(gb_wire *w, uint32_t tag, uint32_t size_a, uint32_t size_b);
int gb_ckpt_header_get(gb_wire_rd *r, uint32_t tag, uint32_t size_a, uint32_t size_b);

/* When to save: every `every` seconds (0: never) of the monotonic clock. */
typedef struct gb_ckpt_clock {
	double every;            /* seconds between two saves; 0: no saves */
	double last;             /* the last save, or the start */
	unsigned long saves;     /* saves made */
} gb_ckpt_clock;

void gb_ckpt_clock_start(gb_ckpt_clock *c, double every);
/* 1 (and the clock restarted) when a save is due. */
int gb_ckpt_due(gb_ckpt_clock *c);

/* The checkpoints of one continuation: its save hook's context and the decoded state. */
typedef struct gb_ckpt_cont {
	gb_progress_fn rp;       /* the task's report pair (its sink) */
	void *rctx;
	gb_ckpt_clock clock;     /* when to save */
	int resumed;             /* s->resume was set from the sink's bytes */
	gb_cont_snap snap;       /* the decoded state (pointing into res, buf, dn) */
	gb_cont_result res;      /* its branches (owned) */
	gb_cont_point *buf, *dn; /* its side's points (owned; NULL when in res) */
} gb_ckpt_cont;

/*
 * Set s->save, s->save_ctx (when the sink keeps checkpoints) and s->resume (when it holds
 * the bytes of a state that decodes for s; bytes that do not are noted and ignored) from
 * the sink of the report pair (rp, rctx). k must outlive gb_cont_run; clear it after.
 */
void gb_ckpt_cont_init(gb_ckpt_cont *k, gb_cont_spec *s, gb_progress_fn rp, void *rctx);
/* After gb_cont_run returned rc (err its error): the note of what the resume took over,
 * or that the state did not fit (none when there was no resume). */
void gb_ckpt_cont_resumed(gb_ckpt_cont *k, const gb_error *err, gb_status rc);
void gb_ckpt_cont_clear(gb_ckpt_cont *k);

/* The checkpoints of one continuation on the IHB equations, as those above. */
typedef struct gb_ckpt_ihbc {
	gb_progress_fn rp;       /* the task's report pair (its sink) */
	void *rctx;
	gb_ckpt_clock clock;     /* when to save */
	int resumed;             /* s->resume was set from the sink's bytes */
	gb_ihb_cont_snap snap;   /* the decoded state (pointing into the arrays below) */
	gb_cont_result res;      /* its bifurcations and counters */
	gb_cont_point *pts, *p0; /* its points (owned) */
	double *y, *t;           /* its point and tangent (owned) */
	int bside[GB_CONT_BIF_MAX];
} gb_ckpt_ihbc;

void gb_ckpt_ihbc_init(gb_ckpt_ihbc *k, gb_ihb_cont_spec *s, gb_progress_fn rp, void *rctx);
void gb_ckpt_ihbc_resumed(gb_ckpt_ihbc *k, const gb_error *err, gb_status rc);
void gb_ckpt_ihbc_clear(gb_ckpt_ihbc *k);

/* The checkpoints of one simulate run, as those of a continuation. */
typedef struct gb_ckpt_sim {
	gb_progress_fn rp;       /* the task's report pair (its sink) */
	void *rctx;
	gb_ckpt_clock clock;     /* when to save */
	int resumed;             /* s->resume was set from the sink's bytes */
	gb_sim_snap snap;        /* the decoded state (pointing into runs) */
	gb_sim_run *runs;        /* its integrations (owned, with their arrays) */
	int nruns;
} gb_ckpt_sim;

void gb_ckpt_sim_init(gb_ckpt_sim *k, gb_simulate_spec *s, gb_progress_fn rp, void *rctx);
void gb_ckpt_sim_resumed(gb_ckpt_sim *k, const gb_error *err, gb_status rc);
void gb_ckpt_sim_clear(gb_ckpt_sim *k);

#endif
