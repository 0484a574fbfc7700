/*
 * event.h: crossings of a general section g(x, tau) = 0 (for example beta_dot = 0
 * upward), located on the dense output of each accepted step.
 *
 * After every accepted step the caller asks gb_event_find; g is evaluated at the step's
 * end (once per step), and when it changed sign in the wanted direction the crossing is
 * bracketed on the step and located by Brent's method (GSL) on the dense output, to
 * |dt| <= 1e-12 max(1, |tau|) plus the dense output's own error. One crossing per step
 * is found: g changing sign twice inside one step is missed, which hmax can prevent.
 */
#ifndef GB_EVENT_H
#define GB_EVENT_H

#include "core/ode.h"
#include "core/status.h"

typedef double (*gb_event_fn)(double t, const double *x, void *ctx);

typedef struct gb_event {
	gb_event_fn g;     /* the section function */
	void *ctx;         /* for g, borrowed */
	int direction;     /* +1: g goes up through 0, -1: down, 0: either */
	double g_prev;     /* g at the end of the previous step */
	int started;       /* g_prev is valid */
	double *xbuf;      /* dim doubles of scratch, caller-owned */
} gb_event;

/* Start at the driver's current point (evaluates g there). */
void gb_event_start(gb_event *ev, const gb_ode *ode);

/*
 * Look for a crossing in the last step of ode. Returns 1 with *t_cross and x_cross
 * (dim doubles) filled, 0 when none, < 0 when the root finder failed.
 */
int gb_event_find(gb_event *ev, gb_ode *ode, double *t_cross, double *x_cross);

#endif
