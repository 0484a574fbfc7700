/*
 * ihb.c: incremental harmonic balance with alternating frequency-time evaluation (see
 * ihb.h for the formulation, the error estimates and the stability methods).
 *
 * Work per incremental step, with L = 2 N + 1 and M >= 4 N samples: three inverse FFTs
 * (x1, the periodic part of x2, x3), M evaluations of the right-hand side and Jacobian,
 * two forward FFTs for the residual, six for the Jacobian's coefficients, O(L^2) for the
 * assembly and (2/3) (2 L)^3 for the LU factorisation, which dominates from N ~ 64 on.
 * All arrays are allocated once per solve (hb_ws); the step itself allocates nothing.
 *
 * Galerkin matrix of multiplication by g(tau) = sum_m alpha_m cos m th + beta_m sin m th
 * (th = w0 tau; alpha_m = mean g cos m th, beta_m = mean g sin m th) in the basis
 * 1, cos j th, sin j th, projected with weights 1 (the mean) and 2 (the others):
 *   [cos r, cos c] = w_r/2 (alpha_|r-c| + alpha_r+c)   [sin r, sin c] = w_r/2 (alpha_|r-c| - alpha_r+c)
 *   [cos r, sin c] = w_r/2 (beta_r+c - beta_r-c)       [sin r, cos c] = w_r/2 (beta_r+c + beta_r-c)
 * with beta_-m = -beta_m. These are the exact derivatives of the M-sample quadrature as
 * long as r + c <= M / 2.
 *
 * The continuation on the IHB equations (gb_ihb_cont_run, at the end of the file) reuses
 * the residual and the assembly with one more column, dR/dgamma from the exact
 * df/dgamma samples (hb_ws.dg), and one more row, the arclength constraint.
 */
#include "core/ihb.h"

#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include <gsl/gsl_complex_math.h>
#include <gsl/gsl_eigen.h>
#include <gsl/gsl_fft_halfcomplex.h>
#include <gsl/gsl_fft_real.h>
#include <gsl/gsl_linalg.h>
#include <gsl/gsl_matrix.h>
#include <lapacke.h>

#include "core/lu.h"
#include "core/shooting.h"

static double hb_now(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

/*
 * b := A^-1 b by LU, A (n square, row-major, tda n) overwritten. The blocked LU of
 * core/lu.h (LAPACK's panels and OpenBLAS's dtrsm and dgemm, with progress called
 * between pieces of ~10 ms, so that a solve at N = 2048, tens of seconds, can be
 * cancelled) reads A's storage as its transpose in column-major order, so it factors
 * A^T and solves the transposed system; ipiv holds n. It gives dgetrf + dgetrs's
 * solution to rounding (tests/core/test_lu.c) in no more time (gimbal bench lu). ref:
 * GSL's LU on its reference CBLAS instead (the former path, kept for gimbal bench ihb;
 * perm of size n; not cancellable). 0, -1 when A is singular or the solution is not
 * finite, -2 when progress asked to stop.
 */
/*
 * Storage for LAPACK on 64-byte boundaries. OpenBLAS's kernels take other paths (another
 * order of the sums, other rounding) for other alignments of their arrays, and malloc's
 * 16-byte alignment varies with the heap's history: without this the same job's
 * multipliers differed in the 13th digit between the release and the asan build
 * (their allocators), and could between the daemon and `gimbal run`.
 */
#define HB_ALIGN 64

static double *hb_vec_alloc(size_t n)
{
	size_t bytes = (n * sizeof(double) + HB_ALIGN - 1) / HB_ALIGN * HB_ALIGN;

	return aligned_alloc(HB_ALIGN, bytes > 0 ? bytes : HB_ALIGN);
}

/* A gsl_matrix (n1 x n2, tda n2) on aligned storage; free with hb_matrix_free. */
static gsl_matrix *hb_matrix_alloc(size_t n1, size_t n2)
{
	gsl_matrix *m = malloc(sizeof *m);
	double *d = m != NULL ? hb_vec_alloc(n1 * n2) : NULL;

	if (d == NULL) {
		free(m);
		return NULL;
	}
	m->size1 = n1;
	m->size2 = n2;
	m->tda = n2;
	m->data = d;
	m->block = NULL;
	m->owner = 0;
	return m;
}

static void hb_matrix_free(gsl_matrix *m)
{
	if (m != NULL)
		free(m->data);
	free(m);
}

/* A gsl_vector of n on aligned storage; free with hb_vector_free. */
static gsl_vector *hb_vector_alloc(size_t n)
{
	gsl_vector *v = malloc(sizeof *v);
	double *d = v != NULL ? hb_vec_alloc(n) : NULL;

	if (d == NULL) {
		free(v);
		return NULL;
	}
	v->size = n;
	v->stride = 1;
	v->data = d;
	v->block = NULL;
	v->owner = 0;
	return v;
}

static void hb_vector_free(gsl_vector *v)
{
	if (v != NULL)
		free(v->data);
	free(v);
}

static int hb_lu(gsl_matrix *A, int *ipiv, gsl_permutation *perm, double *b, int ref,
		 gb_progress_fn progress, void *ctx)
{
	const size_t n = A->size1;
	size_t i;

	if (ref) {
		gsl_vector_view bv = gsl_vector_view_array(b, n);
		int sgn;

		if (gsl_linalg_LU_decomp(A, perm, &sgn) != 0 ||
		    gsl_linalg_LU_svx(A, perm, &bv.vector) != 0)
			return -1;
	} else {
		gb_progress_span sf = { progress, ctx, 0, 0.97 }, ss = { progress, ctx, 0.97, 1 };
		gb_status rc = gb_lu_factor((int)n, A->data, (int)A->tda, ipiv,
					    gb_progress_span_of(&sf), &sf);

		if (rc == GB_OK)
			rc = gb_lu_solve((int)n, A->data, (int)A->tda, ipiv, 1, b,
					 gb_progress_span_of(&ss), &ss);
		if (rc != GB_OK)
			return rc == GB_ECANCELED ? -2 : -1;
	}
	for (i = 0; i < n; i++)
		if (!isfinite(b[i]))
			return -1;
	return 0;
}

/* Workspace of one solve at N harmonics. */
typedef struct hb_ws {
	const gb_model *m;       /* borrowed */
	int N, L, M;             /* harmonics, coefficients per component, samples */
	long w;                  /* winding */
	double w0;               /* base frequency eta / q */
	double *sf;              /* M: sin(eta t_k) */
	double *mt;              /* M: the torque m(t_k) (NULL: no torque) */
	double *x;               /* 3 M: x1, x2, x3 samples */
	double *f;               /* 2 M: f1, f3 samples */
	double *jac;             /* 9 M: J entry e = 3 i + l at sample k: jac[e M + k] */
	double *buf;             /* M: FFT work */
	double *cf;              /* L: coefficient work */
	double *al, *be;         /* M / 2 + 1: alpha_m, beta_m of one Jacobian entry */
	double *dg;              /* 2 M: df1/dgamma, df3/dgamma (continuation only, else
				  * NULL) */
	unsigned long samples;   /* RHS + Jacobian evaluations */
} hb_ws;

static void hb_ws_clear(hb_ws *w)
{
	free(w->sf);
	free(w->mt);
	free(w->x);
	free(w->f);
	free(w->jac);
	free(w->buf);
	free(w->cf);
	free(w->al);
	free(w->be);
	free(w->dg);
	memset(w, 0, sizeof *w);
}

/* The smallest power of two >= n. */
static int hb_pow2(int n)
{
	int p = 16;

	while (p < n)
		p *= 2;
	return p;
}

/*
 * torque (NULL or none: no torque) is sampled at the M times t_k = k q T / M; it must
 * fit the q T period (hb_check), so the samples are those of a q T-periodic m.
 */
static gb_status hb_ws_init(hb_ws *w, const gb_model *m, const gb_torque *torque, int q,
			    int N, long winding, int oversample)
{
	size_t M;
	int k;

	memset(w, 0, sizeof *w);
	w->m = m;
	w->N = N;
	w->L = 2 * N + 1;
	w->M = hb_pow2(oversample * N);
	w->w = winding;
	w->w0 = m->eta / q;
	M = (size_t)w->M;
	w->sf = malloc(M * sizeof *w->sf);
	w->x = malloc(3 * M * sizeof *w->x);
	w->f = malloc(2 * M * sizeof *w->f);
	w->jac = malloc(9 * M * sizeof *w->jac);
	w->buf = malloc(M * sizeof *w->buf);
	w->cf = malloc((size_t)w->L * sizeof *w->cf);
	w->al = malloc((M / 2 + 1) * sizeof *w->al);
	w->be = malloc((M / 2 + 1) * sizeof *w->be);
	if (!w->sf || !w->x || !w->f || !w->jac || !w->buf || !w->cf || !w->al || !w->be) {
		hb_ws_clear(w);
		return GB_ENOMEM;
	}
	for (k = 0; k < w->M; k++)   /* eta t_k = q 2 pi k / M: exact in the argument */
		w->sf[k] = sin(2 * M_PI * (double)k * q / w->M);
	if (torque != NULL && torque->kind != GB_TORQUE_NONE) {
		double h = q * gb_model_period(m) / w->M;

		w->mt = malloc(M * sizeof *w->mt);
		if (w->mt == NULL) {
			hb_ws_clear(w);
			return GB_ENOMEM;
		}
		for (k = 0; k < w->M; k++) {
			double t = h * k;

			w->mt[k] = gb_torque_value(torque, gb_torque_piece(torque, t), t);
		}
	}
	return GB_OK;
}

/* Samples of the series c (L coefficients) into out (M). */
static void hb_synth(const hb_ws *w, const double *c, double *out)
{
	int j;

	memset(out, 0, (size_t)w->M * sizeof *out);
	out[0] = c[0];
	for (j = 1; j <= w->N; j++) {
		out[j] = 0.5 * c[2 * j - 1];
		out[w->M - j] = -0.5 * c[2 * j];
	}
	gsl_fft_halfcomplex_radix2_backward(out, 1, (size_t)w->M);
}

/* Coefficients (L) of the samples in (M); w->buf is used. */
static void hb_analyse(hb_ws *w, const double *in, double *c)
{
	double s = 1.0 / w->M;
	int j;

	memcpy(w->buf, in, (size_t)w->M * sizeof *in);
	gsl_fft_real_radix2_transform(w->buf, 1, (size_t)w->M);
	c[0] = s * w->buf[0];
	for (j = 1; j <= w->N; j++) {
		c[2 * j - 1] = 2 * s * w->buf[j];
		c[2 * j] = -2 * s * w->buf[w->M - j];
	}
}

/* out = d/dtau of the series c (n harmonics, base w0); out may not alias c. */
static void hb_deriv(double w0, int n, const double *c, double *out)
{
	int j;

	out[0] = 0;
	for (j = 1; j <= n; j++) {
		out[2 * j - 1] = j * w0 * c[2 * j];
		out[2 * j] = -j * w0 * c[2 * j - 1];
	}
}

/* Samples of x, f and J at the unknowns z = (u1, u2). */
static void hb_eval(hb_ws *w, const double *z)
{
	const int M = w->M;
	double rot = (double)w->w * w->w0, h = 2 * M_PI / (w->w0 * M);
	int k;

	hb_synth(w, z, w->x);
	hb_synth(w, z + w->L, w->x + M);
	hb_deriv(w->w0, w->N, z + w->L, w->cf);
	w->cf[0] = rot;
	hb_synth(w, w->cf, w->x + 2 * M);
	for (k = 0; k < M; k++) {
		double xs[3] = { w->x[k], w->x[M + k] + rot * h * k, w->x[2 * M + k] }, dx[3],
		       J[9], dg[3];
		int e;

		w->x[M + k] = xs[1];
		gb_model_rhs_jac_g(w->m, 1.0 + w->m->gamma * w->sf[k], w->sf[k], xs,
				   w->mt != NULL ? w->mt[k] : 0.0, dx, J,
				   w->dg != NULL ? dg : NULL);
		if (w->dg != NULL) {
			w->dg[k] = dg[0];
			w->dg[M + k] = dg[2];
		}
		w->f[k] = dx[0];
		w->f[M + k] = dx[2];
		for (e = 0; e < 9; e++)
			w->jac[(size_t)e * M + k] = J[e];
	}
	w->samples += (unsigned long)M;
}

/* R = (D u1 - P f1, D D u2 - P f3) at z (with hb_eval); returns its 2-norm. */
static double hb_residual(hb_ws *w, const double *z, double *R)
{
	const int L = w->L;
	double s = 0, *d = R + L;
	int i;

	hb_eval(w, z);
	hb_deriv(w->w0, w->N, z, R);
	hb_deriv(w->w0, w->N, z + L, w->cf);
	hb_deriv(w->w0, w->N, w->cf, d);
	hb_analyse(w, w->f, w->cf);
	for (i = 0; i < L; i++)
		R[i] -= w->cf[i];
	hb_analyse(w, w->f + w->M, w->cf);
	for (i = 0; i < L; i++)
		d[i] -= w->cf[i];
	for (i = 0; i < 2 * L; i++)
		s += R[i] * R[i];
	return sqrt(s);
}

/* alpha_m, beta_m (m = 0..M/2) of the samples g. */
static void hb_trig(hb_ws *w, const double *g)
{
	const int M = w->M;
	double s = 1.0 / M;
	int m;

	memcpy(w->buf, g, (size_t)M * sizeof *g);
	gsl_fft_real_radix2_transform(w->buf, 1, (size_t)M);
	w->al[0] = s * w->buf[0];
	w->be[0] = 0;
	for (m = 1; m < M / 2; m++) {
		w->al[m] = s * w->buf[m];
		w->be[m] = -s * w->buf[M - m];
	}
	w->al[M / 2] = s * w->buf[M / 2];
	w->be[M / 2] = 0;
}

static double hb_beta(const hb_ws *w, int m)
{
	return m >= 0 ? w->be[m] : -w->be[-m];
}

/* Galerkin entry [r, c] (basis indices) of multiplication by the last hb_trig'd g. */
static double hb_H(const hb_ws *w, int r, int c)
{
	int jr = (r + 1) / 2, jc = (c + 1) / 2, sr = r > 0 && r % 2 == 0, sc = c > 0 && c % 2 == 0;
	double wr = jr == 0 ? 0.5 : 1.0;   /* w_r / 2 */
	int d = jr > jc ? jr - jc : jc - jr;

	if (!sr && !sc)
		return wr * (w->al[d] + w->al[jr + jc]);
	if (sr && sc)
		return wr * (w->al[d] - w->al[jr + jc]);
	if (!sr)
		return wr * (hb_beta(w, jr + jc) - hb_beta(w, jr - jc));
	return wr * (hb_beta(w, jr + jc) + hb_beta(w, jr - jc));
}

/* [H D](r, c) = sum_k H[r, k] D[k, c]. */
static double hb_HD(const hb_ws *w, int r, int c)
{
	int j = (c + 1) / 2;

	if (c == 0)
		return 0;
	return c % 2 ? -j * w->w0 * hb_H(w, r, c + 1) : j * w->w0 * hb_H(w, r, c - 1);
}

/* D[r, c] and D^2[r, c]. */
static double hb_D(const hb_ws *w, int r, int c)
{
	int j = (c + 1) / 2;

	if (c == 0 || (r + 1) / 2 != j || r == c)
		return 0;
	return c % 2 ? -j * w->w0 : j * w->w0;
}

static double hb_D2(const hb_ws *w, int r, int c)
{
	int j = (c + 1) / 2;

	return r == c ? -(double)j * j * w->w0 * w->w0 : 0;
}

/*
 * The Jacobian dR/dz at the last hb_eval into A (2 L square): 6 L^2 entries, ~1 s at
 * N = 2048, so progress (may be NULL; f passed on) is asked every HB_ROWS_CHECK rows.
 * 0, or -1 when it asked to stop.
 */
#define HB_ROWS_CHECK 64
#define HB_STOP(r) (progress != NULL && (r) % HB_ROWS_CHECK == 0 && progress(f, ctx) != 0)

static int hb_assemble(hb_ws *w, gsl_matrix *A, gb_progress_fn progress, void *ctx, double f)
{
	const int L = w->L;
	const size_t M = (size_t)w->M;
	int r, c;

	/* Row block 0: d(D u1 - P f1); row block 1: d(D^2 u2 - P f3). */
	hb_trig(w, w->jac + 0 * M);
	for (r = 0; r < L; r++) {
		if (HB_STOP(r))
			return -1;
		for (c = 0; c < L; c++)
			gsl_matrix_set(A, (size_t)r, (size_t)c, hb_D(w, r, c) - hb_H(w, r, c));
	}
	hb_trig(w, w->jac + 1 * M);
	for (r = 0; r < L; r++) {
		if (HB_STOP(r))
			return -1;
		for (c = 0; c < L; c++)
			gsl_matrix_set(A, (size_t)r, (size_t)(L + c), -hb_H(w, r, c));
	}
	hb_trig(w, w->jac + 2 * M);
	for (r = 0; r < L; r++) {
		if (HB_STOP(r))
			return -1;
		for (c = 0; c < L; c++)
			*gsl_matrix_ptr(A, (size_t)r, (size_t)(L + c)) -= hb_HD(w, r, c);
	}
	hb_trig(w, w->jac + 6 * M);
	for (r = 0; r < L; r++) {
		if (HB_STOP(r))
			return -1;
		for (c = 0; c < L; c++)
			gsl_matrix_set(A, (size_t)(L + r), (size_t)c, -hb_H(w, r, c));
	}
	hb_trig(w, w->jac + 7 * M);
	for (r = 0; r < L; r++) {
		if (HB_STOP(r))
			return -1;
		for (c = 0; c < L; c++)
			gsl_matrix_set(A, (size_t)(L + r), (size_t)(L + c),
				       hb_D2(w, r, c) - hb_H(w, r, c));
	}
	hb_trig(w, w->jac + 8 * M);
	for (r = 0; r < L; r++) {
		if (HB_STOP(r))
			return -1;
		for (c = 0; c < L; c++)
			*gsl_matrix_ptr(A, (size_t)(L + r), (size_t)(L + c)) -= hb_HD(w, r, c);
	}
	return 0;
}

/* One solve at w->N from z (2 L, updated in place). */
typedef struct hb_newton {
	int iterations;
	double residual, step, wall_solve;
} hb_newton;

static gb_status hb_solve(hb_ws *w, double *z, double tol, int max_iter, int ref,
			  gb_progress_fn progress, void *ctx, hb_newton *out, gb_error *err)
{
	const size_t n = 2 * (size_t)w->L;
	gsl_matrix *A = hb_matrix_alloc(n, n);
	gsl_permutation *perm = gsl_permutation_alloc(n);
	int *ipiv = malloc(n * sizeof *ipiv);
	double *R = malloc(n * sizeof *R), *zt = malloc(n * sizeof *zt),
	       *dz = hb_vec_alloc(n);
	double norm = INFINITY;
	gb_status rc = GB_OK;
	int it;
	size_t i;

	memset(out, 0, sizeof *out);
	if (!A || !perm || !ipiv || !dz || !R || !zt) {
		rc = gb_error_set(err, GB_ENOMEM, "harmonics", "out of memory for N = %d", w->N);
		goto out;
	}
	norm = hb_residual(w, z, R);
	for (it = 0; it < max_iter && !(norm <= tol); it++) {
		double lam = 1, nt = INFINITY, t0, dn = 0, f0 = (double)it / max_iter;
		/* The iteration's share of progress: the assembly its first tenth, the LU
		 * (nearly all of the time at large N) the rest. */
		gb_progress_span lu = { progress, ctx, f0 + 0.1 / max_iter, f0 + 1.0 / max_iter };
		int h, lrc;

		if (progress != NULL && progress(f0, ctx) != 0) {
			rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
			goto out;
		}
		if (!isfinite(norm)) {
			rc = gb_error_set(err, GB_ENOCONV, "", "the residual is not finite");
			goto out;
		}
		if (hb_assemble(w, A, progress, ctx, f0) != 0) {
			rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
			goto out;
		}
		for (i = 0; i < n; i++)
			dz[i] = -R[i];
		t0 = hb_now();
		lrc = hb_lu(A, ipiv, perm, dz, ref, gb_progress_span_of(&lu), &lu);
		if (lrc == -2) {
			rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
			goto out;
		}
		if (lrc != 0) {
			rc = gb_error_set(err, GB_ENOCONV, "", "the incremental matrix is singular "
					  "at iteration %d", it);
			goto out;
		}
		out->wall_solve += hb_now() - t0;
		for (i = 0; i < n; i++)
			dn += dz[i] * dz[i];
		dn = sqrt(dn);
		for (h = 0; h <= GB_SHOOTING_HALVINGS; h++, lam *= 0.5) {
			for (i = 0; i < n; i++)
				zt[i] = z[i] + lam * dz[i];
			nt = hb_residual(w, zt, R);
			if (nt < norm)
				break;
		}
		if (!(nt < norm)) {
			/* Rounding floor: the full step changed nothing that matters. */
			if (dn <= 1e-12 * (1 + norm)) {
				norm = hb_residual(w, z, R);
				break;
			}
			rc = gb_error_set(err, GB_ENOCONV, "", "no incremental step reduced the "
					  "residual at N = %d, iteration %d (%.3g)", w->N, it, norm);
			norm = hb_residual(w, z, R);
			goto out;
		}
		memcpy(z, zt, n * sizeof *z);
		norm = nt;
		out->iterations = it + 1;
		out->step = lam * dn;
	}
	if (!(norm <= tol) && rc == GB_OK)
		rc = gb_error_set(err, GB_ENOCONV, "", "the residual %.3g is above tol = %.3g "
				  "after %d iterations at N = %d", norm, tol, out->iterations, w->N);
out:
	out->residual = rc == GB_ENOMEM ? INFINITY : norm;
	free(dz);
	free(zt);
	free(R);
	free(ipiv);
	gsl_permutation_free(perm);
	hb_matrix_free(A);
	return rc;
}

/* Truncation estimate from the highest harmonics of the L coefficients c. */
static double hb_tail(const double *c, int N)
{
	int e = N / 8 > 0 ? N / 8 : 1, j;
	double s1 = 0, s2 = 0, rho;

	if (N < 2)
		return INFINITY;
	if (2 * e > N)
		e = N / 2;
	for (j = N - 2 * e + 1; j <= N; j++) {
		double a = hypot(c[2 * j - 1], c[2 * j]);

		if (j <= N - e)
			s1 += a;
		else
			s2 += a;
	}
	if (s2 == 0)
		return 0;
	rho = s2 / s1;
	return rho < 1 ? s2 / (1 - rho) : INFINITY;
}

/* The 3 L coefficients (u1, u2, x3) of the unknowns z. */
static void hb_coef3(const hb_ws *w, const double *z, double *coef)
{
	memcpy(coef, z, 2 * (size_t)w->L * sizeof *z);
	hb_deriv(w->w0, w->N, z + w->L, coef + 2 * w->L);
	coef[2 * w->L] = (double)w->w * w->w0;
}

void gb_ihb_eval(const gb_ihb_result *r, double tau, double x[3])
{
	const int L = 2 * r->N + 1;
	double th = tau * r->w0, c1 = cos(th), s1 = sin(th), cj = c1, sj = s1;
	int i, j;

	for (i = 0; i < 3; i++)
		x[i] = r->coef[i * L];
	for (j = 1; j <= r->N; j++) {
		double ct;

		for (i = 0; i < 3; i++)
			x[i] += r->coef[i * L + 2 * j - 1] * cj + r->coef[i * L + 2 * j] * sj;
		ct = cj * c1 - sj * s1;       /* angle addition: (j + 1) th */
		sj = sj * c1 + cj * s1;
		cj = ct;
	}
	x[1] += (double)r->winding * r->w0 * tau;
}

/* Sort the indices idx of the n eigenvalues ev by |Im|. */
static void hb_sort_im(const gsl_vector_complex *ev, size_t *idx, size_t n)
{
	size_t i, j;

	for (i = 0; i < n; i++)
		idx[i] = i;
	for (i = 1; i < n; i++)
		for (j = i; j > 0 && fabs(GSL_IMAG(gsl_vector_complex_get(ev, idx[j]))) <
					 fabs(GSL_IMAG(gsl_vector_complex_get(ev, idx[j - 1])));
		     j--) {
			size_t t = idx[j];

			idx[j] = idx[j - 1];
			idx[j - 1] = t;
		}
}

/* How many eigenvalues of ev lie at z + i k w0 (k any integer, z's own included). */
static int hb_family(const gsl_vector_complex *ev, size_t n, gsl_complex z, double w0)
{
	size_t i;
	int c = 0;

	for (i = 0; i < n; i++) {
		gsl_complex y = gsl_vector_complex_get(ev, i);

		if (fabs(GSL_REAL(y) - GSL_REAL(z)) <= 1e-4 + 1e-3 * fabs(GSL_REAL(z)) &&
		    fabs(remainder(GSL_IMAG(y) - GSL_IMAG(z), w0)) <= 1e-3 * w0)
			c++;
	}
	return c;
}

static void hb_sort_mult(double m[3][2])
{
	int i, j, k;

	for (i = 1; i < 3; i++)
		for (j = i; j > 0 && hypot(m[j][0], m[j][1]) > hypot(m[j - 1][0], m[j - 1][1]);
		     j--)
			for (k = 0; k < 2; k++) {
				double t = m[j][k];

				m[j][k] = m[j - 1][k];
				m[j - 1][k] = t;
			}
}

/*
 * The three Floquet exponents among the nev eigenvalues ev of a Hill matrix: one per
 * family lambda + i k w0, the member nearest the real axis (the central harmonics of the
 * truncated matrix are the accurate ones). Pass 0 takes only eigenvalues with another
 * member of their family among ev (an eigenvalue of the truncation's edge stands alone);
 * when that leaves fewer than 3 families, pass 1 takes every eigenvalue. Returns the
 * families found (<= 3) into lam; idx holds nev.
 */
static size_t hb_hill_pick(const gsl_vector_complex *ev, size_t nev, double w0, size_t *idx,
			   double lam[3][2])
{
	size_t i, k, got = 0;
	int pass;

	hb_sort_im(ev, idx, nev);
	for (pass = 0; pass < 2 && got < 3; pass++) {
		got = 0;
		for (i = 0; i < nev && got < 3; i++) {
			gsl_complex z = gsl_vector_complex_get(ev, idx[i]);
			int same = 0;

			if (pass == 0 && hb_family(ev, nev, z, w0) < 2)
				continue;
			for (k = 0; k < got; k++)
				if (fabs(GSL_REAL(z) - lam[k][0]) <= 1e-4 + 1e-3 * fabs(lam[k][0]) &&
				    fabs(remainder(GSL_IMAG(z) - lam[k][1], w0)) <= 1e-3 * w0)
					same = 1;
			if (same)
				continue;
			lam[got][0] = GSL_REAL(z);
			lam[got][1] = GSL_IMAG(z);
			got++;
		}
	}
	return got;
}

/* The whole spectrum of the n x n matrix in a's storage by LAPACK's dgeev (balanced, no
 * vectors; the storage read as A^T: the same spectrum) into ev. a is overwritten. */
static gb_status hb_dgeev_all(double *a, size_t n, gsl_vector_complex *ev, gb_error *err)
{
	double q1, *wr = hb_vec_alloc(2 * n), *wk = NULL;
	lapack_int lw = -1, nn = (lapack_int)n;
	gb_status rc = GB_OK;
	size_t i;

	if (wr == NULL ||
	    LAPACKE_dgeev_work(LAPACK_COL_MAJOR, 'N', 'N', nn, a, nn, wr, wr + n, NULL, 1,
			       NULL, 1, &q1, lw) != 0 ||
	    (wk = hb_vec_alloc((size_t)q1)) == NULL) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory for the Hill matrix");
		goto out;
	}
	lw = (lapack_int)q1;
	if (LAPACKE_dgeev_work(LAPACK_COL_MAJOR, 'N', 'N', nn, a, nn, wr, wr + n, NULL, 1,
			       NULL, 1, wk, lw) != 0) {
		rc = gb_error_set(err, GB_ENOCONV, "", "Hill's eigenvalue solver failed");
		goto out;
	}
	for (i = 0; i < n; i++)
		gsl_vector_complex_set(ev, i, gsl_complex_rect(wr[i], wr[n + i]));
out:
	free(wk);
	free(wr);
	return rc;
}

/*
 * Hill's exponents by shift-and-invert Arnoldi, for a Hill matrix too large for one
 * uninterruptible dgeev (13 n^3 flops: 0.4 s at n = 579, the default 96 harmonics).
 *
 * The exponents wanted are the family members nearest the real axis, |Im| <= w0 / 2,
 * and the accurate ones are the central ones, near 0: the eigenvalues of (A - sigma)^-1
 * (sigma = 0) largest in modulus. Arnoldi on that operator (one LU of A - sigma, by the
 * cancellable core/lu.c; one solve per step; modified Gram-Schmidt twice) from a fixed
 * start vector, m steps; every few steps the Ritz values theta of the m x m Hessenberg
 * matrix (dgeev with vectors) give mu = sigma + 1 / theta, each kept when its residual
 * |h(m+1,m)| |y_m| (an eigenpair of the operator to that backward error) bounds the
 * error of mu, |d mu| ~ |d theta| / |theta|^2, by HB_ARN_TOL (1 + |mu|). The converged
 * set is handed to the same pick as the full spectrum (hb_hill_pick), and the answer is
 * taken when the three families agree to HB_ARN_TOL between two checks and their real
 * parts sum to the mean trace of the Jacobian within HB_ARN_TRACE (Liouville: the
 * product of the multipliers is exp(T mean tr J); the truncation moves the sum only a
 * little, a missing or wrong family moves it by the family's real part). Cost: one LU
 * (2/3 n^3) and m (~60) solves and Gram-Schmidt sweeps, ~1/10 of dgeev at n = 579;
 * progress is called between steps. *settled is set to 1 and lam filled when the three
 * families settle by HB_ARN_MMAX steps (the caller then checks Liouville: a settled pick
 * that fails it says the matrix is under-resolved), 0 otherwise (LU singular: 0 an
 * exponent; no settling; an invariant subspace too small). No whole-spectrum fallback:
 * at these sizes dgeev takes 0.4 s to seconds, uninterruptible, and its pick fails
 * Liouville as badly when Arnoldi's does.
 */
#define HB_ARN_MMAX 200

/* The caller's progress held at one fraction (the LU's own fractions are not the job's). */
typedef struct hb_hold {
	gb_progress_fn fn;
	void *ctx;
	double frac;
} hb_hold;

static int hb_hold_fn(double f, void *ctx)
{
	const hb_hold *h = ctx;

	(void)f;
	return h->fn != NULL ? h->fn(h->frac, h->ctx) : 0;
}

#define HB_ARN_TOL 1e-10
#define HB_ARN_TRACE 1e-2

static gb_status hb_hill_arnoldi(const double *a, size_t n, double w0,
				 gb_progress_fn progress, void *ctx, double frac,
				 double lam[3][2], int *settled, gb_error *err)
{
	const size_t mmax = n < HB_ARN_MMAX ? n : HB_ARN_MMAX;
	double *B = hb_vec_alloc(n * n), *V = hb_vec_alloc((mmax + 1) * n);
	double *H = calloc((mmax + 1) * mmax, sizeof *H);
	double *Hm = hb_vec_alloc(mmax * mmax), *wr = hb_vec_alloc(2 * mmax);
	double *Y = hb_vec_alloc(mmax * mmax), prev[3][2] = { { 0 } };
	int *ipiv = malloc(n * sizeof *ipiv), have_prev = 0;
	hb_hold hold = { progress, ctx, frac };
	size_t *idx = malloc(mmax * sizeof *idx), i, j, m, next = 30;
	gsl_vector_complex *ev = gsl_vector_complex_alloc(mmax);
	gb_status rc = GB_OK;

	*settled = 0;
	if (!B || !V || !H || !Hm || !wr || !Y || !ipiv || !idx || !ev) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory for the Hill matrix");
		goto out;
	}
	memcpy(B, a, n * n * sizeof *B);   /* sigma = 0: A itself (as A^T: same spectrum) */
	rc = gb_lu_factor((int)n, B, (int)n, ipiv, hb_hold_fn, &hold);
	if (rc == GB_ENOCONV) {            /* 0 is an exponent (a multiplier exactly 1) */
		rc = GB_OK;
		goto out;
	}
	if (rc != GB_OK) {
		if (rc == GB_ECANCELED)
			gb_error_set(err, rc, "", "cancelled");
		goto out;
	}
	for (i = 0; i < n; i++)            /* a fixed start: results do not vary by run */
		V[i] = 1.0 + 0.5 * sin(0.7 * (double)i + 0.3);
	{
		double nv = 0;

		for (i = 0; i < n; i++)
			nv += V[i] * V[i];
		nv = sqrt(nv);
		for (i = 0; i < n; i++)
			V[i] /= nv;
	}
	for (m = 0; m < mmax;) {
		double *w = V + (m + 1) * n, hn = 0, h0 = 0;
		size_t pass;

		if (progress != NULL && progress(frac, ctx) != 0) {
			rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
			goto out;
		}
		memcpy(w, V + m * n, n * sizeof *w);
		rc = gb_lu_solve((int)n, B, (int)n, ipiv, 0, w, NULL, NULL);
		if (rc != GB_OK) {
			if (rc == GB_ECANCELED)
				gb_error_set(err, rc, "", "cancelled");
			goto out;
		}
		for (i = 0; i < n; i++)
			h0 += w[i] * w[i];
		for (pass = 0; pass < 2; pass++)
			for (j = 0; j <= m; j++) {
				const double *v = V + j * n;
				double d = 0;

				for (i = 0; i < n; i++)
					d += v[i] * w[i];
				for (i = 0; i < n; i++)
					w[i] -= d * v[i];
				H[j * mmax + m] += d;
			}
		for (i = 0; i < n; i++)
			hn += w[i] * w[i];
		hn = sqrt(hn);
		H[(m + 1) * mmax + m] = hn;
		m++;
		if (hn > 1e-13 * sqrt(h0))
			for (i = 0; i < n; i++)
				w[i] /= hn;
		if (m < next && m < mmax && hn > 1e-13 * sqrt(h0))
			continue;
		next = next + next / 2;
		{
			/* Ritz pairs of the leading m x m block (column-major copy for LAPACK) */
			lapack_int mm = (lapack_int)m;
			size_t nev = 0, k, got;
			double cur[3][2], dchg = 0;

			for (j = 0; j < m; j++)
				for (i = 0; i < m; i++)
					Hm[j * m + i] = H[i * mmax + j];
			if (LAPACKE_dgeev(LAPACK_COL_MAJOR, 'N', 'V', mm, Hm, mm, wr, wr + m, NULL,
					  1, Y, mm) != 0) {
				rc = gb_error_set(err, GB_ENOCONV, "", "Hill's Ritz values failed");
				goto out;
			}
			for (k = 0; k < m; k++) {
				double tr = wr[k], ti = wr[m + k], yl, t2, res;

				if (ti > 0)        /* columns k, k + 1: re, im of the pair */
					yl = hypot(Y[k * m + m - 1], Y[(k + 1) * m + m - 1]);
				else if (ti < 0)
					yl = hypot(Y[(k - 1) * m + m - 1], Y[k * m + m - 1]);
				else
					yl = fabs(Y[k * m + m - 1]);
				res = hn * yl;
				t2 = tr * tr + ti * ti;
				if (!(t2 > 0))
					continue;
				{
					double mr = tr / t2, mi = -ti / t2; /* mu = 1 / theta */

					if (res / t2 <= HB_ARN_TOL * (1 + hypot(mr, mi)))
						gsl_vector_complex_set(ev, nev++,
								       gsl_complex_rect(mr, mi));
				}
			}
			got = hb_hill_pick(ev, nev, w0, idx, cur);
			if (got < 3)
				goto more;
			if (have_prev)
				for (k = 0; k < 3; k++)
					dchg = fmax(dchg, hypot(cur[k][0] - prev[k][0],
								cur[k][1] - prev[k][1]) /
								  (1 + hypot(cur[k][0], cur[k][1])));
			memcpy(prev, cur, sizeof cur);
			if (have_prev && dchg <= 1e3 * HB_ARN_TOL) {
				/* settled: the answer, or (Liouville fails: the caller's
				 * check) an under-resolved matrix */
				memcpy(lam, cur, sizeof cur);
				*settled = 1;
				goto out;
			}
			have_prev = 1;
		more:
			if (!(hn > 1e-13 * sqrt(h0)))
				break;     /* an invariant subspace, and not enough in it */
		}
	}
out:
	gsl_vector_complex_free(ev);
	free(idx);
	free(ipiv);
	free(Y);
	free(wr);
	free(Hm);
	free(H);
	free(V);
	free(B);
	return rc;
}

/*
 * Hill's multipliers from the Jacobian samples of the last hb_eval: the eigenvalues of
 * H[J] - D on Nh harmonics; one per family lambda + i k w0, the one nearest the real
 * axis (hb_hill_pick). Small matrices (13 n^3 < 1e8 flops: a few ms) and the
 * reference solver take the whole spectrum in one call (dgeev; GSL's nonsymm for ref);
 * larger ones go by shift-and-invert Arnoldi (hb_hill_arnoldi), cancellable; *arnoldi
 * tells which was used. *defect is |sum Re lambda - mean tr J| of the three exponents
 * picked (Liouville's formula holds for the exact exponents), -1 when no three were
 * found. *resolved is 1 when three were found and *defect <= HB_ARN_TRACE (1 + |mean
 * tr J|); otherwise the Hill matrix is under-resolved (or Arnoldi did not settle),
 * mult is zeroed and the caller reports no Hill multipliers: no second, whole-spectrum
 * attempt (uninterruptible seconds at 256 harmonics, and as far off Liouville).
 */
static gb_status hb_hill(hb_ws *w, int Nh, int ref, gb_progress_fn progress, void *ctx,
			 double frac, double mult[3][2], int *arnoldi, double *defect,
			 int *resolved, gb_error *err)
{
	const size_t Lh = 2 * (size_t)Nh + 1, n = 3 * Lh, M = (size_t)w->M;
	gsl_matrix *A = hb_matrix_alloc(n, n);
	gsl_vector_complex *ev = gsl_vector_complex_alloc(n);
	gsl_eigen_nonsymm_workspace *ew = ref ? gsl_eigen_nonsymm_alloc(n) : NULL;
	size_t *idx = malloc(n * sizeof *idx), k;
	double lam[3][2], Tq = 2 * M_PI / w->w0, trace = 0;
	gb_status rc = GB_OK;
	int e, found = 0;

	*arnoldi = 0;
	*resolved = 0;
	*defect = -1;
	memset(mult, 0, 3 * sizeof *mult);
	if (!A || !ev || (ref && !ew) || !idx) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory for the Hill matrix");
		goto out;
	}
	for (e = 0; e < 9; e++) {
		size_t bi = (size_t)(e / 3) * Lh, bl = (size_t)(e % 3) * Lh, r, c;

		hb_trig(w, w->jac + (size_t)e * M);
		for (r = 0; r < Lh; r++) {
			/* 9 Lh^2 entries: 60 ms at 256 harmonics; checked every 64 rows */
			if (progress != NULL && r % HB_ROWS_CHECK == 0 && progress(frac, ctx) != 0) {
				rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
				goto out;
			}
			for (c = 0; c < Lh; c++)
				gsl_matrix_set(A, bi + r, bl + c,
					       hb_H(w, (int)r, (int)c) -
						       (e % 4 == 0 ? hb_D(w, (int)r, (int)c) : 0));
		}
	}
	for (e = 0; e < 9; e += 4)         /* mean trace of J over the period */
		for (k = 0; k < M; k++)
			trace += w->jac[(size_t)e * M + k] / (double)M;
	if (!ref && 13.0 * (double)n * (double)n * (double)n >= 1e8) {
		*arnoldi = 1;
		rc = hb_hill_arnoldi(A->data, n, w->w0, progress, ctx, frac, lam, &found, err);
		if (rc != GB_OK)
			goto out;
	} else {
		if (ref) {
			gsl_eigen_nonsymm_params(0, 1, ew);
			if (gsl_eigen_nonsymm(A, ev, ew) != 0) {
				rc = gb_error_set(err, GB_ENOCONV, "",
						  "Hill's eigenvalue solver failed");
				goto out;
			}
		} else if ((rc = hb_dgeev_all(A->data, n, ev, err)) != GB_OK) {
			goto out;
		}
		found = hb_hill_pick(ev, n, w->w0, idx, lam) >= 3;
	}
	if (!found)
		goto out;
	*defect = fabs(lam[0][0] + lam[1][0] + lam[2][0] - trace);
	if (!(*defect <= HB_ARN_TRACE * (1 + fabs(trace))))
		goto out;
	*resolved = 1;
	for (k = 0; k < 3; k++) {
		double r = exp(lam[k][0] * Tq), ph = lam[k][1] * Tq;

		mult[k][0] = r * cos(ph);
		mult[k][1] = r * sin(ph);
		if (fabs(remainder(ph, 2 * M_PI)) < 1e-9)
			mult[k][1] = 0;   /* a real multiplier stays real */
	}
	hb_sort_mult(mult);
out:
	free(idx);
	if (ew != NULL)
		gsl_eigen_nonsymm_free(ew);
	gsl_vector_complex_free(ev);
	hb_matrix_free(A);
	return rc;
}

static gb_status hb_check(const gb_ihb_spec *s, gb_error *err)
{
	gb_status rc = gb_model_check(&s->model, err);

	if (rc != GB_OK)
		return rc;
	if (s->q < 1 || s->q > GB_SHOOTING_Q_MAX)
		return gb_error_set(err, GB_EINVAL, "q", "q = %d must be in 1..%d", s->q,
				    GB_SHOOTING_Q_MAX);
	if (s->N < 1 || s->N > GB_IHB_N_MAX)
		return gb_error_set(err, GB_EINVAL, "harmonics", "N = %d must be in 1..%d",
				    s->N, GB_IHB_N_MAX);
	if (s->guess == NULL || s->guess_N < 0)
		return gb_error_set(err, GB_EINVAL, "coefficients", "no guess");
	if (!(s->tol > 0) || s->max_iter < 1 || s->max_iter > GB_IHB_ITER_MAX)
		return gb_error_set(err, GB_EINVAL, "tol", "need tol > 0, max_iter in 1..%d",
				    GB_IHB_ITER_MAX);
	if (s->oversample != 0 && (s->oversample < 4 || s->oversample > 64))
		return gb_error_set(err, GB_EINVAL, "oversample", "oversample must be in 4..64");
	if (s->hill_N < 0 || s->hill_N > GB_IHB_HILL_N_MAX || s->method == NULL)
		return gb_error_set(err, GB_EINVAL, "hill_harmonics",
				    "hill harmonics in 0..%d and a method are needed",
				    GB_IHB_HILL_N_MAX);
	return gb_ihb_torque_check(&s->model, &s->torque, s->q, s->N, NULL, err);
}

gb_status gb_ihb_torque_check(const gb_model *m, const gb_torque *torque, int q, int N,
			      long *harmonic, gb_error *err)
{
	gb_torque on;
	long k = 0;
	gb_status rc;

	if (harmonic != NULL)
		*harmonic = 0;
	if (torque == NULL || torque->kind == GB_TORQUE_NONE)
		return GB_OK;
	rc = gb_torque_check(torque, err);
	if (rc != GB_OK)
		return rc;
	if (torque->kind == GB_TORQUE_SQUARE)
		return gb_error_set(err, GB_EINVAL, "torque/type", "a square-wave torque has "
				    "harmonics without end (amplitude 4 A / (pi j) at every odd "
				    "j): harmonic balance with a finite N would solve another "
				    "system; use simulate or shooting for it");
	on = *torque;
	on.t_on = 0;
	rc = gb_shooting_torque_fits(&on, q * gb_model_period(m), 0, &k, err);
	if (rc != GB_OK)
		return rc;
	if (k > N)
		return gb_error_set(err, GB_EINVAL, "harmonics", "the torque is harmonic %ld of "
				    "the base frequency eta / %d (omega q / eta = %ld), above the "
				    "%d harmonics kept: keep at least %ld", k, q, k, N, k);
	if (harmonic != NULL)
		*harmonic = k;
	return GB_OK;
}

/* The torque the orbit feels: on at every tau (a periodic orbit has no switch-on). */
static gb_torque hb_torque_on(const gb_torque *torque)
{
	gb_torque on = *torque;

	on.t_on = 0;
	return on;
}

/* z (2 (2 N + 1)) from the 2 (2 Ng + 1) values g: padded with zeros or cut. */
static void hb_fit(const double *g, int Ng, double *z, int N)
{
	int Lg = 2 * Ng + 1, L = 2 * N + 1, c, i;

	for (c = 0; c < 2; c++)
		for (i = 0; i < L; i++)
			z[c * L + i] = i < Lg ? g[c * Lg + i] : 0;
}

/* The distance of two sets of three multipliers: max |a_k - b_p(k)| over the best
 * pairing p. */
static double hb_mult_dist(double a[3][2], double b[3][2])
{
	static const int P[6][3] = { {0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1},
				     {2, 1, 0} };
	double best = INFINITY;
	int p, k;

	for (p = 0; p < 6; p++) {
		double d = 0;

		for (k = 0; k < 3; k++)
			d = fmax(d, hypot(a[k][0] - b[P[p][k]][0], a[k][1] - b[P[p][k]][1]));
		best = fmin(best, d);
	}
	return best;
}

/* The minimal period (gb_shooting_min_period) of the solution z (2 L) on w. */
static int hb_z_period(const hb_ws *w, const gb_model *m, int q, const double *z)
{
	gb_ihb_result r;
	double sec[3 * GB_SHOOTING_Q_MAX];
	int n, d = q;

	memset(&r, 0, sizeof r);
	r.q = q;
	r.N = w->N;
	r.winding = w->w;
	r.w0 = w->w0;
	r.coef = malloc(3 * (size_t)w->L * sizeof *r.coef);
	if (r.coef == NULL)
		return q;
	hb_coef3(w, z, r.coef);
	for (n = 0; n < q; n++)
		gb_ihb_eval(&r, n * gb_model_period(m), sec + 3 * n);
	d = gb_shooting_min_period(sec, q, GB_PERIOD_TOL);
	free(r.coef);
	return d;
}

gb_status gb_ihb_run(const gb_ihb_spec *s, gb_progress_fn progress, void *ctx,
		     gb_ihb_result *res, gb_error *err)
{
	hb_ws ws = {0}, wh = {0};
	hb_newton nw;
	gb_torque torque;
	double t_start = hb_now(), *z = NULL, *zh = NULL, *xs = NULL, xe[3], phi[9];
	int over = s->oversample ? s->oversample : 4, L, n, k;
	/* Progress: the N / 2 solve, the N solve, the monodromy, the refinement. */
	const double f1 = s->halving && s->N >= 2 ? 0.2 : 0, f2 = s->no_stability ? 1 : 0.85;
	gb_progress_span sp = { progress, ctx, 0, f1 };
	gb_progress_fn spf = gb_progress_span_of(&sp);
	gb_status rc;

	memset(res, 0, sizeof *res);
	res->halving = -1;
	rc = hb_check(s, err);
	if (rc != GB_OK)
		return rc;
	torque = hb_torque_on(&s->torque);
	L = 2 * s->N + 1;
	res->q = s->q;
	res->N = s->N;
	res->winding = s->winding;
	res->w0 = s->model.eta / s->q;
	z = malloc(2 * (size_t)L * sizeof *z);
	res->coef = malloc(3 * (size_t)L * sizeof *res->coef);
	res->section = malloc(3 * (size_t)s->q * sizeof *res->section);
	if (z == NULL || res->coef == NULL || res->section == NULL ||
	    hb_ws_init(&ws, &s->model, &torque, s->q, s->N, s->winding, over) != GB_OK) {
		rc = gb_error_set(err, GB_ENOMEM, "harmonics", "out of memory for N = %d", s->N);
		goto out;
	}
	res->M = ws.M;
	hb_fit(s->guess, s->guess_N, z, s->N);
	if (s->halving && s->N >= 2) {
		int Nh = s->N / 2;

		zh = malloc(2 * (size_t)(2 * Nh + 1) * sizeof *zh);
		if (zh == NULL ||
		    hb_ws_init(&wh, &s->model, &torque, s->q, Nh, s->winding, over) != GB_OK) {
			rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
			goto out;
		}
		hb_fit(s->guess, s->guess_N, zh, Nh);
		rc = hb_solve(&wh, zh, s->tol, s->max_iter, s->reference_solver, spf, &sp, &nw,
			      err);
		res->iterations_total += nw.iterations;
		res->wall_solve_s += nw.wall_solve;
		res->samples += wh.samples;
		if (rc == GB_OK && hb_z_period(&wh, &s->model, s->q, zh) < s->q) {
			/* A shorter orbit at N / 2: neither an estimate nor a start. */
			free(zh);
			zh = NULL;
		} else if (rc == GB_OK) {
			hb_fit(zh, Nh, z, s->N);   /* the N / 2 solution starts the N solve */
		} else if (rc == GB_ENOCONV) {
			/* N / 2 harmonics may hold no solution near the guess (the orbits here
			 * need many): then no halving estimate, and N starts from the guess. */
			free(zh);
			zh = NULL;
			rc = GB_OK;
		} else {
			goto out;
		}
	}
	sp.lo = f1;
	sp.hi = f2;
	rc = hb_solve(&ws, z, s->tol, s->max_iter, s->reference_solver, spf, &sp, &nw, err);
	res->iterations = nw.iterations;
	res->iterations_total += nw.iterations;
	res->residual = nw.residual;
	res->step = nw.step;
	res->wall_solve_s += nw.wall_solve;
	hb_coef3(&ws, z, res->coef);
	for (n = 0; n < s->q; n++)
		gb_ihb_eval(res, n * gb_model_period(&s->model), res->section + 3 * n);
	res->period = gb_shooting_min_period(res->section, s->q, GB_PERIOD_TOL);
	if (rc != GB_OK)
		goto out;
	for (k = 0; k < 3; k++)
		res->tail = fmax(res->tail, hb_tail(res->coef + k * L, s->N));
	if (zh != NULL) {
		/* The N / 2 solution on the N grid against the N solution. */
		size_t M3 = 3 * (size_t)ws.M, i;

		xs = malloc(M3 * sizeof *xs);
		if (xs == NULL) {
			rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
			goto out;
		}
		memcpy(xs, ws.x, M3 * sizeof *xs);
		hb_fit(zh, s->N / 2, z, s->N);
		hb_eval(&ws, z);
		res->halving = 0;
		for (i = 0; i < M3; i++)
			res->halving = fmax(res->halving, fabs(xs[i] - ws.x[i]));
		memcpy(z, res->coef, 2 * (size_t)L * sizeof *z);
		hb_eval(&ws, z);            /* back to the solution's Jacobian for Hill */
	}
	if (s->no_stability)
		goto out;
	/* Hill: a whole-spectrum dgeev only below 1e8 flops (a few ms), else Arnoldi,
	 * which checks between its steps and the pieces of its LU. */
	if (progress != NULL && progress(f2, ctx) != 0) {
		rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
		goto out;
	}
	{
		double t0 = hb_now();

		res->hill_N = s->hill_N ? s->hill_N : GB_IHB_HILL_N_DEFAULT;
		if (res->hill_N > s->N)
			res->hill_N = s->N;
		rc = hb_hill(&ws, res->hill_N, s->reference_solver, progress, ctx, f2,
			     res->hill, &res->hill_arnoldi, &res->hill_liouville,
			     &res->hill_resolved, err);
		res->wall_hill_s = hb_now() - t0;
		if (rc != GB_OK)
			goto out;
	}
	sp.lo = f2;
	sp.hi = 0.9;
	rc = gb_shooting_map_torque(&s->model, &torque, s->method, &s->ode, 0.0, res->section,
				    s->q, NULL, xe, phi, &res->stats, spf, &sp, err);
	if (rc == GB_OK && gb_shooting_eigen3(phi, res->mult) != GB_OK)
		rc = gb_error_set(err, GB_ENOCONV, "", "the eigenvalue solver failed");
	if (rc != GB_OK)
		goto out;
	{
		/* The reference multipliers: the orbit refined by shooting. */
		gb_shooting_spec sh;
		gb_shooting_result sr;
		gb_error e2 = {0};

		memset(&sh, 0, sizeof sh);
		sh.model = s->model;
		sh.q = s->q;
		memcpy(sh.guess, res->section, sizeof sh.guess);
		sh.winding_given = 1;
		sh.winding = s->winding;
		sh.tol = 1e-11;
		sh.max_iter = 20;
		sh.method = s->method;
		sh.ode = s->ode;
		sh.torque = torque;
		sp.lo = 0.9;
		sp.hi = 1;
		rc = gb_shooting_run(&sh, spf, &sp, &sr, &e2);
		if (rc == GB_ECANCELED) {
			gb_shooting_result_clear(&sr);
			rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
			goto out;
		}
		if (rc == GB_OK) {
			memcpy(res->mult_ref, sr.mult, sizeof res->mult_ref);
			res->mult_error = hb_mult_dist(res->mult, sr.mult);
			res->hill_error = res->hill_resolved ? hb_mult_dist(res->hill, sr.mult) : -1;
		} else {
			res->mult_error = -1;
			res->hill_error = res->hill_resolved ? hb_mult_dist(res->hill, res->mult)
							     : -1;
		}
		rc = GB_OK;
		res->stats.nfe += sr.stats.nfe;
		res->stats.accepted += sr.stats.accepted;
		res->stats.rejected += sr.stats.rejected;
		gb_shooting_result_clear(&sr);
	}
	res->stable = res->hill_stable = 1;
	for (k = 0; k < 3; k++) {
		if (!(hypot(res->mult[k][0], res->mult[k][1]) < 1))
			res->stable = 0;
		if (!res->hill_resolved || !(hypot(res->hill[k][0], res->hill[k][1]) < 1))
			res->hill_stable = 0;
	}
out:
	res->samples += ws.samples;
	res->wall_s = hb_now() - t_start;
	free(xs);
	free(zh);
	free(z);
	hb_ws_clear(&wh);
	hb_ws_clear(&ws);
	return rc;
}

/* The next N from the decay of the harmonics of coef (3 L at N): see ihb.h. */
static int hb_next_N(const double *coef, int N, double tail, double tol)
{
	const int L = 2 * N + 1, e = N / 8 > 0 ? N / 8 : 1;
	double B[8] = {0}, sx = 0, sy = 0, sxx = 0, sxy = 0, slope, want;
	int j, k, b, nb = 0, Nn;

	if (N >= 16 && isfinite(tail) && tail > 0) {
		for (j = 1; j <= N; j++) {
			double a = 0;

			for (k = 0; k < 3; k++)
				a = fmax(a, hypot(coef[k * L + 2 * j - 1], coef[k * L + 2 * j]));
			b = (j - 1) / e;
			if (b < 8)
				B[b] += a;
		}
		for (b = 4; b < 8; b++)
			if (B[b] > 0) {
				double x = (b + 0.5) * e, y = log(B[b]);

				sx += x;
				sy += y;
				sxx += x * x;
				sxy += x * y;
				nb++;
			}
		slope = nb >= 2 ? (nb * sxy - sx * sy) / (nb * sxx - sx * sx) : 0;
		if (slope < 0) {   /* ln rho */
			want = N + 8.0 / 7.0 * log(tol / (3 * tail)) / slope;
			if (want < 9.0 * N / 8)
				want = 9.0 * N / 8;
			if (want > 3.0 * N)
				want = 3.0 * N;
			Nn = (int)ceil(want / 8) * 8;
			return Nn;
		}
	}
	return (3 * N / 2 + 1) / 2 * 2;
}

gb_status gb_ihb_run_auto(const gb_ihb_auto_spec *a, gb_progress_fn progress, void *ctx,
			  gb_ihb_result *res, int *trials, gb_error *err)
{
	gb_ihb_spec s = a->base;
	gb_ihb_result r;
	double *prev = NULL;             /* the last solution of minimal period q: u1, u2 */
	int N = a->N0, prevN = 0, q = a->base.q;
	gb_status rc = GB_OK;
	gb_error e1 = {0};
	char why[2 * sizeof err->msg] = "";
	/* Progress: the t-th solve reports into [1 - 0.7^t, 1 - 0.7^(t + 1)] (the number of
	 * solves is not known ahead), the final one into [1 - 0.7^t, 1]. */
	gb_progress_span sp = { progress, ctx, 0, 0 };
	gb_progress_fn spf = gb_progress_span_of(&sp);

	memset(res, 0, sizeof *res);
	*trials = 0;
	if (a->N0 < 1 || a->N_max < a->N0 || a->N_max > GB_IHB_N_MAX || !(a->truncation_tol > 0))
		return gb_error_set(err, GB_EINVAL, "harmonics", "need 1 <= N0 <= N_max <= %d and "
				    "truncation_tol > 0", GB_IHB_N_MAX);
	for (;;) {
		int k, ok = 0, last = N >= a->N_max;

		s.N = N;
		s.halving = 0;
		s.no_stability = 1;
		for (k = 0; k < 2 && !ok; k++) {
			/* From the last solution, then (or without one) from the guess. */
			const int from_prev = k == 0 && prev != NULL;

			if (k == 1 && (prev == NULL || a->legacy))
				break;
			s.guess = from_prev ? prev : a->base.guess;
			s.guess_N = from_prev ? prevN : a->base.guess_N;
			memset(&e1, 0, sizeof e1);
			sp.lo = 1 - pow(0.7, *trials);
			sp.hi = 1 - pow(0.7, *trials + 1);
			rc = gb_ihb_run(&s, spf, &sp, &r, &e1);
			++*trials;
			res->iterations_total += r.iterations_total;
			res->samples += r.samples;
			res->wall_solve_s += r.wall_solve_s;
			if (rc == GB_ECANCELED || rc == GB_ENOMEM || rc == GB_EINVAL) {
				gb_ihb_result_clear(&r);
				*err = e1;
				goto fail;
			}
			if (rc == GB_OK && (a->legacy || r.period == q)) {
				ok = 1;
				break;
			}
			if (a->legacy) {   /* the former growth ends at the first failure */
				gb_ihb_result_clear(&r);
				*err = e1;
				goto fail;
			}
			if (rc == GB_OK)
				snprintf(why, sizeof why, "at N = %d the solution is the %d T orbit "
					 "traversed %d times (its section points repeat after %d T)",
					 N, r.period, q / r.period, r.period);
			else
				snprintf(why, sizeof why, "at N = %d: %s", N, e1.msg);
			gb_ihb_result_clear(&r);
		}
		if (ok) {
			size_t n2 = 2 * (size_t)(2 * N + 1);
			double *next = realloc(prev, n2 * sizeof *next);
			double tail = r.tail;

			if (next == NULL) {
				gb_ihb_result_clear(&r);
				rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
				goto fail;
			}
			prev = next;
			memcpy(prev, r.coef, n2 * sizeof *prev);
			prevN = N;
			if (tail <= a->truncation_tol || last) {
				/* Once more at this N with the estimates and stability. */
				int tot = res->iterations_total;
				unsigned long smp = res->samples;
				double ws = res->wall_solve_s;

				gb_ihb_result_clear(&r);
				s.guess = prev;
				s.guess_N = N;
				s.halving = 1;
				s.no_stability = a->base.no_stability;
				sp.lo = 1 - pow(0.7, *trials);
				sp.hi = 1;
				rc = gb_ihb_run(&s, spf, &sp, res, err);
				++*trials;
				res->iterations_total += tot;
				res->samples += smp;
				res->wall_solve_s += ws;
				free(prev);
				if (rc == GB_OK && !(tail <= a->truncation_tol))
					rc = gb_error_set(err, GB_ENOCONV, "truncation_tol", "the truncation "
							  "estimate %.3g at N = %d (the largest) is above "
							  "truncation_tol = %.3g: give a larger tolerance, or "
							  "harmonics", tail, N, a->truncation_tol);
				return rc;
			}
			N = a->legacy ? (3 * N / 2 + 1) / 2 * 2
				      : hb_next_N(r.coef, N, tail, a->truncation_tol);
			gb_ihb_result_clear(&r);
		} else {
			if (last)
				break;
			N = (3 * N / 2 + 1) / 2 * 2;
		}
		if (N > a->N_max)
			N = a->N_max;
	}
	free(prev);
	return gb_error_set(err, GB_ENOCONV, "harmonics", "no N from %d to %d gave a solution of "
			    "minimal period %d T (%s): give harmonics, or another guess or "
			    "initial state", a->N0, a->N_max, q, why);
fail:
	free(prev);
	return rc;
}

void gb_ihb_result_clear(gb_ihb_result *res)
{
	if (res == NULL)
		return;
	free(res->coef);
	free(res->section);
	memset(res, 0, sizeof *res);
}

typedef struct hb_plain {
	const gb_model *m;        /* borrowed */
	const gb_torque *torque;  /* borrowed, never NULL */
	long piece;               /* its piece, maintained at the switches */
} hb_plain;

static int hb_plain_rhs(double t, const double *x, double *dx, void *params)
{
	const hb_plain *p = params;

	gb_model_rhs(p->m, t, x, gb_torque_value(p->torque, p->piece, t), dx);
	return 0;
}

gb_status gb_ihb_guess_trajectory(const gb_model *m, const double x0[3],
				  long transient_periods, int q, int N,
				  const gb_stepper_type *method, const gb_ode_opts *opts,
				  double *coef, long *winding, gb_ode_stats *stats,
				  gb_progress_fn progress, void *ctx, gb_error *err)
{
	return gb_ihb_guess_trajectory_torque(m, NULL, x0, transient_periods, q, N, method,
					      opts, coef, winding, stats, progress, ctx, err);
}

gb_status gb_ihb_guess_trajectory_torque(const gb_model *m, const gb_torque *torque,
					 const double x0[3], long transient_periods, int q,
					 int N, const gb_stepper_type *method,
					 const gb_ode_opts *opts, double *coef, long *winding,
					 gb_ode_stats *stats, gb_progress_fn progress, void *ctx,
					 gb_error *err)
{
	gb_torque none, on;
	hb_plain pl = { m, NULL, 0 };
	gb_ode_system sys = { hb_plain_rhs, 3, &pl, NULL, NULL };
	double t_switch;
	long steps = 0;
	hb_ws ws;
	gb_ode *ode = NULL;
	double T = gb_model_period(m), t1, h, w0 = m->eta / q, x2end, *p = NULL;
	gb_status rc;
	int k, M;

	memset(&none, 0, sizeof none);
	on = hb_torque_on(torque != NULL ? torque : &none);
	pl.torque = &on;
	pl.piece = gb_torque_piece(&on, 0.0);
	t_switch = gb_torque_switch_after(&on, pl.piece);
	if (hb_ws_init(&ws, m, NULL, q, N, 0, 4) != GB_OK)
		return gb_error_set(err, GB_ENOMEM, "", "out of memory");
	M = ws.M;
	t1 = (double)transient_periods * T;
	h = q * T / M;
	p = malloc(3 * (size_t)M * sizeof *p);
	ode = p != NULL ? gb_ode_new(method, &sys, opts, err) : NULL;
	if (ode == NULL) {
		rc = p == NULL ? gb_error_set(err, GB_ENOMEM, "", "out of memory")
			       : (err ? err->code : GB_ENOMEM);
		goto out;
	}
	rc = gb_ode_reset(ode, 0.0, x0);
	for (k = 0; rc == GB_OK && k <= M; k++) {
		double tk = k < M ? t1 + k * h : t1 + q * T;

		while (rc == GB_OK && gb_ode_t(ode) < tk) {
			if (progress != NULL && ++steps % GB_SHOOTING_CHECK_STEPS == 0 &&
			    progress(gb_ode_t(ode) / (t1 + q * T), ctx) != 0) {
				rc = GB_ECANCELED;
			} else {
				rc = gb_shooting_step(ode, &on, &pl.piece, &t_switch, tk);
			}
		}
		if (rc == GB_OK && k < M) {
			p[k] = gb_ode_x(ode)[0];
			p[M + k] = gb_ode_x(ode)[1];
			p[2 * M + k] = gb_ode_x(ode)[2];
		}
	}
	if (rc == GB_ECANCELED) {
		gb_error_set(err, rc, "", "cancelled");
		goto out;
	}
	if (rc != GB_OK) {
		gb_error_set(err, rc, "initial", "the guess's integration failed at tau = %.17g",
			     gb_ode_t(ode));
		goto out;
	}
	x2end = gb_ode_x(ode)[1];
	*winding = lround((x2end - p[M]) / (2 * M_PI));
	for (k = 0; k < M; k++)
		p[M + k] -= (double)*winding * w0 * k * h;
	hb_analyse(&ws, p, coef);
	hb_analyse(&ws, p + M, coef + ws.L);
	/* The mean of beta to the copy nearest 0: the flow is 2 pi-periodic in beta. */
	coef[ws.L] -= 2 * M_PI * nearbyint(coef[ws.L] / (2 * M_PI));
out:
	if (stats != NULL && ode != NULL) {
		const gb_ode_stats *st = gb_ode_get_stats(ode);

		stats->nfe += st->nfe;
		stats->accepted += st->accepted;
		stats->rejected += st->rejected;
	}
	gb_ode_free(ode);
	free(p);
	hb_ws_clear(&ws);
	return rc;
}

/*
 * Continuation on the IHB equations (see ihb.h). y = (z, gamma), n = 2 L + 1 unknowns;
 * the augmented matrix [dR/dz | dR/dgamma; c] is assembled in full and factorised by LU
 * for each corrector iteration and once more for the tangent at each point.
 */
#define HC_NEWTON_MAX 8      /* corrector iterations */
#define HC_DS_MIN 1e-7       /* smallest arclength step */
#define HC_COS_MAX 0.906     /* cos 25 degrees: the largest turn of the tangent */
#define HC_LOC_MAX 40        /* secant steps of a location */
#define HC_MU_TOL 1e-10      /* a located multiplier's distance to +-1 */

typedef struct hc_ctx {
	const gb_ihb_cont_spec *s;  /* the spec */
	gb_model m;                 /* working copy; m.gamma follows y */
	hb_ws ws;                   /* the harmonic-balance workspace (with dg) */
	gb_torque torque;           /* the spec's, acting at every tau (hb_torque_on) */
	size_t n;                   /* unknowns 2 L + 1 */
	gsl_matrix *A;              /* n x n augmented matrix */
	int *ipiv;                  /* its LU pivots */
	gsl_vector *b, *dy;         /* right-hand side and solution */
	double *R;                  /* 2 L residual */
	double *coef;               /* 3 L coefficients of the current point */
	gb_cont_result *res;        /* being filled */
	double dp_max;              /* largest |dgamma| per step */
	gb_progress_fn progress;    /* the caller's (may be NULL) */
	void *pctx;                 /* its context */
	double f;                   /* the fraction done (points made) */
	int stopped;                /* progress asked to stop: every solve fails */
	gb_cont_point *p0;          /* side 1: the finished side 0 (checkpoints) ... */
	int n0, e0;                 /* ... its points and end */
} hc_ctx;

/* The check inside the assemblies, LUs and integrations: once progress asked to stop,
 * every later call says so. */
static int hc_check_fn(double f, void *ctx)
{
	hc_ctx *c = ctx;

	(void)f;
	if (!c->stopped && c->progress != NULL && c->progress(c->f, c->pctx) != 0)
		c->stopped = 1;
	return c->stopped;
}

/* Residual and augmented matrix at y with the last row cv; returns |R|_2. */
static double hc_assemble(hc_ctx *c, const double *y, const double *cv)
{
	const size_t L2 = c->n - 1, M = (size_t)c->ws.M;
	gsl_matrix_view Az = gsl_matrix_submatrix(c->A, 0, 0, L2, L2);
	double norm;
	size_t i;
	int j;

	c->m.gamma = y[L2];
	norm = hb_residual(&c->ws, y, c->R);
	if (hb_assemble(&c->ws, &Az.matrix, hc_check_fn, c, c->f) != 0)
		return INFINITY;
	/* dR/dgamma = -P df/dgamma: exact, as the forcing enters f linearly in gamma. */
	for (j = 0; j < 2; j++) {
		hb_analyse(&c->ws, c->ws.dg + (size_t)j * M, c->ws.cf);
		for (i = 0; i < (size_t)c->ws.L; i++)
			gsl_matrix_set(c->A, (size_t)j * (size_t)c->ws.L + i, L2, -c->ws.cf[i]);
	}
	for (i = 0; i < c->n; i++)
		gsl_matrix_set(c->A, L2, i, cv[i]);
	return norm;
}

/* Solve the assembled system for b into dy; 0, or -1 when singular or stopped. */
static int hc_lu(hc_ctx *c)
{
	if (c->stopped)
		return -1;
	gsl_vector_memcpy(c->dy, c->b);
	return hb_lu(c->A, c->ipiv, NULL, c->dy->data, 0, hc_check_fn, c) != 0 ? -1 : 0;
}

/* Newton on R(y) = 0, cv . y = v from y (in place); iterations, or -1 on failure. */
static int hc_correct(hc_ctx *c, double *y, const double *cv, double v)
{
	const double tol = c->s->tol;
	int it;
	size_t i;

	for (it = 0; it < HC_NEWTON_MAX && !c->stopped; it++) {
		double g = -v, dn = 0;

		hc_assemble(c, y, cv);
		for (i = 0; i < c->n; i++)
			g += cv[i] * y[i];
		for (i = 0; i + 1 < c->n; i++)
			gsl_vector_set(c->b, i, -c->R[i]);
		gsl_vector_set(c->b, c->n - 1, -g);
		if (hc_lu(c) != 0)
			return -1;
		for (i = 0; i < c->n; i++) {
			double d = gsl_vector_get(c->dy, i);

			y[i] += d;
			dn = fmax(dn, fabs(d));
		}
		if (!(dn <= 1.0))
			return -1;
		if (dn <= tol)
			return it + 1;
	}
	return -1;
}

/* The unit tangent at y oriented by prev: [dR; prev] t = e_n. 0, or -1. */
static int hc_tangent(hc_ctx *c, const double *y, const double *prev, double *t)
{
	double nt = 0;
	size_t i;

	hc_assemble(c, y, prev);
	gsl_vector_set_zero(c->b);
	gsl_vector_set(c->b, c->n - 1, 1.0);
	if (hc_lu(c) != 0)
		return -1;
	for (i = 0; i < c->n; i++)
		nt += gsl_vector_get(c->dy, i) * gsl_vector_get(c->dy, i);
	nt = sqrt(nt);
	if (!(nt > 0) || !isfinite(nt))
		return -1;
	for (i = 0; i < c->n; i++)
		t[i] = gsl_vector_get(c->dy, i) / nt;
	return 0;
}

static double hc_det3(const double a[9])
{
	return a[0] * (a[4] * a[8] - a[5] * a[7]) - a[1] * (a[3] * a[8] - a[5] * a[6]) +
	       a[2] * (a[3] * a[7] - a[4] * a[6]);
}

/* The point at y: section, tail, monodromy from the section state, multipliers. */
static gb_status hc_fill(hc_ctx *c, const double *y, gb_cont_point *pt, gb_error *err)
{
	const int q = c->s->q, L = c->ws.L;
	gb_ihb_result r;
	double xe[3], a[9], b[9];
	gb_status rc;
	int k;

	memset(pt, 0, sizeof *pt);
	memset(&r, 0, sizeof r);
	r.q = q;
	r.N = c->ws.N;
	r.winding = c->ws.w;
	r.w0 = c->ws.w0;
	r.coef = c->coef;
	hb_coef3(&c->ws, y, c->coef);
	for (k = 0; k < q; k++)
		gb_ihb_eval(&r, k * gb_model_period(&c->m), pt->x + 3 * k);
	for (k = 0; k < 3; k++)
		pt->tail = fmax(pt->tail, hb_tail(c->coef + k * L, c->ws.N));
	pt->p = y[c->n - 1];
	c->m.gamma = pt->p;
	rc = gb_shooting_map_torque(&c->m, &c->torque, c->s->method, &c->s->ode, 0.0, pt->x, q,
				    NULL, xe, pt->monodromy, &c->res->stats, hc_check_fn, c, err);
	c->res->maps++;
	if (rc != GB_OK)
		return rc;
	if (gb_shooting_eigen3(pt->monodromy, pt->mult) != GB_OK)
		return gb_error_set(err, GB_ENOCONV, "", "the eigenvalue solver failed");
	pt->stable = 1;
	for (k = 0; k < 3; k++)
		if (!(hypot(pt->mult[k][0], pt->mult[k][1]) < 1))
			pt->stable = 0;
	for (k = 0; k < 9; k++) {
		a[k] = pt->monodromy[k] - (k % 4 == 0 ? 1.0 : 0.0);
		b[k] = pt->monodromy[k] + (k % 4 == 0 ? 1.0 : 0.0);
	}
	pt->det_minus = hc_det3(a);
	pt->det_plus = hc_det3(b);
	return GB_OK;
}

/* The real multiplier nearest target (-1 or +1) of pt: its index. */
static int hc_nearest(const gb_cont_point *pt, double target)
{
	int k, best = 0;

	for (k = 1; k < 3; k++)
		if (hypot(pt->mult[k][0] - target, pt->mult[k][1]) <
		    hypot(pt->mult[best][0] - target, pt->mult[best][1]))
			best = k;
	return best;
}

/*
 * Locate the sign change of det(Phi + I) (pd) or det(Phi - I) between the points ya
 * and yb (Illinois on the chord parameter; each trial corrected on the hyperplane
 * through it normal to the chord) into f. work holds 3 n.
 */
static void hc_locate(hc_ctx *c, const double *ya, const double *yb,
		      const gb_cont_point *pa, const gb_cont_point *pb, int pd, double *work,
		      gb_cont_bif *f)
{
	const double target = pd ? -1.0 : 1.0;
	double *ch = work, *yt = work + c->n, t0 = 0, t1 = 1, g0, g1, nc = 0;
	gb_cont_point pm = *pb;
	gb_error err = {0};
	int it, side = 0, k;
	size_t i;

	f->at = *pb;
	f->iterations = 0;
	g0 = pd ? pa->det_plus : pa->det_minus;
	g1 = pd ? pb->det_plus : pb->det_minus;
	for (i = 0; i < c->n; i++) {
		ch[i] = yb[i] - ya[i];
		nc += ch[i] * ch[i];
	}
	nc = sqrt(nc);
	for (i = 0; i < c->n; i++)
		ch[i] /= nc;
	for (it = 0; it < HC_LOC_MAX && !c->stopped; it++) {
		double th = (t0 * g1 - t1 * g0) / (g1 - g0), v = 0, g;

		for (i = 0; i < c->n; i++) {
			yt[i] = ya[i] + th * nc * ch[i];
			v += ch[i] * yt[i];
		}
		if (hc_correct(c, yt, ch, v) < 0 || hc_fill(c, yt, &pm, &err) != GB_OK)
			break;
		g = pd ? pm.det_plus : pm.det_minus;
		k = hc_nearest(&pm, target);
		f->at = pm;
		f->iterations = it + 1;
		if (hypot(pm.mult[k][0] - target, pm.mult[k][1]) <= HC_MU_TOL || t1 - t0 <= 1e-13 ||
		    g == 0)
			break;
		if (g * g1 > 0) {          /* Illinois: the end kept twice has its value halved */
			t1 = th;
			g1 = g;
			if (side == -1)
				g0 *= 0.5;
			side = -1;
		} else {
			t0 = th;
			g0 = g;
			if (side == 1)
				g1 *= 0.5;
			side = 1;
		}
	}
	k = hc_nearest(&f->at, target);
	f->mult[0] = f->at.mult[k][0];
	f->mult[1] = f->at.mult[k][1];
	gb_shooting_nullvec(f->at.monodromy, f->mult[0], f->vec);
	f->located = hypot(f->mult[0] - target, f->mult[1]) <= 1e-6;
}

/* The bifurcations between pts[np - 2] and pts[np - 1] (at ya, yb), dir the branch's
 * direction sign, sidx its side (recorded in bside for the merge). */
static void hc_detect(hc_ctx *c, const double *ya, const double *yb, const double *ta,
		      const double *tb, const gb_cont_point *pts, int np, int sidx, int *bside,
		      double *work)
{
	const gb_cont_point *pa = &pts[np - 2], *pb = &pts[np - 1];
	int kind;

	for (kind = 0; kind < 2; kind++) {
		double ga = kind == 0 ? pa->det_plus : pa->det_minus,
		       gbv = kind == 0 ? pb->det_plus : pb->det_minus;
		gb_cont_bif *f;

		if (!(ga * gbv < 0))
			continue;
		if (c->res->nbif >= GB_CONT_BIF_MAX) {
			c->res->dropped++;
			continue;
		}
		f = &c->res->bif[c->res->nbif];
		memset(f, 0, sizeof *f);
		f->type = kind == 0 ? GB_CONT_PERIOD_DOUBLING
			  : ta[c->n - 1] * tb[c->n - 1] < 0 ? GB_CONT_FOLD : GB_CONT_BRANCH_POINT;
		f->branch = 0;
		f->between = np - 2;
		f->child = -1;
		hc_locate(c, ya, yb, pa, pb, kind == 0, work, f);
		bside[c->res->nbif++] = sidx;
	}
}

/*
 * One side of the branch from y0 with tangent t0 (both n), pts[0] filled by the caller.
 * Fills pts[1..], *np and *end; failures shrink the step and at worst end the side.
 */
static gb_status hc_side(hc_ctx *c, const double *y0, const double *t0, gb_cont_point *pts,
			 int *np, int *end, int sidx, int *bside, gb_progress_fn progress,
			 void *ctx, int *done, const gb_ihb_cont_snap *rs)
{
	const gb_ihb_cont_spec *s = c->s;
	const size_t n = c->n;
	double *buf = malloc(7 * n * sizeof *buf), *y, *t, *yn, *tn, *ep, *work;
	double ds_max = s->ds_max > 0 ? s->ds_max : GB_CONT_DS_MAX_DEFAULT, ds = ds_max / 5;
	gb_status rc = GB_OK;
	gb_error err = {0};
	size_t i;

	*np = 1;
	*end = GB_CONT_END_POINTS;
	if (buf == NULL)
		return GB_ENOMEM;
	y = buf;
	t = y + n;
	yn = t + n;
	tn = yn + n;
	ep = tn + n;
	work = ep + n;
	memcpy(y, y0, n * sizeof *y);
	memcpy(t, t0, n * sizeof *t);
	memset(ep, 0, n * sizeof *ep);
	ep[n - 1] = 1;
	if (rs != NULL) {          /* pts[0 .. rs->np - 1] are the resumed ones */
		memcpy(y, rs->y, n * sizeof *y);
		memcpy(t, rs->t, n * sizeof *t);
		ds = rs->ds;
		*np = rs->np;
		*done = rs->done;
	}
	while (*np < s->max_points) {
		double v = 0, cs = 0, bound = NAN, dist = 0;
		int it, ok;

		if (s->save != NULL) {
			gb_ihb_cont_snap snap = { .side = sidx, .np = *np, .pts = pts,
						  .n0 = c->n0, .e0 = c->e0,
						  .p0 = sidx == 1 ? c->p0 : NULL, .n = n, .y = y,
						  .t = t, .ds = ds, .done = *done, .bside = bside,
						  .res = c->res };

			s->save(&snap, s->save_ctx);
		}

		c->f = fmin((double)++*done / (2.0 * s->max_points), 1.0);
		if (hc_check_fn(c->f, c)) {
			rc = GB_ECANCELED;
			break;
		}
		for (i = 0; i < n; i++) {
			yn[i] = y[i] + ds * t[i];
			v += t[i] * yn[i];
		}
		it = hc_correct(c, yn, t, v);
		ok = it >= 0 && hc_tangent(c, yn, t, tn) == 0;
		for (i = 0; ok && i < n; i++)
			cs += t[i] * tn[i];
		if (ok && (cs < HC_COS_MAX || fabs(yn[n - 1] - y[n - 1]) > c->dp_max))
			ok = 0;
		if (ok && (yn[n - 1] > s->to || yn[n - 1] < s->from)) {
			bound = yn[n - 1] > s->to ? s->to : s->from;
			ok = hc_correct(c, yn, ep, bound) >= 0 && hc_tangent(c, yn, t, tn) == 0;
		}
		if (ok && hc_fill(c, yn, &pts[*np], &err) != GB_OK)
			ok = 0;
		if (c->stopped) {
			rc = GB_ECANCELED;
			break;
		}
		if (!ok) {
			ds *= 0.5;
			if (ds < HC_DS_MIN) {
				*end = GB_CONT_END_STEP;
				break;
			}
			continue;
		}
		for (i = 0; i < n; i++)
			dist += (yn[i] - y[i]) * (yn[i] - y[i]);
		pts[*np].s = pts[*np - 1].s + sqrt(dist);
		pts[*np].iterations = it;
		pts[*np].tan[3] = tn[n - 1];
		(*np)++;
		hc_detect(c, y, yn, t, tn, pts, *np, sidx, bside, work);
		memcpy(y, yn, n * sizeof *y);
		memcpy(t, tn, n * sizeof *t);
		if (!isnan(bound)) {
			*end = GB_CONT_END_BOUND;
			break;
		}
		if (it <= 3)
			ds = fmin(1.5 * ds, ds_max);
		else if (it >= 6)
			ds *= 0.6;
	}
	free(buf);
	return rc;
}

static gb_status hc_check(const gb_ihb_cont_spec *s, gb_error *err)
{
	gb_status rc = gb_model_check(&s->model, err);

	if (rc != GB_OK)
		return rc;
	if (s->q < 1 || s->q > GB_CONT_Q_MAX)
		return gb_error_set(err, GB_EINVAL, "q", "q = %d must be in 1..%d", s->q,
				    GB_CONT_Q_MAX);
	if (s->N < 1 || s->N > GB_IHB_N_MAX || s->start == NULL)
		return gb_error_set(err, GB_EINVAL, "harmonics", "N = %d must be in 1..%d, with "
				    "a start", s->N, GB_IHB_N_MAX);
	if (!(s->from < s->to) || !(s->model.gamma >= s->from && s->model.gamma <= s->to))
		return gb_error_set(err, GB_EINVAL, "continuation", "need from < to with gamma "
				    "= %.17g between them", s->model.gamma);
	if (s->max_points < 2 || s->max_points > GB_CONT_POINTS_MAX)
		return gb_error_set(err, GB_EINVAL, "max_points", "max_points must be in 2..%d",
				    GB_CONT_POINTS_MAX);
	if (!(s->tol > 0) || !(s->ds_max >= 0) || !(s->dp_max >= 0) || s->method == NULL)
		return gb_error_set(err, GB_EINVAL, "tol", "need tol > 0, ds_max >= 0, dp_max "
				    ">= 0 and a method");
	if (s->oversample != 0 && (s->oversample < 4 || s->oversample > 64))
		return gb_error_set(err, GB_EINVAL, "oversample", "oversample must be in 4..64");
	return gb_ihb_torque_check(&s->model, &s->torque, s->q, s->N, NULL, err);
}

/* The two sides into br[0]: side 0 reversed, then side 1 without its start. */
static gb_status hc_merge(gb_cont_result *res, const gb_cont_point *p0, int n0, int e0,
			  const gb_cont_point *p1, int n1, int e1, const int *bside)
{
	gb_cont_branch *br = &res->br[0];
	double S0 = p0[n0 - 1].s;
	int k;

	br->pt = malloc((size_t)(n0 + n1 - 1) * sizeof *br->pt);
	if (br->pt == NULL)
		return GB_ENOMEM;
	for (k = 0; k < n0; k++) {
		br->pt[k] = p0[n0 - 1 - k];
		br->pt[k].s = S0 - p0[n0 - 1 - k].s;
		br->pt[k].tan[3] = -br->pt[k].tan[3];
	}
	for (k = 1; k < n1; k++) {
		br->pt[n0 - 1 + k] = p1[k];
		br->pt[n0 - 1 + k].s = S0 + p1[k].s;
	}
	br->n = n0 + n1 - 1;
	br->end[0] = e0;
	br->end[1] = e1;
	br->parent = -1;
	for (k = 0; k < res->nbif; k++) {
		gb_cont_bif *f = &res->bif[k];

		f->between = bside[k] == 0 ? n0 - 2 - f->between : n0 - 1 + f->between;
		f->at.tan[3] = bside[k] == 0 ? -f->at.tan[3] : f->at.tan[3];
	}
	res->nbranch = 1;
	return GB_OK;
}

/* Is rs a state of a run of s (with c's unknowns)? */
static int hc_snap_fits(const gb_ihb_cont_spec *s, const hc_ctx *c, const gb_ihb_cont_snap *rs)
{
	const gb_cont_result *r = rs->res;

	return r != NULL && rs->pts != NULL && rs->y != NULL && rs->t != NULL &&
	       rs->bside != NULL && rs->n == c->n && (rs->side == 0 || rs->side == 1) &&
	       rs->np >= 1 && rs->np <= s->max_points && rs->ds > 0 && isfinite(rs->ds) &&
	       r->nbif >= 0 && r->nbif <= GB_CONT_BIF_MAX &&
	       (rs->side == 0 || (rs->p0 != NULL && rs->n0 >= 1 && rs->n0 <= s->max_points));
}

gb_status gb_ihb_cont_run(const gb_ihb_cont_spec *s, gb_progress_fn progress, void *ctx,
			  gb_cont_result *res, gb_error *err)
{
	const gb_ihb_cont_snap *rs = s->resume;
	hc_ctx c;
	double t_start = hb_now(), *y0 = NULL, *tp = NULL, *tm = NULL, *ep = NULL;
	gb_cont_point *p0 = NULL, *p1 = NULL;
	int bside[GB_CONT_BIF_MAX], n0 = 1, n1 = 1, e0 = 0, e1 = 0, done = 0, L, bad;
	gb_status rc;

	memset(res, 0, sizeof *res);
	memset(&c, 0, sizeof c);
	rc = hc_check(s, err);
	if (rc != GB_OK)
		return rc;
	L = 2 * s->N + 1;
	c.s = s;
	c.m = s->model;
	c.res = res;
	c.n = 2 * (size_t)L + 1;
	c.dp_max = s->dp_max > 0 ? s->dp_max : (s->to - s->from) / 25;
	c.progress = progress;
	c.pctx = ctx;
	c.torque = hb_torque_on(&s->torque);
	rc = hb_ws_init(&c.ws, &c.m, &c.torque, s->q, s->N, s->winding,
			s->oversample ? s->oversample : 4);
	if (rc == GB_OK) {
		c.ws.dg = malloc(2 * (size_t)c.ws.M * sizeof *c.ws.dg);
		c.A = hb_matrix_alloc(c.n, c.n);
		c.ipiv = malloc(c.n * sizeof *c.ipiv);
		c.b = hb_vector_alloc(c.n);
		c.dy = hb_vector_alloc(c.n);
		c.R = malloc(2 * (size_t)L * sizeof *c.R);
		c.coef = malloc(3 * (size_t)L * sizeof *c.coef);
		y0 = malloc(4 * c.n * sizeof *y0);
		p0 = malloc((size_t)s->max_points * sizeof *p0);
		p1 = malloc((size_t)s->max_points * sizeof *p1);
	}
	if (rc != GB_OK || !c.ws.dg || !c.A || !c.ipiv || !c.b || !c.dy || !c.R || !c.coef ||
	    !y0 || !p0 || !p1) {
		rc = gb_error_set(err, GB_ENOMEM, "harmonics", "out of memory for N = %d", s->N);
		goto out;
	}
	tp = y0 + c.n;
	tm = tp + c.n;
	ep = tm + c.n;
	memcpy(y0, s->start, 2 * (size_t)L * sizeof *y0);
	y0[c.n - 1] = s->model.gamma;
	memset(ep, 0, c.n * sizeof *ep);
	ep[c.n - 1] = 1;
	bad = hc_correct(&c, y0, ep, s->model.gamma) < 0 || hc_tangent(&c, y0, ep, tp) != 0;
	if (bad && c.stopped) {
		rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
		goto out;
	}
	if (bad) {
		rc = gb_error_set(err, GB_ENOCONV, "coefficients", "the IHB equations did not "
				  "converge at the start, gamma = %.17g", s->model.gamma);
		goto out;
	}
	ep[c.n - 1] = -1;
	bad = hc_tangent(&c, y0, ep, tm) != 0;
	if (bad && c.stopped) {
		rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
		goto out;
	}
	if (bad) {
		rc = gb_error_set(err, GB_ENOCONV, "", "no tangent at the start");
		goto out;
	}
	rc = hc_fill(&c, y0, &p0[0], err);
	if (c.stopped)
		rc = gb_error_set(err, GB_ECANCELED, "", "cancelled");
	if (rc != GB_OK)
		goto out;
	p0[0].tan[3] = tm[c.n - 1];
	p1[0] = p0[0];
	p1[0].tan[3] = tp[c.n - 1];
	if (rs != NULL) {
		/* Resumed: the start was made again (the same bits); the state from here. */
		if (!hc_snap_fits(s, &c, rs)) {
			rc = gb_error_set(err, GB_EINVAL, "resume", "the state to resume from does "
					  "not fit this continuation");
			goto out;
		}
		res->nbif = rs->res->nbif;
		memcpy(res->bif, rs->res->bif, (size_t)res->nbif * sizeof *res->bif);
		memcpy(bside, rs->bside, (size_t)res->nbif * sizeof *bside);
		res->dropped = rs->res->dropped;
		res->maps = rs->res->maps;
		res->stats = rs->res->stats;
		if (rs->side == 0) {
			memcpy(p0, rs->pts, (size_t)rs->np * sizeof *p0);
		} else {
			memcpy(p0, rs->p0, (size_t)rs->n0 * sizeof *p0);
			memcpy(p1, rs->pts, (size_t)rs->np * sizeof *p1);
			n0 = rs->n0;
			e0 = rs->e0;
		}
	}
	c.p0 = p0;
	rc = GB_OK;
	if (rs == NULL || rs->side == 0)
		rc = hc_side(&c, y0, tm, p0, &n0, &e0, 0, bside, progress, ctx, &done, rs);
	c.n0 = n0;
	c.e0 = e0;
	if (rc == GB_OK)
		rc = hc_side(&c, y0, tp, p1, &n1, &e1, 1, bside, progress, ctx, &done,
			     rs != NULL && rs->side == 1 ? rs : NULL);
	if (rc == GB_ECANCELED)
		gb_error_set(err, rc, "", "cancelled");
	else if (rc == GB_ENOMEM)
		gb_error_set(err, rc, "", "out of memory");
	if (hc_merge(res, p0, n0, e0, p1, n1, e1, bside) != GB_OK && rc == GB_OK)
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory");
	res->br[0].q = s->q;
	res->br[0].winding = s->winding;
out:
	res->wall_s = hb_now() - t_start;
	free(p1);
	free(p0);
	free(y0);
	free(c.coef);
	free(c.R);
	hb_vector_free(c.dy);
	hb_vector_free(c.b);
	free(c.ipiv);
	hb_matrix_free(c.A);
	hb_ws_clear(&c.ws);
	return rc;
}
