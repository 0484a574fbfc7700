/*
 * batch_kernel.inc: one path of the batched stepper (batch.c includes it once per
 * instruction set, inside a #pragma GCC target region, with BK_W lanes a group and
 * BK_NAME(x) giving the path's names). Not a translation unit of its own.
 *
 * Every vector is BK_W doubles, one lane each (GCC vector extensions); vectors are
 * passed by pointer so that no path's calling convention depends on the ISA.
 */
typedef double BK_NAME(vd) __attribute__((vector_size(BK_W * 8)));
typedef long long BK_NAME(vl) __attribute__((vector_size(BK_W * 8)));
typedef unsigned long long BK_NAME(vu) __attribute__((vector_size(BK_W * 8)));

/*
 * The parameters of a group, one lane each, and the torque: mon is the level of each
 * lane's current torque piece (0 before t_on, the constant value, the square wave's
 * +-amplitude, a periodic torque's amplitude), updated at the lane's switches; with
 * mper a periodic torque m = mon sin(momega tau + mphase) (the same kind in every lane).
 */
typedef struct BK_NAME(par) {
	BK_NAME(vd) J11, J12, J13, J22, J23, J33, k1, k2, gamma, eta;
	BK_NAME(vd) mon, momega, mphase;
	int mper;
} BK_NAME(par);

/*
 * sin and cos: x = n pi/2 + r with pi/2 in three 33-bit pieces (fdlibm's pio2_1..3t:
 * n pio2_k is exact for |n| < 2^20), r carried as rh + rl; fdlibm's kernels on
 * [-pi/4, pi/4] with the tail; the quadrant n mod 4 swaps and negates. Lanes with
 * |x| > 1e5 (or not finite) take libm's sin and cos instead; |x| < 2^-27 gives x and 1.
 */
static inline __attribute__((always_inline)) void
BK_NAME(sincos)(const BK_NAME(vd) *xp, BK_NAME(vd) *sp, BK_NAME(vd) *cp)
{
	typedef BK_NAME(vd) vd;
	typedef BK_NAME(vu) vu;
	const double p1 = 1.57079632673412561417e+00, p2 = 6.07710050630396597660e-11,
		     p3 = 2.02226624871116645580e-21, p3t = 8.47842766036889956997e-32;
	const double S1 = -1.66666666666666324348e-01, S2 = 8.33333333332248946124e-03,
		     S3 = -1.98412698298579493134e-04, S4 = 2.75573137070700676789e-06,
		     S5 = -2.50507602534068634195e-08, S6 = 1.58969099521155010221e-10;
	const double C1 = 4.16666666666666019037e-02, C2 = -1.38888888888741095749e-03,
		     C3 = 2.48015872894767294178e-05, C4 = -2.75573143513906633035e-07,
		     C5 = 2.08757232129817482790e-09, C6 = -1.13596475577881948265e-11;
	vd x = *xp;
	vd big = x * 6.36619772367581382433e-01 + 0x1.8p52;
	vd n = big - 0x1.8p52;
	vu q = (vu)big;                      /* n mod 2^51 in the low bits */
	vd t = x - n * p1;                   /* exact (Sterbenz) */
	vd w = n * p2;                       /* exact */
	vd r = t - w, bb = r - t;
	vd y = (t - (r - bb)) + (-w - bb);   /* two-sum: t - w = r + y exactly */
	vd cc = y - (n * p3 + n * p3t);
	vd rh = r + cc, rl = (r - rh) + cc;
	vd z = rh * rh, v = z * rh;
	vd rs = S2 + z * (S3 + z * (S4 + z * (S5 + z * S6)));
	vd ks = rh - ((z * (0.5 * rl - v * rs) - rl) - v * S1);
	vd rc = z * (C1 + z * (C2 + z * (C3 + z * (C4 + z * (C5 + z * C6)))));
	vd hz = 0.5 * z, w1 = 1.0 - hz;
	vd kc = w1 + (((1.0 - w1) - hz) + (z * rc - rh * rl));
	vu swap = (vu)((q & 1) != 0);
	vu sgs = (q & 2) << 62, sgc = ((q + 1) & 2) << 62;
	vu su = ((vu)ks & ~swap) | ((vu)kc & swap);
	vu cu = ((vu)kc & ~swap) | ((vu)ks & swap);
	vd s = (vd)(su ^ sgs), c = (vd)(cu ^ sgc);
	vd ax = (vd)((vu)x & 0x7fffffffffffffffULL);
	vu tiny = (vu)(ax < 0x1p-27);        /* sin x = x (keeps -0), cos x = 1 */
	int i;

	s = (vd)(((vu)x & tiny) | ((vu)s & ~tiny));
	c = (vd)(((vu)(ax * 0 + 1.0) & tiny) | ((vu)c & ~tiny));

	for (i = 0; i < BK_W; i++)
		if (!(fabs(x[i]) <= 1e5)) {
			s[i] = sin(x[i]);
			c[i] = cos(x[i]);
		}
	*sp = s;
	*cp = c;
}

static void BK_NAME(sincos_array)(const double *x, size_t n, double *s, double *c)
{
	BK_NAME(vd) xv, sv, cv;
	size_t i, j;

	for (i = 0; i < n; i += BK_W) {
		for (j = 0; j < BK_W; j++)
			xv[j] = x[i + j < n ? i + j : n - 1];
		BK_NAME(sincos)(&xv, &sv, &cv);
		for (j = 0; j < BK_W && i + j < n; j++) {
			s[i + j] = sv[j];
			c[i + j] = cv[j];
		}
	}
}

/*
 * The torque at times ts, lane by lane, as gb_torque_value on the lane's piece:
 * amplitude sin(omega ts + phase) for a periodic one (a vector sincos, within an ulp of
 * libm's sin), else the piece's level.
 */
static inline __attribute__((always_inline)) void
BK_NAME(torque)(const BK_NAME(par) *p, const BK_NAME(vd) *ts, BK_NAME(vd) *m)
{
	if (p->mper) {
		BK_NAME(vd) a = p->momega * *ts + p->mphase, s, c;

		BK_NAME(sincos)(&a, &s, &c);
		*m = p->mon * s;
	} else {
		*m = p->mon;
	}
}

/* The level (par.mon) of torque q on its piece k: see BK_NAME(par). */
static inline double BK_NAME(level)(const gb_torque *q, long k)
{
	if (q->kind == GB_TORQUE_PERIODIC)
		return k >= 0 ? q->amplitude : 0;
	return gb_torque_value(q, k, 0.0);     /* constant on the piece */
}

/*
 * The right-hand side of gb_model_rhs_g, lane by lane, given sf = sin(eta tau) and the
 * torque mt (m = 0: the operations of the run without one, bit for bit).
 */
static inline __attribute__((always_inline)) void
BK_NAME(rhs_sf)(const BK_NAME(par) *p, const BK_NAME(vd) *sf, const BK_NAME(vd) *mt,
		const BK_NAME(vd) x[3], BK_NAME(vd) dx[3])
{
	typedef BK_NAME(vd) vd;
	vd s, c;
	vd sb2, cb2, K, B, Z, J, rA, u, v, g;

	BK_NAME(sincos)(&x[1], &s, &c);
	g = 1.0 + p->gamma * *sf;
	sb2 = 2 * s * c;
	cb2 = c * c - s * s;
	K = p->J22 * s * s + p->J33 * c * c - p->J23 * sb2;
	B = p->J12 * s + p->J13 * c;
	Z = (p->J22 - p->J33) * sb2 - 2 * p->J23 * cb2;
	J = p->J12 * c - p->J13 * s;
	rA = 1.0 / (p->J11 * K - B * B);
	u = -Z * x[0] * x[2] + J * x[2] * x[2] - p->k1 * x[0];
	v = 0.5 * Z * x[0] * x[0] + p->J11 * (g * s - *mt) - p->k2 * x[2];
	dx[0] = (p->J11 * u + B * v) * rA;
	dx[1] = x[2];
	dx[2] = (K * v + B * u) * rA;
}

/* The right-hand side at times t (one vector sincos of eta t). */
static inline __attribute__((always_inline)) void
BK_NAME(rhs)(const BK_NAME(par) *p, const BK_NAME(vd) *t, const BK_NAME(vd) x[3],
	     BK_NAME(vd) dx[3])
{
	BK_NAME(vd) et = p->eta * *t, sf, cf, mt;

	BK_NAME(sincos)(&et, &sf, &cf);
	BK_NAME(torque)(p, t, &mt);
	BK_NAME(rhs_sf)(p, &sf, &mt, x, dx);
}

/*
 * sin(eta ts) inside a step from sin and cos of eta t at its start (s0, c0), as
 * gb_forcing_sin does: angle addition with the Taylor polynomials of d = eta (ts - t),
 * |d| <= 1/8 (truncation d^11 / 11! below 1e-18); the caller checks the bound.
 */
static inline __attribute__((always_inline)) void
BK_NAME(forcing)(const BK_NAME(par) *p, const BK_NAME(vd) *s0, const BK_NAME(vd) *c0,
		 const BK_NAME(vd) *t, const BK_NAME(vd) *ts, BK_NAME(vd) *sf)
{
	typedef BK_NAME(vd) vd;
	vd d = p->eta * (*ts - *t), d2 = d * d, sd, cd;

	sd = d * (1 - d2 / 6 * (1 - d2 / 20 * (1 - d2 / 42 * (1 - d2 / 72 * (1 - d2 / 110)))));
	cd = 1 - d2 / 2 * (1 - d2 / 12 * (1 - d2 / 30 * (1 - d2 / 56 * (1 - d2 / 90 *
							(1 - d2 / 132)))));
	*sf = *s0 * cd + *c0 * sd;
}

/*
 * The RHS at stage time ts: sin(eta ts) by angle addition in a lane whose step is near
 * (|eta h| <= 1/8), else by a direct sincos, lane by lane, so that a lane's numbers do
 * not depend on the other lanes of its group (nor on the group's width: every path
 * gives the same results whatever lanes share a vector). When every lane is near, the
 * direct sincos is skipped.
 */
#define BK_STAGE(tsv, yv, kv) do {                                              \
		BK_NAME(forcing)(p, &s0, &c0, &t, &(tsv), &sf);                 \
		if (!near) {                                                    \
			vd etd_ = p->eta * (tsv), sd_, cd_;                     \
			BK_NAME(sincos)(&etd_, &sd_, &cd_);                     \
			sf = (vd)(((vu)sf & nearm) | ((vu)sd_ & ~nearm));       \
		}                                                               \
		BK_NAME(torque)(p, &(tsv), &mt);                                \
		BK_NAME(rhs_sf)(p, &sf, &mt, yv, kv);                           \
	} while (0)

/* y = x + h (sum of coefficient times stage), component by component. */
#define BK_Y(expr) do { for (i = 0; i < 3; i++) y[i] = x[i] + h * (expr); } while (0)

/*
 * One trial step of every lane of the group: the stages of dop853_apply, in the same
 * order of operations. x, f: the start and f there; xn, fn: the new state and f there;
 * e3, e5: dop853's embedded error estimates (unscaled by h).
 */
static inline __attribute__((always_inline)) void
BK_NAME(step)(const BK_NAME(par) *p, const BK_NAME(vd) *tp, const BK_NAME(vd) *hp,
	      const BK_NAME(vd) x[3],
	      const BK_NAME(vd) k1[3], BK_NAME(vd) xn[3], BK_NAME(vd) fn[3],
	      BK_NAME(vd) e3[3], BK_NAME(vd) e5[3])
{
	typedef BK_NAME(vd) vd;
	typedef BK_NAME(vu) vu;
	vd k[13][3], y[3], ts, t = *tp, h = *hp, et = p->eta * t, s0, c0, sf, mt, eh = p->eta * h;
	vu nearm = (vu)((vd)((vu)eh & 0x7fffffffffffffffULL) <= 0.125);   /* per lane */
	int i, near = 1;

	BK_NAME(sincos)(&et, &s0, &c0);
	for (i = 0; i < BK_W; i++)
		near &= nearm[i] != 0;

	BK_Y(a21 * k1[i]);
	ts = t + c2 * h;
	BK_STAGE(ts, y, k[2]);
	BK_Y(a31 * k1[i] + a32 * k[2][i]);
	ts = t + c3 * h;
	BK_STAGE(ts, y, k[3]);
	BK_Y(a41 * k1[i] + a43 * k[3][i]);
	ts = t + c4 * h;
	BK_STAGE(ts, y, k[4]);
	BK_Y(a51 * k1[i] + a53 * k[3][i] + a54 * k[4][i]);
	ts = t + c5 * h;
	BK_STAGE(ts, y, k[5]);
	BK_Y(a61 * k1[i] + a64 * k[4][i] + a65 * k[5][i]);
	ts = t + c6 * h;
	BK_STAGE(ts, y, k[6]);
	BK_Y(a71 * k1[i] + a74 * k[4][i] + a75 * k[5][i] + a76 * k[6][i]);
	ts = t + c7 * h;
	BK_STAGE(ts, y, k[7]);
	BK_Y(a81 * k1[i] + a84 * k[4][i] + a85 * k[5][i] + a86 * k[6][i] + a87 * k[7][i]);
	ts = t + c8 * h;
	BK_STAGE(ts, y, k[8]);
	BK_Y(a91 * k1[i] + a94 * k[4][i] + a95 * k[5][i] + a96 * k[6][i] + a97 * k[7][i] +
	     a98 * k[8][i]);
	ts = t + c9 * h;
	BK_STAGE(ts, y, k[9]);
	BK_Y(a101 * k1[i] + a104 * k[4][i] + a105 * k[5][i] + a106 * k[6][i] +
	     a107 * k[7][i] + a108 * k[8][i] + a109 * k[9][i]);
	ts = t + c10 * h;
	BK_STAGE(ts, y, k[10]);
	BK_Y(a111 * k1[i] + a114 * k[4][i] + a115 * k[5][i] + a116 * k[6][i] +
	     a117 * k[7][i] + a118 * k[8][i] + a119 * k[9][i] + a1110 * k[10][i]);
	ts = t + c11 * h;
	BK_STAGE(ts, y, k[11]);
	BK_Y(a121 * k1[i] + a124 * k[4][i] + a125 * k[5][i] + a126 * k[6][i] +
	     a127 * k[7][i] + a128 * k[8][i] + a129 * k[9][i] + a1210 * k[10][i] +
	     a1211 * k[11][i]);
	ts = t + h;
	BK_STAGE(ts, y, k[12]);
	for (i = 0; i < 3; i++) {
		vd b = b1 * k1[i] + b6 * k[6][i] + b7 * k[7][i] + b8 * k[8][i] +
		       b9 * k[9][i] + b10 * k[10][i] + b11 * k[11][i] + b12 * k[12][i];

		xn[i] = x[i] + h * b;
		e3[i] = b - bhh1 * k1[i] - bhh2 * k[9][i] - bhh3 * k[12][i];
		e5[i] = er1 * k1[i] + er6 * k[6][i] + er7 * k[7][i] + er8 * k[8][i] +
			er9 * k[9][i] + er10 * k[10][i] + er11 * k[11][i] + er12 * k[12][i];
	}
	BK_STAGE(ts, xn, fn);
}
#undef BK_Y
#undef BK_STAGE

/* Hairer's initial step of gb_ode (ode.c), lane by lane; one vector RHS evaluation. */
static void BK_NAME(initial_step)(const BK_NAME(par) *p, const BK_NAME(vd) x[3],
				  const BK_NAME(vd) f[3], const double span[BK_W], double t0,
				  double rtol, double atol, double hout[BK_W])
{
	typedef BK_NAME(vd) vd;
	vd h0, x1[3], f1[3], t1;
	double d0[BK_W], d1[BK_W];
	int i, l;

	for (l = 0; l < BK_W; l++) {
		double s0 = 0, s1 = 0;

		for (i = 0; i < 3; i++) {
			double sk = atol + rtol * fmax(fabs(x[i][l]), fabs(x[i][l]));
			double q0 = x[i][l] / sk, q1 = f[i][l] / sk;

			s0 += q0 * q0;
			s1 += q1 * q1;
		}
		d0[l] = sqrt(s0 / 3.0);
		d1[l] = sqrt(s1 / 3.0);
		h0[l] = (d0[l] < 1e-5 || d1[l] < 1e-5) ? 1e-6 : 0.01 * d0[l] / d1[l];
		h0[l] = fmin(h0[l], span[l]);
	}
	for (i = 0; i < 3; i++)
		x1[i] = x[i] + h0 * f[i];
	t1 = t0 + h0;                         /* every lane starts at tau = t0 */
	BK_NAME(rhs)(p, &t1, x1, f1);
	for (l = 0; l < BK_W; l++) {
		double s2 = 0, d2, dmax, h1;

		for (i = 0; i < 3; i++) {
			double sk = atol + rtol * fmax(fabs(x[i][l]), fabs(x[i][l]));
			double q = (f1[i][l] - f[i][l]) / sk;

			s2 += q * q;
		}
		d2 = sqrt(s2 / 3.0) / h0[l];
		dmax = fmax(d1[l], d2);
		h1 = (dmax <= 1e-15) ? fmax(1e-6, h0[l] * 1e-3) : pow(0.01 / dmax, 1.0 / 9);
		hout[l] = fmin(100 * h0[l], h1);
	}
}

/*
 * The section points of lanes base .. base + BK_W - 1 (those past L - 1 repeat lane
 * L - 1 and write nothing): gb_section_run's loop around gb_ode's controller, per lane.
 */
static gb_status BK_NAME(group)(const gb_model *models, const double (*initial)[3],
				const gb_torque *torques, size_t base, size_t L, long transient,
				long sample, double t0, double rtol, double atol, double *out,
				gb_batch_stats *st, gb_batch_lane *lanes, bk_prog *pg)
{
	typedef BK_NAME(vd) vd;
	const double beta = 0.04, safe = 0.9, facc1 = 1 / 0.2, facc2 = 1 / 10.0;
	const double expo1 = 1.0 / 8 - 0.75 * beta;
	const long ntot = transient + sample - 1;
	BK_NAME(par) p;
	vd x[3], f[3], xn[3], fn[3], e3[3], e5[3], tv, hv;
	double T[BK_W], t[BK_W], hc[BK_W], facold[BK_W], span[BK_W], tsw[BK_W], stop[BK_W];
	long n[BK_W], kk[BK_W], piece[BK_W];
	int lastrej[BK_W], done[BK_W], last[BK_W], refresh[BK_W], i, l, ndone = 0, nref;
	gb_batch_lane ln[BK_W];
	unsigned long poll = 0;
	gb_status rc = GB_OK;

	for (l = 0; l < BK_W; l++) {
		size_t g = base + (size_t)l < L ? base + (size_t)l : L - 1;
		const gb_model *m = &models[g];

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
		if (torques != NULL) {   /* the lane's torque: its piece at tau = t0 */
			const gb_torque *q = &torques[g];

			piece[l] = gb_torque_piece(q, t0);
			tsw[l] = gb_torque_switch_after(q, piece[l]);
			p.mon[l] = BK_NAME(level)(q, piece[l]);
			p.momega[l] = q->omega;
			p.mphase[l] = q->phase;
			p.mper = q->kind == GB_TORQUE_PERIODIC;
		} else {
			piece[l] = 0;
			tsw[l] = INFINITY;
			p.mon[l] = p.momega[l] = p.mphase[l] = 0;
			p.mper = 0;
		}
		refresh[l] = 0;
		for (i = 0; i < 3; i++)
			x[i][l] = initial[g][i];
		T[l] = gb_model_period(m);
		t[l] = t0;
		tv[l] = t0;
		n[l] = 1;
		kk[l] = 0;
		facold[l] = 1e-4;
		lastrej[l] = 0;
		done[l] = base + (size_t)l >= L;
		ndone += done[l];
		span[l] = T[l];
		/* gb_ode_reset's evaluation at the start and the initial step's */
		ln[l].nfe = done[l] ? 0 : 2;
		ln[l].accepted = ln[l].rejected = 0;
		ln[l].err_sum = 0;
		if (transient == 0 && !done[l]) {
			memcpy(out + (base + (size_t)l) * (size_t)sample * 3, initial[g],
			       3 * sizeof(double));
			kk[l] = 1;
		}
		if (!done[l] && n[l] > ntot) {
			done[l] = 1;
			ndone++;
		}
	}
	BK_NAME(rhs)(&p, &tv, x, f);
	BK_NAME(initial_step)(&p, x, f, span, t0, rtol, atol, hc);
	while (ndone < BK_W) {
		for (l = 0; l < BK_W; l++) {
			double ts = fmin(t0 + (double)n[l] * T[l], tsw[l]), h; /* gb_section_run's */

			tv[l] = t[l];
			if (done[l]) {
				hv[l] = 0;
				continue;
			}
			stop[l] = ts;
			span[l] = ts - t[l];
			h = fmin(hc[l], span[l]);
			last[l] = t[l] + 1.01 * h >= ts;
			if (last[l])
				h = span[l];
			if (h <= 1e-14 * fmax(fabs(t[l]), 1.0)) {
				rc = GB_ESTEP;
				goto out;
			}
			hv[l] = h;
		}
		BK_NAME(step)(&p, &tv, &hv, x, f, xn, fn, e3, e5);
		st->group_steps++;
		for (l = 0; l < BK_W; l++) {
			double h = hv[l], err5 = 0, err3 = 0, deno, err, fac11, fac, hnew, e = 0;
			int ok = 1;

			if (done[l])
				continue;
			ln[l].nfe += 12;
			for (i = 0; i < 3; i++)
				ok &= isfinite(xn[i][l]) && isfinite(fn[i][l]) &&
				      isfinite(h * e5[i][l]);
			if (!ok) {
				ln[l].rejected++;
				st->rejected++;
				hc[l] = 0.25 * h;
				lastrej[l] = 1;
				continue;
			}
			for (i = 0; i < 3; i++) {
				double sk = atol + rtol * fmax(fabs(x[i][l]), fabs(xn[i][l]));
				double q5 = e5[i][l] / sk, q3 = e3[i][l] / sk;

				err5 += q5 * q5;
				err3 += q3 * q3;
			}
			deno = err5 + 0.01 * err3;
			if (deno <= 0)
				deno = 1;
			err = fabs(h) * err5 / sqrt(3.0 * deno);
			fac11 = pow(err, expo1);
			if (!(err <= 1.0)) {
				ln[l].rejected++;
				st->rejected++;
				hc[l] = h / fmin(facc1, fac11 / safe);
				lastrej[l] = 1;
				continue;
			}
			fac = fac11 / pow(facold[l], beta);
			fac = fmax(facc2, fmin(facc1, fac / safe));
			hnew = h / fac;
			if (lastrej[l])
				hnew = fmin(hnew, h);
			if (last[l])
				hnew = fmax(hnew, hc[l]);
			facold[l] = fmax(err, 1e-4);
			lastrej[l] = 0;
			hc[l] = hnew;
			st->accepted++;
			ln[l].accepted++;
			for (i = 0; i < 3; i++)   /* gb_ode's accept: max |xerr|, xerr = h e5 */
				e = fmax(e, fabs(h * e5[i][l]));
			ln[l].err_sum += e;
			for (i = 0; i < 3; i++) {
				x[i][l] = xn[i][l];
				f[i][l] = fn[i][l];
			}
			if (!last[l]) {
				t[l] += h;
				continue;
			}
			t[l] = stop[l];
			if (t[l] == tsw[l]) {    /* onto the torque's next piece: f afresh */
				const gb_torque *q = &torques[base + (size_t)l];

				piece[l]++;
				tsw[l] = gb_torque_switch_after(q, piece[l]);
				p.mon[l] = BK_NAME(level)(q, piece[l]);
				refresh[l] = 1;
			}
			if (t[l] != t0 + (double)n[l] * T[l])
				continue;
			if (n[l] >= transient) {
				double *o = out + ((base + (size_t)l) * (size_t)sample +
						   (size_t)kk[l]++) * 3;

				for (i = 0; i < 3; i++)
					o[i] = x[i][l];
			}
			if (++n[l] > ntot) {
				done[l] = 1;
				ndone++;
			}
		}
		/* gb_ode_refresh in the lanes that switched: one evaluation each, at their t */
		for (l = 0, nref = 0; l < BK_W; l++)
			nref += refresh[l];
		if (nref > 0) {
			for (l = 0; l < BK_W; l++)
				tv[l] = t[l];
			BK_NAME(rhs)(&p, &tv, x, fn);
			for (l = 0; l < BK_W; l++) {
				if (!refresh[l])
					continue;
				refresh[l] = 0;
				ln[l].nfe++;
				for (i = 0; i < 3; i++) {
					if (!isfinite(fn[i][l])) {
						rc = GB_ENONFINITE;
						goto out;
					}
					f[i][l] = fn[i][l];
				}
			}
		}
		if (pg->fn != NULL && ++poll % 64 == 0) {
			double d = 0;

			for (l = 0; l < BK_W; l++)
				d += base + (size_t)l < L ? (double)(n[l] - 1) : 0;
			if (bk_prog_poll(pg, d) != 0) {
				rc = GB_ECANCELED;
				goto out;
			}
		}
	}
out:
	for (l = 0; l < BK_W; l++) {
		if (base + (size_t)l >= L)
			continue;
		st->nfe += ln[l].nfe;
		st->err_sum += ln[l].err_sum;
		if (lanes != NULL)
			lanes[base + (size_t)l] = ln[l];
	}
	return rc;
}
