/*
 * batch_tangent_kernel.inc: one path of the batched Lyapunov run (batch_tangent.h).
 * batch_tangent.c includes it once per instruction set, after batch_kernel.inc of the
 * same path (whose vector types, parameters and sincos it uses), inside the path's
 * #pragma GCC target region, with BK_W lanes a group and BK_NAME(x) the path's names.
 * Not a translation unit of its own.
 */
#define BT_N 13   /* state 3, tangent frame 9, divergence integral 1 */

/* A lane's run: its spec's counts and its controller, as gb_ode keeps them. */
typedef struct BK_NAME(tlane) {
	double T, dt, t0, t_end;  /* period, QR interval, start and end of the tangent run */
	long q, M, MA;            /* QR steps a period, averaged and aligning ones */
	long Mtr;                 /* transient periods */
	long j;                   /* the QR step under way (1 - MA .. M); in the transient,
				   * the period (1 .. Mtr) */
	long jbase;               /* (transient + align) q: step j stops at (jbase + j) dt */
	double t_qr;              /* its stop time */
	double t, hc, facold;     /* time, next trial step (0: initial), previous error */
	int lastrej, done, needf; /* as gb_ode; f to be made afresh */
	double beta0, div0;       /* beta and D where the averaging starts */
	gb_ode_stats st;          /* the lane's cost */
	gb_lya_acc acc;           /* its sums */
	const gb_torque *tq;      /* its torque (kind GB_TORQUE_NONE: none) */
	long piece;               /* the torque's piece the lane is on */
	double tsw;               /* the torque's next switch */
	double *sec;              /* NULL, or the state at every tau = k T (3 a period) */
	gb_torque dq;             /* dither inside: its wave, levels sin(+-A) (tq points
				   * here; averaged: none) */
} BK_NAME(tlane);

/* Lane l onto the torque piece containing t (its level into p->mon). */
static void BK_NAME(tpiece)(BK_NAME(par) *p, BK_NAME(tlane) *a, int l, double t)
{
	a->piece = gb_torque_piece(a->tq, t);
	a->tsw = gb_torque_switch_after(a->tq, a->piece);
	p->mon[l] = BK_NAME(level)(a->tq, a->piece);
}

/*
 * The fused RHS of lyapunov.c, lane by lane: the model's RHS and Jacobian (the
 * operations of gb_model_rhs_jac_g with the torque mt), Phi' = J Phi with J's middle row
 * (0, 0, 1), D' = trace J; sf = sin(eta tau). n = 3: the state's RHS alone (the
 * operations of gb_model_rhs_g), n = 13 all; a constant after inlining.
 * Dither inside (p->dith; batch_tangent.h): mt is sin d, no torque; the gravity
 * term's sin(beta) is sin(beta + d) = s cos d + c sin d and its beta derivative
 * (v2's J11 g c) c cos d - s sin d, cos d and sin d constant on the wave's piece; the
 * operations of control.c's field with its (cd, sd).
 */
static inline __attribute__((always_inline)) void
BK_NAME(trhs)(const BK_NAME(par) *p, const BK_NAME(vd) *sf, const BK_NAME(vd) *mt,
	      const BK_NAME(vd) *y, BK_NAME(vd) *dy, int n)
{
	typedef BK_NAME(vd) vd;
	vd s, c, sb2, cb2, K, B, Z, Jb, A, dZ, dA, rA, u, v, f1, f3, g;
	vd u1, u2, u3, v1, v2, v3, j0, j1, j2, j6, j7, j8, x1 = y[0], x3 = y[2];
	vd sg, cg, m;             /* the gravity term's sine, its beta derivative; torque */
	int j;

	BK_NAME(sincos)(&y[1], &s, &c);
	if (p->dith) {
		sg = p->dcos * s + *mt * c;
		cg = p->dcos * c - *mt * s;
		m = 0 * s;
	} else {
		sg = s;
		cg = c;
		m = *mt;
	}
	g = 1.0 + p->gamma * *sf;
	sb2 = 2 * s * c;
	cb2 = c * c - s * s;
	K = p->J22 * s * s + p->J33 * c * c - p->J23 * sb2;
	B = p->J12 * s + p->J13 * c;
	Z = (p->J22 - p->J33) * sb2 - 2 * p->J23 * cb2;
	Jb = p->J12 * c - p->J13 * s;
	A = p->J11 * K - B * B;
	dZ = 2 * (p->J22 - p->J33) * cb2 + 4 * p->J23 * sb2;
	dA = p->J11 * Z - 2 * B * Jb;
	rA = 1.0 / A;
	u = -Z * x1 * x3 + Jb * x3 * x3 - p->k1 * x1;
	v = 0.5 * Z * x1 * x1 + p->J11 * (g * sg - m) - p->k2 * x3;
	f1 = (p->J11 * u + B * v) * rA;
	f3 = (K * v + B * u) * rA;
	dy[0] = f1;
	dy[1] = x3;
	dy[2] = f3;
	if (n == 3)                      /* the state alone (the transient) */
		return;
	u1 = -Z * x3 - p->k1;
	u2 = -dZ * x1 * x3 - B * x3 * x3;
	u3 = -Z * x1 + 2 * Jb * x3;
	v1 = Z * x1;
	v2 = 0.5 * dZ * x1 * x1 + p->J11 * g * cg;
	v3 = -p->k2;
	j0 = (p->J11 * u1 + B * v1) * rA;
	j1 = (p->J11 * u2 + Jb * v + B * v2 - f1 * dA) * rA;
	j2 = (p->J11 * u3 + B * v3) * rA;
	j6 = (K * v1 + B * u1) * rA;
	j7 = (Z * v + K * v2 + Jb * u + B * u2 - f3 * dA) * rA;
	j8 = (K * v3 + B * u3) * rA;
	for (j = 0; j < 3; j++) {
		dy[3 + j] = j0 * y[3 + j] + j1 * y[6 + j] + j2 * y[9 + j];
		dy[6 + j] = y[9 + j];
		dy[9 + j] = j6 * y[3 + j] + j7 * y[6 + j] + j8 * y[9 + j];
	}
	dy[12] = j0 + j8;
}

/*
 * sin(eta ts) lane by lane: angle addition from (s0, c0) = sincos(eta t) with the
 * Taylor polynomials of d = eta (ts - t) (those of lya_forcing_sin) where |eta h| <= 1/8
 * (near, all ones), else directly; a lane's value never depends on the others'.
 */
static inline __attribute__((always_inline)) void
BK_NAME(tforcing)(const BK_NAME(par) *p, const BK_NAME(vd) *s0, const BK_NAME(vd) *c0,
		  const BK_NAME(vd) *t, const BK_NAME(vd) *ts, const BK_NAME(vu) *near,
		  int allnear, BK_NAME(vd) *sf)
{
	typedef BK_NAME(vd) vd;
	typedef BK_NAME(vu) vu;
	vd d = p->eta * (*ts - *t), d2 = d * d, sd, cd, poly;

	sd = d * (1 - d2 * (1.0 / 6) * (1 - d2 * (1.0 / 20) * (1 - d2 * (1.0 / 42) *
		 (1 - d2 * (1.0 / 72) * (1 - d2 * (1.0 / 110))))));
	cd = 1 - d2 * 0.5 * (1 - d2 * (1.0 / 12) * (1 - d2 * (1.0 / 30) * (1 - d2 * (1.0 / 56) *
		 (1 - d2 * (1.0 / 90) * (1 - d2 * (1.0 / 132))))));
	poly = *s0 * cd + *c0 * sd;
	if (allnear) {
		*sf = poly;
	} else {
		vd et = p->eta * *ts, sdir, cdir;

		BK_NAME(sincos)(&et, &sdir, &cdir);
		*sf = (vd)(((vu)poly & *near) | ((vu)sdir & ~*near));
	}
}

#define BT_STAGE(tsv, yv, kv) do {                                              \
		BK_NAME(vd) sf_, mt_;                                           \
		BK_NAME(tforcing)(p, &s0, &c0, &t, &(tsv), &near, allnear, &sf_); \
		BK_NAME(torque)(p, &(tsv), &mt_);                               \
		BK_NAME(trhs)(p, &sf_, &mt_, yv, kv, n);                        \
	} while (0)

#define BT_Y(expr) do { for (i = 0; i < n; i++) y[i] = x[i] + h * (expr); } while (0)

/*
 * One trial step of every lane on the first n variables (3 or 13, a constant after
 * inlining): dop853_apply's stages and sums, in its order.
 */
static inline __attribute__((always_inline)) void
BK_NAME(tstep)(const BK_NAME(par) *p, const BK_NAME(vd) *tp, const BK_NAME(vd) *hp,
	       const BK_NAME(vd) *x, const BK_NAME(vd) *k1, BK_NAME(vd) *xn, BK_NAME(vd) *fn,
	       BK_NAME(vd) *e3, BK_NAME(vd) *e5, int n)
{
	typedef BK_NAME(vd) vd;
	typedef BK_NAME(vu) vu;
	vd k[13][BT_N], y[BT_N], ts, t = *tp, h = *hp, et = p->eta * t, s0, c0;
	vd eh = p->eta * h;
	vu near = (vu)(eh <= 0.125) & (vu)(eh >= -0.125);
	int i, allnear = 1;

	for (i = 0; i < BK_W; i++)
		allnear &= near[i] != 0;
	BK_NAME(sincos)(&et, &s0, &c0);
	BT_Y(a21 * k1[i]);
	ts = t + c2 * h;
	BT_STAGE(ts, y, k[2]);
	BT_Y(a31 * k1[i] + a32 * k[2][i]);
	ts = t + c3 * h;
	BT_STAGE(ts, y, k[3]);
	BT_Y(a41 * k1[i] + a43 * k[3][i]);
	ts = t + c4 * h;
	BT_STAGE(ts, y, k[4]);
	BT_Y(a51 * k1[i] + a53 * k[3][i] + a54 * k[4][i]);
	ts = t + c5 * h;
	BT_STAGE(ts, y, k[5]);
	BT_Y(a61 * k1[i] + a64 * k[4][i] + a65 * k[5][i]);
	ts = t + c6 * h;
	BT_STAGE(ts, y, k[6]);
	BT_Y(a71 * k1[i] + a74 * k[4][i] + a75 * k[5][i] + a76 * k[6][i]);
	ts = t + c7 * h;
	BT_STAGE(ts, y, k[7]);
	BT_Y(a81 * k1[i] + a84 * k[4][i] + a85 * k[5][i] + a86 * k[6][i] + a87 * k[7][i]);
	ts = t + c8 * h;
	BT_STAGE(ts, y, k[8]);
	BT_Y(a91 * k1[i] + a94 * k[4][i] + a95 * k[5][i] + a96 * k[6][i] + a97 * k[7][i] +
	     a98 * k[8][i]);
	ts = t + c9 * h;
	BT_STAGE(ts, y, k[9]);
	BT_Y(a101 * k1[i] + a104 * k[4][i] + a105 * k[5][i] + a106 * k[6][i] +
	     a107 * k[7][i] + a108 * k[8][i] + a109 * k[9][i]);
	ts = t + c10 * h;
	BT_STAGE(ts, y, k[10]);
	BT_Y(a111 * k1[i] + a114 * k[4][i] + a115 * k[5][i] + a116 * k[6][i] +
	     a117 * k[7][i] + a118 * k[8][i] + a119 * k[9][i] + a1110 * k[10][i]);
	ts = t + c11 * h;
	BT_STAGE(ts, y, k[11]);
	BT_Y(a121 * k1[i] + a124 * k[4][i] + a125 * k[5][i] + a126 * k[6][i] +
	     a127 * k[7][i] + a128 * k[8][i] + a129 * k[9][i] + a1210 * k[10][i] +
	     a1211 * k[11][i]);
	ts = t + h;
	BT_STAGE(ts, y, k[12]);
	for (i = 0; i < n; i++) {
		vd b = b1 * k1[i] + b6 * k[6][i] + b7 * k[7][i] + b8 * k[8][i] +
		       b9 * k[9][i] + b10 * k[10][i] + b11 * k[11][i] + b12 * k[12][i];

		xn[i] = x[i] + h * b;
		e3[i] = b - bhh1 * k1[i] - bhh2 * k[9][i] - bhh3 * k[12][i];
		e5[i] = er1 * k1[i] + er6 * k[6][i] + er7 * k[7][i] + er8 * k[8][i] +
			er9 * k[9][i] + er10 * k[10][i] + er11 * k[11][i] + er12 * k[12][i];
	}
	BT_STAGE(ts, xn, fn);
}
#undef BT_Y
#undef BT_STAGE

static void BK_NAME(tstep13)(const BK_NAME(par) *p, const BK_NAME(vd) *tp,
			     const BK_NAME(vd) *hp, const BK_NAME(vd) *x, const BK_NAME(vd) *k1,
			     BK_NAME(vd) *xn, BK_NAME(vd) *fn, BK_NAME(vd) *e3, BK_NAME(vd) *e5)
{
	BK_NAME(tstep)(p, tp, hp, x, k1, xn, fn, e3, e5, BT_N);
}

static void BK_NAME(tstep3)(const BK_NAME(par) *p, const BK_NAME(vd) *tp,
			    const BK_NAME(vd) *hp, const BK_NAME(vd) *x, const BK_NAME(vd) *k1,
			    BK_NAME(vd) *xn, BK_NAME(vd) *fn, BK_NAME(vd) *e3, BK_NAME(vd) *e5)
{
	BK_NAME(tstep)(p, tp, hp, x, k1, xn, fn, e3, e5, 3);
}

/* f at the lanes' own times (sin(eta t) directly: a base of the step, as gb_ode_reset). */
static void BK_NAME(tf)(const BK_NAME(par) *p, const BK_NAME(vd) *t, const BK_NAME(vd) *y,
			BK_NAME(vd) *f, int n)
{
	BK_NAME(vd) et = p->eta * *t, sf, cf, mt;

	BK_NAME(sincos)(&et, &sf, &cf);
	BK_NAME(torque)(p, t, &mt);
	if (n == 3)
		BK_NAME(trhs)(p, &sf, &mt, y, f, 3);
	else
		BK_NAME(trhs)(p, &sf, &mt, y, f, BT_N);
}

/* Weighted RMS norm of v over the lane's n variables with the scale of x (ode.c). */
static double BK_NAME(twnorm)(const BK_NAME(vd) *v, const BK_NAME(vd) *x, int l, int n,
			      double rtol, double atol)
{
	double s = 0;
	int i;

	for (i = 0; i < n; i++) {
		double sk = atol + rtol * fmax(fabs(x[i][l]), fabs(x[i][l])), q = v[i][l] / sk;

		s += q * q;
	}
	return sqrt(s / (double)n);
}

/* The stop time of QR step j: a multiple of dt from tau = 0, never a sum (lyapunov.c). */
static void BK_NAME(tstop)(BK_NAME(tlane) *ln)
{
	ln->t_qr = ln->j == ln->M ? ln->t_end : (double)(ln->jbase + ln->j) * ln->dt;
}

/* The lane's QR step at its stop time: Gram-Schmidt, the sums, the next stop. */
static int BK_NAME(tqr)(BK_NAME(tlane) *ln, BK_NAME(vd) y[BT_N], int l)
{
	double F[9], lg[3] = { 0, 0, 0 };
	int i;

	for (i = 0; i < 9; i++)
		F[i] = y[3 + i][l];
	if (gb_lya_qr(F, lg) != 0)
		return -1;
	for (i = 0; i < 9; i++)
		y[3 + i][l] = F[i];
	gb_lya_acc_add(&ln->acc, ln->j, lg);
	ln->needf = 1;
	if (++ln->j > ln->M) {
		ln->done = 1;
		return 0;
	}
	if (ln->j == 1) {                     /* the averaging starts here */
		ln->beta0 = y[1][l];
		ln->div0 = y[12][l];
	}
	BK_NAME(tstop)(ln);
	return 0;
}

/*
 * Hairer's initial step of gb_ode (ode.c) for the lanes with hc = 0, over the n
 * variables; one vector RHS evaluation (counted in those lanes).
 */
static void BK_NAME(tinit)(const BK_NAME(par) *p, BK_NAME(tlane) *ln,
			   const BK_NAME(vd) *y, const BK_NAME(vd) *f, int n,
			   double rtol, double atol)
{
	typedef BK_NAME(vd) vd;
	vd h0, t1, y1[BT_N], f1[BT_N], df[BT_N];
	double d1[BK_W];
	int i, l;

	for (l = 0; l < BK_W; l++) {
		double d0 = BK_NAME(twnorm)(y, y, l, n, rtol, atol);
		double span = fmin(ln[l].t_qr, ln[l].tsw) - ln[l].t;   /* gb_ode's t_stop - t */

		d1[l] = BK_NAME(twnorm)(f, y, l, n, rtol, atol);
		h0[l] = (d0 < 1e-5 || d1[l] < 1e-5) ? 1e-6 : 0.01 * d0 / d1[l];
		h0[l] = fmin(h0[l], span);
		t1[l] = ln[l].t + h0[l];
	}
	for (i = 0; i < n; i++)
		y1[i] = y[i] + h0 * f[i];
	BK_NAME(tf)(p, &t1, y1, f1, n);
	for (i = 0; i < n; i++)
		df[i] = f1[i] - f[i];
	for (l = 0; l < BK_W; l++) {
		double d2, dmax, h1;

		if (ln[l].done || ln[l].hc > 0)
			continue;
		ln[l].st.nfe++;
		d2 = BK_NAME(twnorm)(df, y, l, n, rtol, atol) / h0[l];
		dmax = fmax(d1[l], d2);
		h1 = (dmax <= 1e-15) ? fmax(1e-6, h0[l] * 1e-3) : pow(0.01 / dmax, 1.0 / 9);
		ln[l].hc = fmin(100 * h0[l], h1);
	}
}

/*
 * Lanes ln[0 .. BK_W-1] from y, each until done (lanes done from the start idle), on
 * gb_ode's controller per lane. n = 3: the transient, gb_section_run's loop (state
 * alone, landing on every tau = k T, k = j .. Mtr); n = 13: the tangent runs from the
 * states after the transient, frames I, D = 0, gb_lyapunov_run's loop. prog(flo + fspan
 * frac), frac the slowest lane's share done, every 5 ms (the clock read every 64 vector
 * steps); nonzero cancels. *bad gets the failing lane.
 *
 * The controller runs on whole vectors, each lane under its own masks (idle, finite,
 * accepted, last), as batch_kernel.inc's group does: gb_ode's operations with
 * err^expo1 and facold^beta by the vector log and exp (facold^beta kept from the step
 * that set facold) instead of libm's pow, so step sizes may differ from the scalar
 * run's in the last bits. The lanes' times, steps and counters live in vectors while
 * the group runs (ln[] has them again on return); only the landings (a QR or section
 * time, a torque switch) go lane by lane.
 */
static gb_status BK_NAME(tgroup)(BK_NAME(par) *p, BK_NAME(tlane) *ln,
				 BK_NAME(vd) *y, int n, double rtol, double atol,
				 int (*prog)(double, void *), void *pctx, double flo,
				 double fspan, int *bad)
{
	typedef BK_NAME(vd) vd;
	typedef BK_NAME(vu) vu;
	const double beta = 0.04, safe = 0.9, facc1 = 1 / 0.2, facc2 = 1 / 10.0;
	const double expo1 = 1.0 / 8 - 0.75 * beta;
	vd f[BT_N], yn[BT_N], fn[BT_N], e3[BT_N], e5[BT_N];
	vd t, hc, stop, fo, pfo, lmin, esum, emx, hmin, hmax;
	vu idle, lastrej, nacc, nrej;
	double last_report = gb_bt_now();
	unsigned long poll = 0;
	gb_status rc = GB_OK;
	int i, l, ndone = 0, refresh = 0;

	for (l = 0; l < BK_W; l++) {
		t[l] = ln[l].t;
		ndone += ln[l].done;
		ln[l].st.nfe += !ln[l].done;     /* gb_ode_reset's f */
	}
	BK_NAME(tf)(p, &t, y, f, n);
	BK_NAME(tinit)(p, ln, y, f, n, rtol, atol);
	for (l = 0; l < BK_W; l++) {
		const BK_NAME(tlane) *a = &ln[l];

		hc[l] = a->hc;
		stop[l] = fmin(a->t_qr, a->tsw);  /* the QR time or the torque's next switch */
		fo[l] = a->facold;
		esum[l] = a->st.err_sum;
		emx[l] = a->st.err_max;
		hmin[l] = a->st.h_min;
		hmax[l] = a->st.h_max;
		idle[l] = a->done ? ~0ULL : 0;
		lastrej[l] = a->lastrej ? ~0ULL : 0;
		refresh |= a->needf && !a->done;
	}
	nacc = nrej = idle & ~idle;
	lmin = 1e-4 + 0 * t;
	BK_NAME(pow)(&fo, beta, &pfo);          /* facold^beta */
	BK_NAME(log)(&lmin, &lmin);             /* log of facold's floor */
	while (ndone < BK_W) {
		const vd zero = 0 * t, one = zero + 1.0;
		vd sp, h, s5 = zero, s3 = zero, e = zero, deno, err, lerr, fac11, hrej, fac;
		vd hnew, a5;
		vu last, live = ~idle, ok = live, acc;

		if (refresh) {                     /* gb_ode_set_state after a QR step */
			vd fr[BT_N];

			BK_NAME(tf)(p, &t, y, fr, n);
			for (l = 0; l < BK_W; l++) {
				if (!ln[l].needf || ln[l].done)
					continue;
				for (i = 0; i < n; i++)
					f[i][l] = fr[i][l];
				ln[l].needf = 0;
				ln[l].st.nfe++;
			}
			refresh = 0;
		}
		sp = stop - t;
		h = BK_MIN(hc, sp);
		last = (vu)(t + 1.01 * h >= stop);
		h = BK_SEL(last, sp, h);
		h = BK_SEL(idle, zero, h);
		acc = live & (vu)(h <= 1e-14 * BK_MAX(BK_ABS(t), one));
		if (BK_NAME(any)(&acc)) {
			for (l = 0; !acc[l]; l++)
				;
			*bad = l;
			rc = GB_ESTEP;
			goto out;
		}
		if (n == 3)
			BK_NAME(tstep3)(p, &t, &h, y, f, yn, fn, e3, e5);
		else
			BK_NAME(tstep13)(p, &t, &h, y, f, yn, fn, e3, e5);
		/* the error sums and the finiteness of every lane at once, in the scalar
		 * run's order of operations (ode.c, dop853.c) */
		for (i = 0; i < n; i++) {
			vd sk = atol + rtol * BK_MAX(BK_ABS(y[i]), BK_ABS(yn[i]));
			vd q5 = e5[i] / sk, q3 = e3[i] / sk, he = h * e5[i];

			ok &= (vu)(yn[i] - yn[i] == 0) & (vu)(fn[i] - fn[i] == 0) &
			      (vu)(he - he == 0);
			s5 += q5 * q5;
			s3 += q3 * q3;
			e = BK_MAX(e, BK_ABS(he));     /* gb_ode's accept: max |h e5| */
		}
		deno = s5 + 0.01 * s3;
		deno = BK_SEL((vu)(deno <= 0), one, deno);
		a5 = (double)n * deno;
		BK_NAME(sqrt)(&a5, &a5);
		err = BK_ABS(h) * s5 / a5;
		a5 = BK_MIN(BK_MAX(err, zero + 1e-300), zero + 1e300);
		BK_NAME(log)(&a5, &lerr);
		a5 = expo1 * lerr;
		BK_NAME(exp)(&a5, &fac11);              /* pow(err, expo1) */
		acc = ok & (vu)(err <= 1.0);
		/* rejected: a quarter of the step when not finite, else by the error */
		hrej = BK_SEL(ok, h / BK_MIN(zero + facc1, fac11 / safe), 0.25 * h);
		/* accepted: the PI controller */
		fac = fac11 / pfo;
		fac = BK_MAX(zero + facc2, BK_MIN(zero + facc1, fac / safe));
		hnew = h / fac;
		hnew = BK_SEL(lastrej, BK_MIN(hnew, h), hnew);
		hnew = BK_SEL(last, BK_MAX(hnew, hc), hnew);
		/* facold = max(err, 1e-4), and its power beta for the next step */
		fo = BK_SEL(acc, BK_MAX(err, zero + 1e-4), fo);
		a5 = beta * BK_MAX(lerr, lmin);
		BK_NAME(exp)(&a5, &a5);
		pfo = BK_SEL(acc, a5, pfo);
		hc = BK_SEL(acc, hnew, BK_SEL(live, hrej, hc));
		lastrej = (lastrej & idle) | (live & ~acc);
		nacc += acc & 1;
		nrej += live & ~acc & 1;
		esum = BK_SEL(acc, esum + e, esum);
		emx = BK_SEL(acc, BK_MAX(emx, e), emx);
		hmin = BK_SEL(acc, BK_MIN(hmin, h), hmin);
		hmax = BK_SEL(acc, BK_MAX(hmax, h), hmax);
		for (i = 0; i < n; i++) {          /* the accepted lanes move on */
			y[i] = BK_SEL(acc, yn[i], y[i]);
			f[i] = BK_SEL(acc, fn[i], f[i]);
		}
		t = BK_SEL(acc & ~last, t + h, t);
		acc &= last;                       /* the lanes that landed (each cleared
						    * when done with: the loop ends there) */
		for (l = 0; l < BK_W && BK_NAME(any)(&acc); l++) {
			BK_NAME(tlane) *a = &ln[l];

			if (acc[l] == 0)
				continue;
			acc[l] = 0;
			a->t = stop[l];
			/* stops that coincide but for rounding (a square wave's switch on a QR
			 * or section time: t_on + k half, j dt) are one, as the step between
			 * them would be below the step floor */
			if (fabs(a->t_qr - a->t) <= 1e-14 * fmax(fabs(a->t), 1.0))
				a->t = a->t_qr;
			if (fabs(a->tsw - a->t) <= 1e-14 * fmax(fabs(a->t), 1.0)) {
				/* the torque's next piece: f afresh */
				a->piece++;
				a->tsw = gb_torque_switch_after(a->tq, a->piece);
				p->mon[l] = BK_NAME(level)(a->tq, a->piece);
				a->needf = 1;
			}
			if (a->t == a->t_qr && n == 3) {   /* a section time of the transient */
				if (a->sec != NULL)
					for (i = 0; i < 3; i++)
						a->sec[3 * a->j + i] = y[i][l];
				if (++a->j > a->Mtr)
					a->done = 1;
				else
					a->t_qr = (double)a->j * a->T;
			} else if (a->t == a->t_qr) {      /* QR times: (jbase + j) dt */
				long k = a->jbase + a->j;

				if (a->sec != NULL && k % a->q == 0)
					for (i = 0; i < 3; i++)
						a->sec[3 * (k / a->q) + i] = y[i][l];
				if (BK_NAME(tqr)(a, y, l) != 0) {
					*bad = l;
					rc = GB_ENONFINITE;
					goto out;
				}
			}
			t[l] = a->t;
			stop[l] = fmin(a->t_qr, a->tsw);
			refresh |= a->needf && !a->done;
			if (a->done) {
				idle[l] = ~0ULL;
				ndone++;
			}
		}
		if (prog != NULL && ++poll % 64 == 0) {
			double w = gb_bt_now();

			if (w - last_report >= 0.005) {
				double fr = 1;

				last_report = w;
				for (l = 0; l < BK_W; l++)
					if (!ln[l].done)
						fr = fmin(fr, n == 3 ? (double)(ln[l].j - 1) /
							  (double)ln[l].Mtr :
							  (double)(ln[l].j - 1 + ln[l].MA) /
							  (double)(ln[l].M + ln[l].MA));
				if (prog(flo + fspan * fr, pctx)) {
					rc = GB_ECANCELED;
					goto out;
				}
			}
		}
	}
out:
	for (l = 0; l < BK_W; l++) {           /* the vectors back into the lanes */
		BK_NAME(tlane) *a = &ln[l];

		a->t = t[l];
		a->hc = hc[l];
		a->facold = fo[l];
		a->lastrej = lastrej[l] != 0;
		a->st.accepted += (unsigned long)nacc[l];
		a->st.rejected += (unsigned long)nrej[l];
		a->st.nfe += 12 * (unsigned long)(nacc[l] + nrej[l]);
		a->st.err_sum = esum[l];
		a->st.err_max = emx[l];
		a->st.h_min = hmin[l];
		a->st.h_max = hmax[l];
	}
	return rc;
}

/*
 * Lanes base .. base + BK_W - 1 of the batch (those past L - 1 repeat lane L - 1 and
 * idle): the transient, then the tangent runs into res. prog gets the group's fraction.
 */
static gb_status BK_NAME(trun)(const gb_lyapunov_spec *specs, size_t base, size_t L,
			       gb_lyapunov_result *res, double *sections,
			       const gb_batch_dither *dither, int (*prog)(double, void *),
			       void *pctx, int *bad)
{
	typedef BK_NAME(vd) vd;
	const gb_lyapunov_spec *s0 = &specs[0];
	BK_NAME(par) p;
	BK_NAME(tlane) ln[BK_W];
	vd y[BT_N];
	double frac_tr = (double)s0->transient_periods /
			 (double)(s0->transient_periods + 4 * (s0->align_periods + s0->periods));
	gb_status rc;
	int i, l;

	memset(ln, 0, sizeof ln);
	p.mper = s0->torque.kind == GB_TORQUE_PERIODIC;
	p.dith = dither != NULL;
	for (l = 0; l < BK_W; l++) {
		size_t g = base + (size_t)l < L ? base + (size_t)l : L - 1;
		const gb_model *m = &specs[g].model;
		BK_NAME(tlane) *a = &ln[l];

		p.J11[l] = m->J11;
		p.J12[l] = m->J12;
		p.J13[l] = m->J13;
		p.J22[l] = m->J22;
		p.J23[l] = m->J23;
		p.J33[l] = m->J33;
		p.k1[l] = m->k1;
		p.k2[l] = m->k2;
		p.gamma[l] = m->gamma;
		p.eta[l] = m->eta;
		for (i = 0; i < BT_N; i++)
			y[i][l] = i < 3 ? specs[g].initial[i] : 0;
		a->tq = &specs[g].torque;
		p.dcos[l] = 1;                       /* no dither in the transient */
		if (dither != NULL) {                /* its wave from the tangent's start */
			a->dq.kind = dither[g].averaged ? GB_TORQUE_NONE : GB_TORQUE_SQUARE;
			a->dq.amplitude = sin(dither[g].amplitude);
			a->dq.frequency = dither[g].frequency;
			a->dq.t_on = (double)s0->transient_periods * gb_model_period(m);
			a->tq = &a->dq;
		}
		BK_NAME(tpiece)(&p, a, l, 0.0);
		p.momega[l] = a->tq->omega;
		p.mphase[l] = a->tq->phase;
		a->T = gb_model_period(m);
		a->Mtr = s0->transient_periods;
		a->j = 1;
		a->t_qr = a->T;
		a->facold = 1e-4;
		a->st.h_min = INFINITY;
		a->done = base + (size_t)l >= L || a->Mtr == 0;
		if (sections != NULL && base + (size_t)l < L) {
			size_t np = (size_t)(s0->transient_periods + s0->align_periods +
					     s0->periods) + 1;

			a->sec = sections + 3 * np * (base + (size_t)l);
			for (i = 0; i < 3; i++)
				a->sec[i] = y[i][l];
		}
	}
	rc = BK_NAME(tgroup)(&p, ln, y, 3, s0->ode.rtol, s0->ode.atol, prog, pctx, 0, frac_tr,
			     bad);
	if (rc != GB_OK)
		return rc;
	for (l = 0; l < BK_W; l++) {
		const gb_lyapunov_spec *s = &specs[base + (size_t)l < L ? base + (size_t)l : L - 1];
		BK_NAME(tlane) *a = &ln[l];
		long B;

		/* the counts of gb_lyapunov_run; a new controller (its own gb_ode there) */
		a->q = s->renormalize > 0 ? lround(fmax(1.0, a->T / s->renormalize)) : 32;
		a->dt = a->T / (double)a->q;
		a->M = s->periods * a->q;
		a->MA = s->align_periods * a->q;
		B = s->blocks > 0 ? s->blocks : 10;
		if (B > a->M)
			B = a->M;
		gb_lya_acc_init(&a->acc, a->M, B, a->dt);
		a->t0 = (double)s->transient_periods * a->T;
		a->t_end = (double)(s->transient_periods + s->align_periods + s->periods) * a->T;
		a->jbase = (s->transient_periods + s->align_periods) * a->q;
		a->j = 1 - a->MA;
		a->t = a->t0;
		a->hc = 0;
		a->facold = 1e-4;
		a->lastrej = 0;
		a->needf = 0;
		a->done = base + (size_t)l >= L;
		BK_NAME(tpiece)(&p, a, l, a->t0);    /* as gb_lyapunov_run at t0 */
		if (dither != NULL)                  /* the dither on: cos d = cos(+-A) */
			p.dcos[l] = cos(dither[base + (size_t)l < L ? base + (size_t)l
								    : L - 1].amplitude);
		for (i = 3; i < BT_N; i++)
			y[i][l] = 0;
		y[3][l] = y[7][l] = y[11][l] = 1;
		if (a->j == 1) {
			a->beta0 = y[1][l];
			a->div0 = 0;
		}
		BK_NAME(tstop)(a);
	}
	rc = BK_NAME(tgroup)(&p, ln, y, BT_N, s0->ode.rtol, s0->ode.atol, prog, pctx, frac_tr,
			     1 - frac_tr, bad);
	if (rc != GB_OK)
		return rc;
	for (l = 0; l < BK_W && base + (size_t)l < L; l++) {
		const BK_NAME(tlane) *a = &ln[l];
		const gb_lyapunov_spec *s = &specs[base + (size_t)l];
		gb_lyapunov_result *r = &res[base + (size_t)l];
		double tot = a->t_end - (a->t0 + (double)s->align_periods * a->T);

		gb_lya_acc_result(&a->acc, tot, r);
		r->divergence = (y[12][l] - a->div0) / tot;
		r->winding = (y[1][l] - a->beta0) / (2 * M_PI * (double)s->periods);
		for (i = 0; i < 3; i++)
			r->end[i] = y[i][l];
		r->stats.nfe = a->st.nfe;
		r->stats.accepted = a->st.accepted;
		r->stats.rejected = a->st.rejected;
		r->stats.err_sum = a->st.err_sum;
		r->stats.err_max = a->st.err_max;
		r->stats.h_min = a->st.h_min;
		r->stats.h_max = a->st.h_max;
	}
	return GB_OK;
}
#undef BT_N
