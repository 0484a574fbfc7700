/* floquet.c: the monodromy matrix along an orbit and its eigenvalues (GSL). */
#include "core/floquet.h"

#include <math.h>
#include <string.h>

#include <gsl/gsl_eigen.h>
#include <gsl/gsl_matrix.h>

#include "core/shooting.h"
#include "core/variational.h"

/* Sort multipliers by modulus, largest first. */
static void sort_mult(double m[3][2])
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

gb_status gb_floquet_run(const gb_model *m, const gb_torque *torque, const double x0[3],
			 double t0, double duration, const gb_stepper_type *method,
			 const gb_ode_opts *opts, gb_floquet_result *res, gb_error *err)
{
	gb_torque none;
	gb_variational var;
	gb_ode_system sys;
	gb_ode *ode;
	double y[12], t1 = t0 + duration, t_switch, a[9];
	gsl_eigen_nonsymm_workspace *w = NULL;
	gsl_vector_complex *ev = NULL;
	gb_status rc = GB_OK;
	int i;

	memset(res, 0, sizeof *res);
	memset(&none, 0, sizeof none);
	if (torque == NULL)
		torque = &none;
	if (!(duration > 0) || !isfinite(duration) || !isfinite(t0))
		return gb_error_set(err, GB_EINVAL, "", "the duration must be positive");
	var.model = m;
	var.torque = torque;
	var.piece = gb_torque_piece(torque, t0);
	var.with_gamma = 0;
	var.with_divergence = 0;
	gb_variational_init(&var, x0, y);
	sys = gb_variational_system(&var);
	ode = gb_ode_new(method, &sys, opts, err);
	if (ode == NULL)
		return err ? err->code : GB_ENOMEM;
	rc = gb_ode_reset(ode, t0, y);
	t_switch = gb_torque_switch_after(torque, var.piece);
	while (rc == GB_OK && gb_ode_t(ode) < t1)
		rc = gb_shooting_step(ode, torque, &var.piece, &t_switch, t1);
	if (rc != GB_OK) {
		gb_error_set(err, rc, "integrator", "integration failed at tau = %.17g: %s",
			     gb_ode_t(ode), gb_status_str(rc));
		goto out;
	}
	memcpy(y, gb_ode_x(ode), sizeof y);
	res->stats = *gb_ode_get_stats(ode);
	memcpy(res->x_end, y, 3 * sizeof(double));
	memcpy(res->monodromy, y + 3, 9 * sizeof(double));
	res->defect = fmax(fabs(y[0] - x0[0]), fmax(fabs(remainder(y[1] - x0[1], 2 * M_PI)),
						  fabs(y[2] - x0[2])));
	memcpy(a, y + 3, sizeof a);
	w = gsl_eigen_nonsymm_alloc(3);
	ev = gsl_vector_complex_alloc(3);
	if (w == NULL || ev == NULL) {
		rc = gb_error_set(err, GB_ENOMEM, "", "out of memory for the eigenvalues");
		goto out;
	}
	{
		gsl_matrix_view A = gsl_matrix_view_array(a, 3, 3);

		if (gsl_eigen_nonsymm(&A.matrix, ev, w) != 0) {
			rc = gb_error_set(err, GB_ENOCONV, "", "the eigenvalue solver failed");
			goto out;
		}
	}
	for (i = 0; i < 3; i++) {
		gsl_complex z = gsl_vector_complex_get(ev, (size_t)i);

		res->mult[i][0] = GSL_REAL(z);
		res->mult[i][1] = GSL_IMAG(z);
	}
	sort_mult(res->mult);
out:
	gsl_vector_complex_free(ev);
	gsl_eigen_nonsymm_free(w);
	gb_ode_free(ode);
	return rc;
}
