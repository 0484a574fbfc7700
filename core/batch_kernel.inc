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
	BK_NAME(vd) dcos;  /* the tangent kernel's dither inside (dith): cos d, with mon
			    * sin d and no torque; unused here */
	int dith;
} BK_NAME(par);

/*
 * m ? a : b lane by lane (m all ones or all zeros in each lane), and fmin and fmax for
 * operands that are not NaN (the controller's; a NaN lane is one already rejected,
 * whose value is never used): libm's results. Macros over the caller's vd and vu
 * (vectors are not passed by value, see above); the operands are evaluated twice.
 */
#define BK_SEL(m, a, b) ((vd)(((m) & (vu)(a)) | (~(m) & (vu)(b))))
#define BK_MIN(a, b) BK_SEL((vu)((a) < (b)), a, b)
#define BK_MAX(a, b) BK_SEL((vu)((a) > (b)), a, b)
#define BK_ABS(a) ((vd)((vu)(a) & 0x7fffffffffffffffULL))

/* 1 when some lane of m is set. */
static inline __attribute__((always_inline)) int BK_NAME(any)(const BK_NAME(vu) *m)
{
#if BK_ISA == 2
	return _mm512_test_epi64_mask((__m512i)*m, (__m512i)*m) != 0;
#elif BK_ISA == 1
	return _mm256_movemask_pd((__m256d)*m) != 0;
#else
	unsigned long long r = 0;
	int i;

	for (i = 0; i < BK_W; i++)
		r |= (*m)[i];
	return r != 0;
#endif
}

/*
 * log x for positive normal x: fdlibm's e_log.c on every lane (x = 2^k (1 + f), 1 + f
 * in [sqrt(2)/2, sqrt(2)), log(1 + f) = f - hfsq + s (hfsq + R), s = f / (2 + f)).
 */
static inline __attribute__((always_inline)) void
BK_NAME(log)(const BK_NAME(vd) *xp, BK_NAME(vd) *out)
{
	typedef BK_NAME(vd) vd;
	typedef BK_NAME(vu) vu;
	const double ln2_hi = 6.93147180369123816490e-01, ln2_lo = 1.90821492927058770002e-10,
		     Lg1 = 6.666666666666735130e-01, Lg2 = 3.999999999940941908e-01,
		     Lg3 = 2.857142874366239149e-01, Lg4 = 2.222219843214978396e-01,
		     Lg5 = 1.818357216161805012e-01, Lg6 = 1.531383769920937332e-01,
		     Lg7 = 1.479819860511658591e-01;
	vu b = (vu)*xp, hx = b >> 32, i;
	vu k = (hx >> 20) - 1023;
	vd f, s, z, w, R, hfsq, dk;

	hx &= 0x000fffff;
	i = (hx + 0x95f64) & 0x100000;
	b = ((hx | (i ^ 0x3ff00000)) << 32) | (b & 0xffffffffULL);
	k += i >> 20;
	dk = (vd)(k + 0x4338000000000000ULL) - 0x1.8p52;   /* (double) k, |k| < 2^51 */
	f = (vd)b - 1.0;
	s = f / (2.0 + f);
	z = s * s;
	w = z * z;
	R = z * (Lg1 + w * (Lg3 + w * (Lg5 + w * Lg7))) + w * (Lg2 + w * (Lg4 + w * Lg6));
	hfsq = 0.5 * f * f;
	*out = dk * ln2_hi - ((hfsq - (s * (hfsq + R) + dk * ln2_lo)) - f);
}

/*
 * e^x for |x| <= 700: fdlibm's e_exp.c on every lane (x = k ln 2 + r, |r| <= ln 2 / 2,
 * its rational approximation of e^r, then the exponent k added to the bits).
 */
static inline __attribute__((always_inline)) void
BK_NAME(exp)(const BK_NAME(vd) *xp, BK_NAME(vd) *out)
{
	typedef BK_NAME(vd) vd;
	typedef BK_NAME(vu) vu;
	const double ln2HI = 6.93147180369123816490e-01, ln2LO = 1.90821492927058770002e-10,
		     invln2 = 1.44269504088896338700e+00, P1 = 1.66666666666666019037e-01,
		     P2 = -2.77777777770155933842e-03, P3 = 6.61375632143793436117e-05,
		     P4 = -1.65339022054652515390e-06, P5 = 4.13813679705723846039e-08;
	vd x = *xp, big = x * invln2 + 0x1.8p52, kd = big - 0x1.8p52; /* round(x / ln 2) */
	vu k = (vu)big - 0x4338000000000000ULL;
	vd hi = x - kd * ln2HI, lo = kd * ln2LO, r = hi - lo, t = r * r, c, y;

	c = r - t * (P1 + t * (P2 + t * (P3 + t * (P4 + t * P5))));
	y = 1.0 - ((lo - (r * c) / (2.0 - c)) - hi);
	*out = (vd)((vu)y + (k << 52));
}

/*
 * x^y for x in [1e-300, 1e300] and |y log x| <= 700 (the controller's err^(1/8 - 0.75
 * beta) and facold^beta): e^(y log x). Its relative error against libm's pow grows with
 * |y log x| (the error of log x times y): gb_batch_pow measures it (test_batch.c).
 */
static inline __attribute__((always_inline)) void
BK_NAME(pow)(const BK_NAME(vd) *x, double y, BK_NAME(vd) *out)
{
	BK_NAME(vd) l;

	BK_NAME(log)(x, &l);
	l = y * l;
	BK_NAME(exp)(&l, out);
}

static void BK_NAME(pow_array)(const double *x, size_t n, double y, double *out)
{
	BK_NAME(vd) xv, pv;
	size_t i, j;

	for (i = 0; i < n; i += BK_W) {
		for (j = 0; j < BK_W; j++)
			xv[j] = x[i + j < n ? i + j : n - 1];
		BK_NAME(pow)(&xv, y, &pv);
		for (j = 0; j < BK_W && i + j < n; j++)
			out[i + j] = pv[j];
	}
}

/* Square roots lane by lane (correctly rounded on every path). */
static inline __attribute__((always_inline)) void
BK_NAME(sqrt)(const BK_NAME(vd) *x, BK_NAME(vd) *r)
{
#if BK_ISA == 2
	*r = (BK_NAME(vd))_mm512_sqrt_pd((__m512d)*x);
#elif BK_ISA == 1
	*r = (BK_NAME(vd))_mm256_sqrt_pd((__m256d)*x);
#else
	int i;

	for (i = 0; i < BK_W; i++)
		(*r)[i] = sqrt((*x)[i]);
#endif
}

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
	vu far = ~(vu)(ax <= 1e5);           /* libm's lanes */
	int i;

	s = (vd)(((vu)x & tiny) | ((vu)s & ~tiny));
	c = (vd)(((vu)(ax * 0 + 1.0) & tiny) | ((vu)c & ~tiny));

	if (BK_NAME(any)(&far))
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
 * gb_forcing_sin does: angle addition with the Taylor polynomials of d = eta (ts - t)
 * (in Horner form with the coefficients 1/k!, where gb_forcing_sin divides: the same
 * polynomials to rounding, eleven divisions a stage fewer),
 * |d| <= 1/8 (truncation d^11 / 11! below 1e-18); the caller checks the bound.
 */
static inline __attribute__((always_inline)) void
BK_NAME(forcing)(const BK_NAME(par) *p, const BK_NAME(vd) *s0, const BK_NAME(vd) *c0,
		 const BK_NAME(vd) *t, const BK_NAME(vd) *ts, BK_NAME(vd) *sf)
{
	typedef BK_NAME(vd) vd;
	vd d = p->eta * (*ts - *t), d2 = d * d, sd, cd;

	sd = d + d * d2 * (-1.0 / 6 + d2 * (1.0 / 120 + d2 * (-1.0 / 5040 + d2 * (1.0 / 362880 +
							d2 * (-1.0 / 39916800)))));
	cd = 1 + d2 * (-0.5 + d2 * (1.0 / 24 + d2 * (-1.0 / 720 + d2 * (1.0 / 40320 +
		 d2 * (-1.0 / 3628800 + d2 * (1.0 / 479001600))))));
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
 * The section points of lanes 0 .. L - 1: gb_section_run's loop around gb_ode's
 * controller, per lane, in the BK_W slots of one vector group. A slot whose lane has
 * all its points takes the next lane not yet started (its f and initial step in one
 * vector evaluation for all the slots refilled at that step), so a slot idles (h = 0,
 * the state unchanged) only once no lane is left to start: the finished lanes cost
 * nothing but at the end of the call. A lane's numbers never depend on the slot it
 * runs in or on the lanes beside it.
 *
 * The controller runs on whole vectors, each lane under its own masks (live, finite,
 * accepted, last): the same operations as gb_ode's per-lane code, with err^expo1 and
 * facold^beta by the vector pow above (facold^beta kept from the step that set facold)
 * instead of libm's pow, so step sizes may differ from the scalar run's in the last
 * bits. Only the rare events go lane by lane: a landing on a section point or a torque
 * switch, a lane finishing or starting, the refresh after a switch.
 */
typedef struct BK_NAME(slots) {
	BK_NAME(par) p;                  /* the slots' parameters and torque levels */
	BK_NAME(vd) x[3], f[3];          /* state and f there */
	BK_NAME(vd) t, hc, stop, pfo, errsum; /* time, next step, next stop, facold^beta,
					       * sum of the local errors */
	BK_NAME(vu) idle, lastrej, nacc, nrej, fresh; /* masks (all ones: set) and counts */
	double T[BK_W], tsw[BK_W];       /* period, next torque switch */
	long n[BK_W], kk[BK_W], piece[BK_W]; /* next period end, points kept, torque piece */
	size_t g[BK_W];                  /* the lane in the slot */
	unsigned long nfe[BK_W];         /* the lane's RHS evaluations outside its steps */
	int refresh[BK_W];               /* f to evaluate afresh (a torque switch) */
} BK_NAME(slots);

/* Lane g into slot l (not yet its f or step: fresh); idle: a placeholder only. */
static void BK_NAME(load)(BK_NAME(slots) *s, int l, size_t g, int idle,
			  const gb_model *models, const double (*initial)[3],
			  const gb_torque *torques, long transient, long sample, double t0,
			  double *out)
{
	const gb_model *m = &models[g];
	int i;

	s->p.J11[l] = m->J11;
	s->p.J12[l] = m->J12;
	s->p.J13[l] = m->J13;
	s->p.J22[l] = m->J22;
	s->p.J23[l] = m->J23;
	s->p.J33[l] = m->J33;
	s->p.k1[l] = m->k1;
	s->p.k2[l] = m->k2;
	s->p.gamma[l] = m->gamma;
	s->p.eta[l] = m->eta;
	if (torques != NULL) {   /* the lane's torque: its piece at tau = t0 */
		const gb_torque *q = &torques[g];

		s->piece[l] = gb_torque_piece(q, t0);
		s->tsw[l] = gb_torque_switch_after(q, s->piece[l]);
		s->p.mon[l] = BK_NAME(level)(q, s->piece[l]);
		s->p.momega[l] = q->omega;
		s->p.mphase[l] = q->phase;
		s->p.mper = q->kind == GB_TORQUE_PERIODIC;
	} else {
		s->piece[l] = 0;
		s->tsw[l] = INFINITY;
		s->p.mon[l] = s->p.momega[l] = s->p.mphase[l] = 0;
		s->p.mper = 0;
	}
	s->refresh[l] = 0;
	for (i = 0; i < 3; i++)
		s->x[i][l] = initial[g][i];
	s->g[l] = g;
	s->T[l] = gb_model_period(m);
	s->t[l] = t0;
	s->n[l] = 1;
	s->kk[l] = 0;
	s->lastrej[l] = 0;
	s->nacc[l] = s->nrej[l] = 0;
	s->errsum[l] = 0;
	s->idle[l] = idle ? ~0ULL : 0;
	s->fresh[l] = idle ? 0 : ~0ULL;
	s->stop[l] = fmin(t0 + s->T[l], s->tsw[l]);   /* gb_section_run's next stop (n = 1) */
	s->nfe[l] = idle ? 0 : 2;  /* gb_ode_reset's evaluation at the start, the initial step's */
	if (transient == 0 && !idle) {
		memcpy(out + g * (size_t)sample * 3, initial[g], 3 * sizeof(double));
		s->kk[l] = 1;
	}
}

/* The counters of the lane in slot l into st and lanes. */
static void BK_NAME(flush)(const BK_NAME(slots) *s, int l, gb_batch_stats *st,
			   gb_batch_lane *lanes)
{
	gb_batch_lane ln;

	ln.accepted = (unsigned long)s->nacc[l];
	ln.rejected = (unsigned long)s->nrej[l];
	ln.nfe = s->nfe[l] + 12 * (ln.accepted + ln.rejected);
	ln.err_sum = s->errsum[l];
	st->accepted += ln.accepted;
	st->rejected += ln.rejected;
	st->nfe += ln.nfe;
	st->err_sum += ln.err_sum;
	if (lanes != NULL)
		lanes[s->g[l]] = ln;
}

static gb_status BK_NAME(group)(const gb_model *models, const double (*initial)[3],
				const gb_torque *torques, size_t L, long transient,
				long sample, double t0, double rtol, double atol, double *out,
				gb_batch_stats *st, gb_batch_lane *lanes, bk_prog *pg)
{
	typedef BK_NAME(vd) vd;
	typedef BK_NAME(vu) vu;
	const double beta = 0.04, safe = 0.9, facc1 = 1 / 0.2, facc2 = 1 / 10.0;
	const double expo1 = 1.0 / 8 - 0.75 * beta;
	const long ntot = transient + sample - 1;
	BK_NAME(slots) s;
	BK_NAME(par) *p = &s.p;
	vd xn[3], fn[3], e3[3], e5[3], tv, hv, pfo0, lmin;
	double span[BK_W], hcs[BK_W], dsum = 0;
	size_t next = 0;
	int fin[BK_W] = { 0 }, i, l, nidle = 0, nref, nfin = 0;
	unsigned long poll = 0;
	gb_status rc = GB_OK;

	memset(&s, 0, sizeof s);
	pfo0 = 1e-4 + 0 * s.t;
	lmin = pfo0;
	BK_NAME(pow)(&lmin, beta, &pfo0);       /* facold^beta, facold = 1e-4 at the start */
	BK_NAME(log)(&lmin, &lmin);             /* log of facold's floor */
	for (l = 0; l < BK_W; l++) {
		/* a lane with ntot = 0 has its one point at the start: done at once */
		while (next < L && ntot == 0) {
			BK_NAME(load)(&s, l, next++, 0, models, initial, torques, transient,
				      sample, t0, out);
			BK_NAME(flush)(&s, l, st, lanes);
			dsum += (double)ntot;
		}
		if (next < L)
			BK_NAME(load)(&s, l, next++, 0, models, initial, torques, transient,
				      sample, t0, out);
		else
			BK_NAME(load)(&s, l, L - 1, 1, models, initial, torques, transient,
				      sample, t0, out);
		nidle += s.idle[l] != 0;
	}
	s.pfo = pfo0;
	while (nidle < BK_W) {
		const vd zero = 0 * s.t, one = zero + 1.0;
		vd sp, h, err5 = zero, err3 = zero, deno, err, lerr, fac11, hrej, fac, hnew;
		vd e = zero, a;
		vu last, live = ~s.idle, ok = live, acc, bad;

		if (BK_NAME(any)(&s.fresh)) {   /* f and the initial step of the new lanes */
			tv = s.t;
			BK_NAME(rhs)(p, &tv, s.x, fn);
			for (l = 0; l < BK_W; l++)
				span[l] = s.T[l];
			BK_NAME(initial_step)(p, s.x, fn, span, t0, rtol, atol, hcs);
			for (l = 0; l < BK_W; l++)
				if (s.fresh[l]) {
					for (i = 0; i < 3; i++)
						s.f[i][l] = fn[i][l];
					s.hc[l] = hcs[l];
					s.pfo[l] = pfo0[l];
				}
			s.fresh = live & ~live;          /* none */
		}
		sp = s.stop - s.t;
		h = BK_MIN(s.hc, sp);
		last = (vu)(s.t + 1.01 * h >= s.stop);
		h = BK_SEL(last, sp, h);
		h = BK_SEL(s.idle, zero, h);
		bad = live & (vu)(h <= 1e-14 * BK_MAX(BK_ABS(s.t), one));
		if (BK_NAME(any)(&bad)) {
			rc = GB_ESTEP;
			goto out;
		}
		tv = s.t;
		hv = h;
		BK_NAME(step)(p, &tv, &hv, s.x, s.f, xn, fn, e3, e5);
		st->group_steps++;
		for (i = 0; i < 3; i++) {
			vd he = h * e5[i], sk = atol + rtol * BK_MAX(BK_ABS(s.x[i]), BK_ABS(xn[i]));
			vd q5 = e5[i] / sk, q3 = e3[i] / sk;

			/* finite: |v| <= DBL_MAX, false for NaN and the infinities */
			ok &= (vu)(BK_ABS(xn[i]) <= DBL_MAX) & (vu)(BK_ABS(fn[i]) <= DBL_MAX) &
			      (vu)(BK_ABS(he) <= DBL_MAX);
			err5 = i == 0 ? q5 * q5 : err5 + q5 * q5;
			err3 = i == 0 ? q3 * q3 : err3 + q3 * q3;
			e = BK_MAX(e, BK_ABS(he));    /* gb_ode's accept: max |xerr|, xerr = h e5 */
		}
		deno = err5 + 0.01 * err3;
		deno = BK_SEL((vu)(deno <= 0), one, deno);
		a = 3.0 * deno;
		BK_NAME(sqrt)(&a, &a);
		err = BK_ABS(h) * err5 / a;
		a = BK_MIN(BK_MAX(err, zero + 1e-300), zero + 1e300);
		BK_NAME(log)(&a, &lerr);
		a = expo1 * lerr;
		BK_NAME(exp)(&a, &fac11);               /* pow(err, expo1) */
		acc = ok & (vu)(err <= 1.0);
		/* rejected: a quarter of the step when not finite, else by the error */
		hrej = BK_SEL(ok, h / BK_MIN(zero + facc1, fac11 / safe), 0.25 * h);
		/* accepted: the PI controller */
		fac = fac11 / s.pfo;
		fac = BK_MAX(zero + facc2, BK_MIN(zero + facc1, fac / safe));
		hnew = h / fac;
		hnew = BK_SEL(s.lastrej, BK_MIN(hnew, h), hnew);
		hnew = BK_SEL(last, BK_MAX(hnew, s.hc), hnew);
		/* facold = max(err, 1e-4), and its power beta for the next step */
		a = beta * BK_MAX(lerr, lmin);
		BK_NAME(exp)(&a, &a);
		s.pfo = BK_SEL(acc, a, s.pfo);
		s.hc = BK_SEL(acc, hnew, BK_SEL(live, hrej, s.hc));
		s.lastrej = (s.lastrej & s.idle) | (live & ~acc);
		s.nacc += acc & 1;
		s.nrej += live & ~acc & 1;
		s.errsum += BK_SEL(acc, e, zero);
		for (i = 0; i < 3; i++) {
			s.x[i] = BK_SEL(acc, xn[i], s.x[i]);
			s.f[i] = BK_SEL(acc, fn[i], s.f[i]);
		}
		s.t = BK_SEL(acc & ~last, s.t + h, s.t);
		acc &= last;                            /* the lanes that landed */
		if (BK_NAME(any)(&acc)) {
			for (l = 0; l < BK_W; l++) {
				if (!acc[l])
					continue;
				s.t[l] = s.stop[l];
				if (s.t[l] == s.tsw[l]) {    /* onto the torque's next piece */
					const gb_torque *q = &torques[s.g[l]];

					s.piece[l]++;
					s.tsw[l] = gb_torque_switch_after(q, s.piece[l]);
					p->mon[l] = BK_NAME(level)(q, s.piece[l]);
					s.refresh[l] = 1;
				}
				if (s.t[l] == t0 + (double)s.n[l] * s.T[l]) {
					if (s.n[l] >= transient) {
						double *o = out + (s.g[l] * (size_t)sample +
								   (size_t)s.kk[l]++) * 3;

						for (i = 0; i < 3; i++)
							o[i] = s.x[i][l];
					}
					if (++s.n[l] > ntot) {
						fin[l] = 1;      /* done: below, after f afresh */
						nfin++;
						continue;
					}
				}
				s.stop[l] = fmin(t0 + (double)s.n[l] * s.T[l], s.tsw[l]);
			}
		}
		/* gb_ode_refresh in the lanes that switched: one evaluation each, at their t */
		for (l = 0, nref = 0; l < BK_W; l++)
			nref += s.refresh[l];
		if (nref > 0) {
			tv = s.t;
			BK_NAME(rhs)(p, &tv, s.x, fn);
			for (l = 0; l < BK_W; l++) {
				if (!s.refresh[l])
					continue;
				s.refresh[l] = 0;
				s.nfe[l]++;
				for (i = 0; i < 3; i++) {
					if (!isfinite(fn[i][l])) {
						rc = GB_ENONFINITE;
						goto out;
					}
					s.f[i][l] = fn[i][l];
				}
			}
		}
		for (l = 0; nfin > 0 && l < BK_W; l++) {   /* finished: the next lane here */
			if (!fin[l])
				continue;
			fin[l] = 0;
			nfin--;
			BK_NAME(flush)(&s, l, st, lanes);
			dsum += (double)ntot;
			if (next < L) {
				BK_NAME(load)(&s, l, next++, 0, models, initial, torques, transient,
					      sample, t0, out);
			} else {
				s.idle[l] = ~0ULL;
				nidle++;
			}
		}
		if (pg->fn != NULL && ++poll % 64 == 0) {
			double d = dsum;

			for (l = 0; l < BK_W; l++)
				d += s.idle[l] ? 0 : (double)(s.n[l] - 1);
			if (bk_prog_poll(pg, d) != 0) {
				rc = GB_ECANCELED;
				goto out;
			}
		}
	}
out:
	for (l = 0; l < BK_W; l++)   /* the lanes a failure or a cancel left unfinished */
		if (!s.idle[l] || fin[l])
			BK_NAME(flush)(&s, l, st, lanes);
	return rc;
}
