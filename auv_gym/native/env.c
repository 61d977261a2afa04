/* Compiled twin of the env's per-step arithmetic: the references, the observation, the
 * reward and info's disturbance (auv_gym/env.py: BlueROV2Env._references, _observation,
 * _reward, _info).
 *
 * Every expression is the Python reference's, in the same order, so that the two agree to the
 * bit (tests/test_native_env.py). Python's float `%` is floored (the result takes the
 * divisor's sign), C's fmod truncated: py_mod below is CPython's float remainder; Python's `**`
 * on floats is libm's pow, and math.cos / math.sin are libm's. Build flags keep IEEE
 * semantics: no -ffast-math, -ffp-contract=off.
 *
 * The array's layout (E_* offsets) is generated from auv_gym.native_env.LAYOUT and prepended,
 * after CasADi's C of the 4-DOF model (auv_rhs), to this file at build time; its tail,
 * sized by the number of preview times P, holds the reference rows' offsets (1 + P), the
 * reference rows ((1 + P) x 8) and the observation (8 + 4 P).
 */
#include <math.h>

/* CPython's float_rem: x - y floor(x / y), with the divisor's sign */
static double py_mod(double x, double y) {
  double mod = fmod(x, y);
  if (mod != 0.0) {
    if ((y < 0.0) != (mod < 0.0)) mod += y;
  } else {
    mod = copysign(0.0, y);
  }
  return mod;
}

/* wrap to [-pi, pi) as (a + pi) % (2 pi) - pi */
static double wrap(double a) { return py_mod(a + M_PI, 2.0 * M_PI) - M_PI; }

/* info's lumped disturbance (BlueROV2Env._info): whatever makes the 4-DOF model with the
 * plant's own parameters reproduce the true acceleration, Delta = M (nu_dot - f(x, u, 0))
 * on the axes [x, y, z, psi], and Delta / M. auv_rhs is CasADi's C of dynamics.rhs (the
 * generated code uses no work vectors: auv_rhs_work reports zero sizes). */
static void disturbance(double* E, const double* x8, const double* nu_dot) {
  static const double zero[4] = {0.0, 0.0, 0.0, 0.0};
  double xdot[8];
  const casadi_real* arg[4] = {x8, E + E_APPLIED, zero, E + E_PARAMS};
  casadi_real* res[1] = {xdot};
  casadi_int iw[1];
  casadi_real w[1];
  auv_rhs(arg, res, iw, w, 0);
  const double* m = E + E_MASS4;
  const double a[4] = {nu_dot[0], nu_dot[1], nu_dot[2], nu_dot[5]};
  const int row[4] = {3, 4, 5, 7};
  for (int i = 0; i < 4; i++) {
    E[E_DELTA + i] = m[i] * (a[i] - xdot[row[i]]);
    E[E_DELTA_ACCEL + i] = E[E_DELTA + i] / m[i];
  }
}

/* References, observation, reward and info's disturbance of one step. `table` is the
 * reference table (rows of 8, C order) or NULL when the rows were written into the array
 * already; `meas` the delayed measurement (12), `x8` the true state (8) and `nu_dot` the true
 * body acceleration (6): the array's own fields, or where the sensor suite and the plant keep
 * them. */
void auv_observe(double* E, const double* table, const double* meas, const double* x8,
                 const double* nu_dot) {
  const double* applied = E + E_APPLIED;
  disturbance(E, x8, nu_dot);
  int np1 = (int)E[E_N_PREVIEW] + 1;
  double* index = E + E_TAIL;
  double* refs = index + np1;
  double* obs = refs + 8 * np1;
  if (table != 0) {
    int k = (int)E[E_STEP];
    for (int i = 0; i < np1; i++)
      for (int c = 0; c < 8; c++) refs[8 * i + c] = table[8 * (k + (int)index[i]) + c];
  }
  /* observation: the measurement with its heading wrapped, then per preview time the
   * reference minus the position in the measured heading's frame and the heading error */
  double x0 = meas[0], x1 = meas[1], x2 = meas[2], psi = meas[6];
  double c = cos(psi), s = sin(psi);
  for (int i = 0; i < 8; i++) obs[i] = meas[i];
  obs[6] = wrap(psi);
  for (int i = 1; i < np1; i++) {
    const double* r = refs + 8 * i;
    double dx = r[0] - x0, dy = r[1] - x1;
    double* o = obs + 8 + 4 * (i - 1);
    o[0] = c * dx + s * dy;
    o[1] = c * dy - s * dx;
    o[2] = r[2] - x2;
    o[3] = wrap(r[6] - psi);
  }
  /* reward: the true position and heading errors to the reference at t, and the effort */
  const double* ref = refs;
  const double* w = E + E_WEIGHTS;
  const double* high = E + E_HIGH;
  double e_pos =
      sqrt(pow(ref[0] - x8[0], 2.0) + pow(ref[1] - x8[1], 2.0) + pow(ref[2] - x8[2], 2.0));
  double e_psi = wrap(ref[6] - x8[6]);
  double effort = 0.0;
  for (int i = 0; i < 4; i++) effort += pow(applied[i] / high[i], 2.0);
  double* out = E + E_TERMS;
  out[0] = -w[0] * pow(e_pos, 2.0);
  out[1] = -w[1] * pow(e_psi, 2.0);
  out[2] = -w[2] * effort;
  E[E_REWARD] = out[0] + out[1] + out[2];
  E[E_E_POS] = e_pos;
}
