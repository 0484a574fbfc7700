/*
 * history.c: ring buffer of steps, each kept as its values at the 8 Chebyshev points
 * of the second kind (the step's ends included), theta_j = (1 - cos(pi j / 7)) / 2,
 * evaluated by the barycentric formula with weights (-1)^j, halved at the ends
 * (Berrut and Trefethen, SIAM Review 46, 2004): stable, O(8 dim) per evaluation.
 */
#include "core/history.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>

#define NODES 8

struct gb_history {
	size_t dim;          /* dimension */
	double span;         /* time to keep behind the newest step */
	double t0;           /* start: phi before it */
	gb_history_fn phi;   /* initial function */
	void *ctx;           /* for phi, borrowed */
	size_t cap;          /* slots in the ring */
	size_t head;         /* index of the oldest kept step */
	size_t count;        /* kept steps */
	double *ta, *tb;     /* step i covers [ta[i], tb[i]] */
	double *val;         /* NODES * dim values of step i at val + i * NODES * dim */
	double node[NODES];  /* the Chebyshev points in [0, 1] */
};

gb_history *gb_history_new(size_t dim, double span, double t0, gb_history_fn phi,
			   void *ctx, gb_error *err)
{
	gb_history *h;
	int j;

	if (dim == 0 || !(span > 0) || !isfinite(span) || !isfinite(t0) || phi == NULL) {
		gb_error_set(err, GB_EINVAL, "", "bad history arguments");
		return NULL;
	}
	h = calloc(1, sizeof *h);
	if (h == NULL) {
		gb_error_set(err, GB_ENOMEM, "", "out of memory for the history");
		return NULL;
	}
	h->dim = dim;
	h->span = span;
	h->t0 = t0;
	h->phi = phi;
	h->ctx = ctx;
	for (j = 0; j < NODES; j++)
		h->node[j] = 0.5 * (1 - cos(M_PI * j / (NODES - 1)));
	return h;
}

void gb_history_free(gb_history *h)
{
	if (h == NULL)
		return;
	free(h->ta);
	free(h->tb);
	free(h->val);
	free(h);
}

static size_t slot(const gb_history *h, size_t i)
{
	return (h->head + i) % h->cap;
}

/* Double the ring, unrolling it so that the oldest step is at slot 0. */
static gb_status grow(gb_history *h)
{
	size_t ncap = h->cap ? 2 * h->cap : 64, i, w = NODES * h->dim;
	double *ta, *tb, *val;

	if ((double)ncap * (double)(w + 2) * sizeof(double) > GB_HISTORY_BYTES_MAX)
		return GB_ESTEP;
	ta = malloc(ncap * sizeof *ta);
	tb = malloc(ncap * sizeof *tb);
	val = malloc(ncap * w * sizeof *val);
	if (ta == NULL || tb == NULL || val == NULL) {
		free(ta);
		free(tb);
		free(val);
		return GB_ENOMEM;
	}
	for (i = 0; i < h->count; i++) {
		size_t s = slot(h, i);

		ta[i] = h->ta[s];
		tb[i] = h->tb[s];
		memcpy(val + i * w, h->val + s * w, w * sizeof *val);
	}
	free(h->ta);
	free(h->tb);
	free(h->val);
	h->ta = ta;
	h->tb = tb;
	h->val = val;
	h->cap = ncap;
	h->head = 0;
	return GB_OK;
}

gb_status gb_history_push(gb_history *h, gb_ode *ode)
{
	double ta = gb_ode_t_prev(ode), tb = gb_ode_t(ode), *v;
	size_t s, w = NODES * h->dim;
	gb_status rc;
	int j;

	/* Forget steps that ended more than span before the new step's start: the dense
	 * output of the new step may still evaluate the RHS on [ta, tb], and so ask for
	 * times down to ta - span. */
	while (h->count > 0 && h->tb[slot(h, 0)] < ta - h->span) {
		h->head = slot(h, 1);
		h->count--;
	}
	if (h->count == h->cap) {
		rc = grow(h);
		if (rc != GB_OK)
			return rc;
	}
	s = slot(h, h->count);
	h->ta[s] = ta;
	h->tb[s] = tb;
	v = h->val + s * w;
	for (j = 0; j < NODES; j++) {
		double t = j == NODES - 1 ? tb : ta + (tb - ta) * h->node[j];

		rc = gb_ode_dense(ode, t, v + (size_t)j * h->dim);
		if (rc != GB_OK)
			return rc;
	}
	h->count++;
	return GB_OK;
}

double gb_history_t_end(const gb_history *h)
{
	return h->count ? h->tb[slot(h, h->count - 1)] : h->t0;
}

gb_status gb_history_eval(const gb_history *h, double t, double *x)
{
	size_t lo = 0, hi, s, i, n = h->dim;
	double th, wsum = 0, c[NODES];
	const double *v;
	int j;

	if (t < h->t0) {
		h->phi(t, x, h->ctx);
		return GB_OK;
	}
	if (h->count == 0 && t == h->t0) {
		h->phi(t, x, h->ctx);
		return GB_OK;
	}
	if (h->count == 0 || t > gb_history_t_end(h) || t < h->ta[slot(h, 0)])
		return GB_EINVAL;
	hi = h->count - 1;              /* the last step with ta <= t: binary search */
	while (lo < hi) {
		size_t mid = (lo + hi + 1) / 2;

		if (h->ta[slot(h, mid)] <= t)
			lo = mid;
		else
			hi = mid - 1;
	}
	s = slot(h, lo);
	v = h->val + s * NODES * n;
	th = (h->tb[s] > h->ta[s]) ? (t - h->ta[s]) / (h->tb[s] - h->ta[s]) : 0;
	for (j = 0; j < NODES; j++) {
		double d = th - h->node[j], wj = (j % 2 ? -1.0 : 1.0) *
			   ((j == 0 || j == NODES - 1) ? 0.5 : 1.0);

		if (d == 0) {           /* on a node */
			memcpy(x, v + (size_t)j * n, n * sizeof *x);
			return GB_OK;
		}
		c[j] = wj / d;
		wsum += c[j];
	}
	for (i = 0; i < n; i++) {
		double a = 0;

		for (j = 0; j < NODES; j++)
			a += c[j] * v[(size_t)j * n + i];
		x[i] = a / wsum;
	}
	return GB_OK;
}

gb_status gb_history_eval_rate(const gb_history *h, double t, size_t i, double *v)
{
	size_t lo = 0, hi, s, n = h->dim;
	double th, len, wsum = 0, p = 0, num = 0, c[NODES];
	const double *val;
	int j, on = -1;

	if (i >= n || h->count == 0 || t > gb_history_t_end(h) || t < h->ta[slot(h, 0)])
		return GB_EINVAL;
	hi = h->count - 1;
	while (lo < hi) {
		size_t mid = (lo + hi + 1) / 2;

		if (h->ta[slot(h, mid)] <= t)
			lo = mid;
		else
			hi = mid - 1;
	}
	s = slot(h, lo);
	val = h->val + s * NODES * n;
	len = h->tb[s] - h->ta[s];
	if (!(len > 0))
		return GB_EINVAL;
	th = (t - h->ta[s]) / len;
	for (j = 0; j < NODES; j++) {
		double d = th - h->node[j], wj = (j % 2 ? -1.0 : 1.0) *
			   ((j == 0 || j == NODES - 1) ? 0.5 : 1.0);

		if (d == 0) {
			on = j;
			break;
		}
		c[j] = wj / d;
		wsum += c[j];
		p += c[j] * val[(size_t)j * n + i];
	}
	if (on < 0) {                    /* p'(th) = sum c_j (p - v_j) / (th - th_j) / sum c_j */
		p /= wsum;
		for (j = 0; j < NODES; j++)
			num += c[j] * (p - val[(size_t)j * n + i]) / (th - h->node[j]);
		*v = num / wsum / len;
		return GB_OK;
	}
	/* on node k: p'(th_k) = -sum_{j != k} (w_j / w_k) (v_k - v_j) / (th_k - th_j) */
	{
		double wk = (on % 2 ? -1.0 : 1.0) * ((on == 0 || on == NODES - 1) ? 0.5 : 1.0);

		for (j = 0; j < NODES; j++) {
			double wj = (j % 2 ? -1.0 : 1.0) * ((j == 0 || j == NODES - 1) ? 0.5 : 1.0);

			if (j == on)
				continue;
			num += (wj / wk) * (val[(size_t)on * n + i] - val[(size_t)j * n + i]) /
			       (h->node[on] - h->node[j]);
		}
		*v = -num / len;
	}
	return GB_OK;
}

size_t gb_history_count(const gb_history *h)
{
	return h->count;
}
