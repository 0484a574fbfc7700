/*
 * dop853.c: the Dormand-Prince 8(5,3) method of Hairer's DOP853 (Hairer, Norsett and
 * Wanner, Solving ODEs I, 2nd ed., II.10), with its dense output of order 7.
 *
 * Twelve stages per step; the thirteenth evaluation, f at the new point, is the next
 * step's first stage (first same as last), so twelve RHS evaluations per step. The
 * error estimate combines a fifth-order (err5) and a third-order (err3) embedded
 * solution, err = |h| err5^2 / sqrt(n (err5^2 + 0.01 err3^2)) in the weighted RMS norm,
 * which behaves like an eighth-order estimate without its pessimism at crude tolerances.
 * The dense output needs three more stages: they are computed only when the driver asks
 * for dense output on a step (prepare_dense), so runs that only need step-end values
 * (sections, final states) never pay for them.
 *
 * The coefficients are those published with DOP853 (the c, a, b, bhh, er and d tables).
 */
#include "core/ode.h"

#include <math.h>
#include <stdlib.h>

#include "core/dop853_tableau.h"

static const double c14 = 0.1e+00, c15 = 0.2e+00, c16 = 0.777777777777777777777777777778e+00;

static const double
	a141 = 5.61675022830479523392909219681e-2, a147 = 2.53500210216624811088794765333e-1,
	a148 = -2.46239037470802489917441475441e-1, a149 = -1.24191423263816360469010140626e-1,
	a1410 = 1.5329179827876569731206322685e-1, a1411 = 8.20105229563468988491666602057e-3,
	a1412 = 7.56789766054569976138603589584e-3, a1413 = -8.298e-3,
	a151 = 3.18346481635021405060768473261e-2, a156 = 2.83009096723667755288322961402e-2,
	a157 = 5.35419883074385676223797384372e-2, a158 = -5.49237485713909884646569340306e-2,
	a1511 = -1.08347328697249322858509316994e-4, a1512 = 3.82571090835658412954920192323e-4,
	a1513 = -3.40465008687404560802977114492e-4, a1514 = 1.41312443674632500278074618366e-1,
	a161 = -4.28896301583791923408573538692e-1, a166 = -4.69762141536116384314449447206e0,
	a167 = 7.68342119606259904184240953878e0, a168 = 4.06898981839711007970213554331e0,
	a169 = 3.56727187455281109270669543021e-1, a1613 = -1.39902416515901462129418009734e-3,
	a1614 = 2.9475147891527723389556272149e0, a1615 = -9.15095847217987001081870187138e0;

/* Dense output: row j of d gives r_{j+5} from the stages 1, 6..16. */
static const double d[4][12] = {
	{ -0.84289382761090128651353491142e+01, 0.56671495351937776962531783590e+00,
	  -0.30689499459498916912797304727e+01, 0.23846676565120698287728149680e+01,
	  0.21170345824450282767155149946e+01, -0.87139158377797299206789907490e+00,
	  0.22404374302607882758541771650e+01, 0.63157877876946881815570249290e+00,
	  -0.88990336451333310820698117400e-01, 0.18148505520854727256656404962e+02,
	  -0.91946323924783554000451984436e+01, -0.44360363875948939664310572000e+01 },
	{ 0.10427508642579134603413151009e+02, 0.24228349177525818288430175319e+03,
	  0.16520045171727028198505394887e+03, -0.37454675472269020279518312152e+03,
	  -0.22113666853125306036270938578e+02, 0.77334326684722638389603898808e+01,
	  -0.30674084731089398182061213626e+02, -0.93321305264302278729567221706e+01,
	  0.15697238121770843886131091075e+02, -0.31139403219565177677282850411e+02,
	  -0.93529243588444783865713862664e+01, 0.35816841486394083752465898540e+02 },
	{ 0.19985053242002433820987653617e+02, -0.38703730874935176555105901742e+03,
	  -0.18917813819516756882830838328e+03, 0.52780815920542364900561016686e+03,
	  -0.11573902539959630126141871134e+02, 0.68812326946963000169666922661e+01,
	  -0.10006050966910838403183860980e+01, 0.77771377980534432092869265740e+00,
	  -0.27782057523535084065932004339e+01, -0.60196695231264120758267380846e+02,
	  0.84320405506677161018159903784e+02, 0.11992291136182789328035130030e+02 },
	{ -0.25693933462703749003312586129e+02, -0.15418974869023643374053993627e+03,
	  -0.23152937917604549567536039109e+03, 0.35763911791061412378285349910e+03,
	  0.93405324183624310003907691704e+02, -0.37458323136451633156875139351e+02,
	  0.10409964950896230045147246184e+03, 0.29840293426660503123344363579e+02,
	  -0.43533456590011143754432175058e+02, 0.96324553959188282948394950600e+02,
	  -0.39177261675615439165231486172e+02, -0.14972683625798562581422125276e+03 }
};

typedef struct dop853_state {
	size_t dim;        /* dimension */
	double *x0, *k1;   /* start of the last step and f there */
	double *k[13];     /* stages 2..12 in k[2..12] (k[0], k[1] unused); the dense
			    * stages 14..16 reuse k[2..4], no longer needed then */
	double *y;         /* stage argument */
	double *e3;        /* third-order error estimate (unscaled by h) */
	double *e5;        /* fifth-order error estimate (unscaled by h) */
	double *r;         /* dense output coefficients r1..r8, 8 dim */
	double h;          /* size of the last step */
	double hlamb;      /* h |lambda| estimate of the last step (stiffness test) */
} dop853_state;

static void *dop853_alloc(size_t dim, const gb_ode_opts *opts)
{
	dop853_state *s = calloc(1, sizeof *s);
	double *m;
	int j;

	if (s == NULL)
		return NULL;
	m = calloc(27 * dim, sizeof *m);
	if (m == NULL) {
		free(s);
		return NULL;
	}
	s->x0 = m;
	s->k1 = m + dim;
	for (j = 2; j <= 12; j++)
		s->k[j] = m + (size_t)j * dim;
	s->y = m + 13 * dim;
	s->e3 = m + 14 * dim;
	s->e5 = m + 15 * dim;
	s->r = m + 16 * dim;   /* 8 dim, up to 24 dim */
	s->dim = dim;
	return s;
}

static int stage(const gb_ode_system *sys, double t, const double *y, double *k,
		 unsigned long *nfe)
{
	++*nfe;
	return sys->f(t, y, k, sys->params);
}

static int dop853_apply(void *state, const gb_ode_system *sys, double t, double h, double *x,
			double *xerr, const double *k1, double *k13, unsigned long *nfe)
{
	dop853_state *s = state;
	double **k = s->k, *y = s->y, num = 0, den = 0;
	size_t i, n = s->dim;
	int rc;

	for (i = 0; i < n; i++) {
		s->x0[i] = x[i];
		s->k1[i] = k1[i];
		y[i] = x[i] + h * a21 * k1[i];
	}
	rc = stage(sys, t + c2 * h, y, k[2], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a31 * k1[i] + a32 * k[2][i]);
	rc = stage(sys, t + c3 * h, y, k[3], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a41 * k1[i] + a43 * k[3][i]);
	rc = stage(sys, t + c4 * h, y, k[4], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a51 * k1[i] + a53 * k[3][i] + a54 * k[4][i]);
	rc = stage(sys, t + c5 * h, y, k[5], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a61 * k1[i] + a64 * k[4][i] + a65 * k[5][i]);
	rc = stage(sys, t + c6 * h, y, k[6], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a71 * k1[i] + a74 * k[4][i] + a75 * k[5][i] + a76 * k[6][i]);
	rc = stage(sys, t + c7 * h, y, k[7], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a81 * k1[i] + a84 * k[4][i] + a85 * k[5][i] + a86 * k[6][i] +
				   a87 * k[7][i]);
	rc = stage(sys, t + c8 * h, y, k[8], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a91 * k1[i] + a94 * k[4][i] + a95 * k[5][i] + a96 * k[6][i] +
				   a97 * k[7][i] + a98 * k[8][i]);
	rc = stage(sys, t + c9 * h, y, k[9], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a101 * k1[i] + a104 * k[4][i] + a105 * k[5][i] +
				   a106 * k[6][i] + a107 * k[7][i] + a108 * k[8][i] +
				   a109 * k[9][i]);
	rc = stage(sys, t + c10 * h, y, k[10], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a111 * k1[i] + a114 * k[4][i] + a115 * k[5][i] +
				   a116 * k[6][i] + a117 * k[7][i] + a118 * k[8][i] +
				   a119 * k[9][i] + a1110 * k[10][i]);
	rc = stage(sys, t + c11 * h, y, k[11], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x[i] + h * (a121 * k1[i] + a124 * k[4][i] + a125 * k[5][i] +
				   a126 * k[6][i] + a127 * k[7][i] + a128 * k[8][i] +
				   a129 * k[9][i] + a1210 * k[10][i] + a1211 * k[11][i]);
	rc = stage(sys, t + h, y, k[12], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++) {
		double b = b1 * k1[i] + b6 * k[6][i] + b7 * k[7][i] + b8 * k[8][i] +
			   b9 * k[9][i] + b10 * k[10][i] + b11 * k[11][i] + b12 * k[12][i];

		den += (x[i] + h * b - y[i]) * (x[i] + h * b - y[i]);  /* y: stage 12's argument */
		y[i] = x[i] + h * b;
		s->e3[i] = b - bhh1 * k1[i] - bhh2 * k[9][i] - bhh3 * k[12][i];
		s->e5[i] = er1 * k1[i] + er6 * k[6][i] + er7 * k[7][i] + er8 * k[8][i] +
			   er9 * k[9][i] + er10 * k[10][i] + er11 * k[11][i] + er12 * k[12][i];
	}
	rc = stage(sys, t + h, y, k13, nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		num += (k13[i] - k[12][i]) * (k13[i] - k[12][i]);
	s->hlamb = den > 0 ? h * sqrt(num / den) : 0;
	for (i = 0; i < n; i++) {
		xerr[i] = h * s->e5[i];
		x[i] = y[i];
	}
	s->h = h;
	return 0;
}

static double dop853_err_norm(const void *state, const double *sk, size_t n)
{
	const dop853_state *s = state;
	double err5 = 0, err3 = 0, deno;
	size_t i;

	for (i = 0; i < n; i++) {
		double q5 = s->e5[i] / sk[i], q3 = s->e3[i] / sk[i];

		err5 += q5 * q5;
		err3 += q3 * q3;
	}
	deno = err5 + 0.01 * err3;
	if (deno <= 0)
		deno = 1;
	return fabs(s->h) * err5 / sqrt((double)n * deno);
}

/* The three extra stages and the coefficients r1..r8 of the dense output. */
static int dop853_prepare_dense(void *state, const gb_ode_system *sys, double t, double h,
				const double *x1, const double *f1, unsigned long *nfe)
{
	dop853_state *s = state;
	double **k = s->k, *y = s->y, *r = s->r, *x0 = s->x0, *k1 = s->k1;
	size_t i, n = s->dim;
	int j, rc;

	for (i = 0; i < n; i++) {
		double dx = x1[i] - x0[i], bspl = h * k1[i] - dx;
		const double *kk[8] = { k1, k[6], k[7], k[8], k[9], k[10], k[11], k[12] };

		r[i] = x0[i];
		r[n + i] = dx;
		r[2 * n + i] = bspl;
		r[3 * n + i] = dx - h * f1[i] - bspl;
		for (j = 0; j < 4; j++) {
			double v = 0;
			int q;

			for (q = 0; q < 8; q++)
				v += d[j][q] * kk[q][i];
			r[(size_t)(4 + j) * n + i] = v;
		}
	}
	/* Stages 14..16 overwrite k10..k12, whose contributions are in r already. */
	for (i = 0; i < n; i++)
		y[i] = x0[i] + h * (a141 * k1[i] + a147 * k[7][i] + a148 * k[8][i] +
				    a149 * k[9][i] + a1410 * k[10][i] + a1411 * k[11][i] +
				    a1412 * k[12][i] + a1413 * f1[i]);
	rc = stage(sys, t + c14 * h, y, k[2], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x0[i] + h * (a151 * k1[i] + a156 * k[6][i] + a157 * k[7][i] +
				    a158 * k[8][i] + a1511 * k[11][i] + a1512 * k[12][i] +
				    a1513 * f1[i] + a1514 * k[2][i]);
	rc = stage(sys, t + c15 * h, y, k[3], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		y[i] = x0[i] + h * (a161 * k1[i] + a166 * k[6][i] + a167 * k[7][i] +
				    a168 * k[8][i] + a169 * k[9][i] + a1613 * f1[i] +
				    a1614 * k[2][i] + a1615 * k[3][i]);
	rc = stage(sys, t + c16 * h, y, k[4], nfe);
	if (rc != 0)
		return rc;
	for (i = 0; i < n; i++)
		for (j = 0; j < 4; j++)
			r[(size_t)(4 + j) * n + i] = h * (r[(size_t)(4 + j) * n + i] +
				d[j][8] * f1[i] + d[j][9] * k[2][i] + d[j][10] * k[3][i] +
				d[j][11] * k[4][i]);
	return 0;
}

static void dop853_dense(const void *state, double th, double *xout)
{
	const dop853_state *s = state;
	const double *r = s->r;
	double th1 = 1 - th;
	size_t i, n = s->dim;

	for (i = 0; i < n; i++)
		xout[i] = r[i] + th * (r[n + i] + th1 * (r[2 * n + i] + th * (r[3 * n + i] +
			  th1 * (r[4 * n + i] + th * (r[5 * n + i] + th1 * (r[6 * n + i] +
			  th * r[7 * n + i]))))));
}

/* Hairer's test of DOP853: stages 12 and 13 are both at t + h; boundary 6.1. */
static double dop853_stiffness(const void *state)
{
	return ((const dop853_state *)state)->hlamb;
}

static void dop853_free(void *state)
{
	dop853_state *s = state;

	if (s == NULL)
		return;
	free(s->x0);
	free(s);
}

const gb_stepper_type gb_stepper_dop853 = {
	.name = "dop853",
	.restorable = 1,
	.order = 8,
	.adaptive = 1,
	.fsal = 1,
	.dense_order = 7,
	.alloc = dop853_alloc,
	.apply = dop853_apply,
	.dense = dop853_dense,
	.reset = NULL,
	.free = dop853_free,
	.prepare_dense = dop853_prepare_dense,
	.err_norm = dop853_err_norm,
	.stiffness = dop853_stiffness,
	.stiff_limit = 6.1,
};
