/* variational.c: state, fundamental matrix and gamma sensitivity on one set of steps. */
#include "core/variational.h"

#include <string.h>

static double torque_of(const gb_variational *v, double t)
{
	return v->torque != NULL ? gb_torque_value(v->torque, v->piece, t) : 0.0;
}

static int var_rhs(double t, const double *y, double *dy, void *params)
{
	gb_variational *v = params;
	double J[9], dg[3], m = torque_of(v, t), sf = gb_forcing_sin(&v->forcing, t);
	int i, j, k;

	gb_model_rhs_jac_g(v->model, 1.0 + v->model->gamma * sf, sf, y, m, dy, J,
			   v->with_gamma ? dg : NULL);
	for (i = 0; i < 3; i++)
		for (j = 0; j < 3; j++) {
			double a = 0;

			for (k = 0; k < 3; k++)
				a += J[3 * i + k] * y[3 + 3 * k + j];
			dy[3 + 3 * i + j] = a;
		}
	if (v->with_gamma)
		for (i = 0; i < 3; i++)
			dy[12 + i] = J[3 * i] * y[12] + J[3 * i + 1] * y[13] + J[3 * i + 2] * y[14] +
				     dg[i];
	if (v->with_divergence)
		dy[v->with_gamma ? 15 : 12] = J[0] + J[4] + J[8];
	return 0;
}

size_t gb_variational_dim(const gb_variational *v)
{
	return (size_t)(12 + (v->with_gamma ? 3 : 0) + (v->with_divergence ? 1 : 0));
}

gb_ode_system gb_variational_system(gb_variational *v)
{
	gb_ode_system s = { var_rhs, gb_variational_dim(v), v, NULL, NULL };

	gb_forcing_init(&v->forcing, v->model->eta);
	return s;
}

void gb_variational_init(const gb_variational *v, const double x0[3], double *y)
{
	memset(y, 0, gb_variational_dim(v) * sizeof *y);
	memcpy(y, x0, 3 * sizeof *y);
	y[3] = y[7] = y[11] = 1;
}
