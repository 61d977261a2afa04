/* Compiled twin of auv_gym.plant's Python hydrodynamics and stepping loop.
 *
 * Every expression below is the Python reference's (auv_gym/plant.py: _apply_hydrodynamics,
 * _apply_hydrodynamics_4dof, _thrust, auv_gym/thrusters.py: prioritise, and Plant.step's
 * per-physics-step cable drag and attitude-hold integrator), written in the same order so that
 * the two agree to rounding (tests/test_native_plant.py: <= 1e-9 per step, measured ~1e-15).
 * Build flags keep IEEE semantics: no -ffast-math, -ffp-contract=off (no fused multiply-add).
 *
 * The parameters, held inputs and outputs live in one array of doubles owned by the Python
 * plant; its layout (P_* offsets) is generated from auv_gym.native_plant.LAYOUT and prepended
 * to this file at build time. MuJoCo's passive callback is process-global and takes only
 * (model, data): auv_step/auv_forward install it for the duration of their own MuJoCo calls
 * and hand it this plant's array through a thread-local pointer, then restore what was there.
 */
#include <math.h>
#include <string.h>
#include <mujoco/mujoco.h>

static _Thread_local double* g_par = 0;

static double largest_scale(const double* base, const double* step, double lo, double hi) {
  double s = 1.0;
  for (int i = 0; i < 8; i++) {
    double b = base[i], d = step[i];
    if (d > 0.0 && b + d > hi) {
      double c = (hi - b) / d;
      if (c < s) s = c;
    } else if (d < 0.0 && b + d < lo) {
      double c = (lo - b) / d;
      if (c < s) s = c;
    }
  }
  return s > 0.0 ? s : 0.0;
}

/* Body wrench tau (6) of the saturated thrusters (Plant._thrust). */
static void thrust(double* P, double r20, double r21, double r22, double p, double q,
                   double* tau) {
  const double* cmd = P + P_COMMAND;
  const double* fc = P + P_F_COMMAND;
  const double* roll = P + P_PINV_ROLL;
  const double* pitch = P + P_PINV_PITCH;
  double k_att = 0.0, m_att = 0.0, f[8];
  if (P[P_HAS_GAINS] != 0.0) {
    const double* g = P + P_GAINS;
    double phi = atan2(r21, r22);
    double c = r20 < -1.0 ? -1.0 : (r20 > 1.0 ? 1.0 : r20);
    double theta = -asin(c);
    k_att = -g[0] * phi - g[1] * p + P[P_ATT_INT];
    m_att = -g[2] * theta - g[3] * q + P[P_ATT_INT + 1];
  }
  double fmin = P[P_F_MIN], fmax = P[P_F_MAX];
  double hi = -INFINITY, lo = INFINITY;
  for (int i = 0; i < 8; i++) {
    f[i] = fc[i] + k_att * roll[i] + m_att * pitch[i];
    if (f[i] > hi) hi = f[i];
    if (f[i] < lo) lo = f[i];
  }
  if (hi <= fmax && lo >= fmin) {
    tau[0] = cmd[0];
    tau[1] = cmd[1];
    tau[2] = cmd[2];
    tau[3] = cmd[3] + k_att;
    tau[4] = cmd[4] + m_att;
    tau[5] = cmd[5];
  } else {
    double att[8], zeros[8] = {0}, base[8];
    for (int i = 0; i < 8; i++) att[i] = k_att * roll[i] + m_att * pitch[i];
    double s_first = largest_scale(zeros, att, fmin, fmax);
    for (int i = 0; i < 8; i++) base[i] = s_first * att[i];
    double s_rest = largest_scale(base, fc, fmin, fmax);
    for (int i = 0; i < 8; i++) f[i] = base[i] + s_rest * fc[i];
    const double* B = P + P_ALLOCATION;
    for (int r = 0; r < 6; r++) {
      double acc = 0.0;
      for (int i = 0; i < 8; i++) acc = acc + B[8 * r + i] * f[i];
      tau[r] = acc;
    }
    P[P_SATURATED] += 1.0;
  }
  for (int i = 0; i < 8; i++) P[P_THRUST + i] = f[i];
  for (int i = 0; i < 6; i++) P[P_THRUST_WRENCH + i] = tau[i];
}

/* 6-DOF, free joint (Plant._apply_hydrodynamics). */
static void hydro6(const mjModel* m, mjData* d, double* P) {
  int j = (int)P[P_DOF_ADR], body = (int)P[P_BODY];
  const mjtNum* R = d->xmat + 9 * body;
  double r00 = R[0], r01 = R[1], r02 = R[2], r10 = R[3], r11 = R[4], r12 = R[5];
  double r20 = R[6], r21 = R[7], r22 = R[8];
  const mjtNum* qv = d->qvel + j;
  double vx = qv[0], vy = qv[1], vz = qv[2], p = qv[3], q = qv[4], r = qv[5];
  mjtNum* passive = d->qfrc_passive + j;
  const mjtNum* applied = d->qfrc_applied + j;
  double gen[6];
  for (int i = 0; i < 6; i++) gen[i] = passive[i] + applied[i];
  gen[2] += P[P_WEIGHT];
  const double* in = P + P_INERTIA;
  double ix = in[0], iy = in[1], iz = in[2];
  gen[3] -= (iz - iy) * q * r;
  gen[4] -= (ix - iz) * r * p;
  gen[5] -= (iy - ix) * p * q;
  double u = r00 * vx + r10 * vy + r20 * vz;
  double v = r01 * vx + r11 * vy + r21 * vz;
  double w = r02 * vx + r12 * vy + r22 * vz;
  const double* cur = P + P_CURRENT;
  double cx = cur[0], cy = cur[1], cz = cur[2];
  double uc = r00 * cx + r10 * cy + r20 * cz;
  double vc = r01 * cx + r11 * cy + r21 * cz;
  double wc = r02 * cx + r12 * cy + r22 * cz;
  double ur = u - uc, vr = v - vc, wr = w - wc;
  double nu_r[6] = {ur, vr, wr, p, q, r};

  const double* dl = P + P_D_LIN;
  const double* dq = P + P_D_QUAD;
  const double* dist = P + P_WRENCH;
  double th[6] = {0.0, 0.0, 0.0, 0.0, 0.0, 0.0}, ext[6];
  if (P[P_THRUSTERS] != 0.0) thrust(P, r20, r21, r22, p, q, th);
  for (int i = 0; i < 6; i++)
    ext[i] = th[i] + dist[i] + (dl[i] + dq[i] * fabs(nu_r[i])) * nu_r[i];
  double buoy = P[P_BUOYANCY], zb = P[P_Z_B];
  double fbx = -buoy * r20, fby = -buoy * r21, fbz = -buoy * r22;
  ext[0] += fbx;
  ext[1] += fby;
  ext[2] += fbz;
  ext[3] -= zb * fby;
  ext[4] += zb * fbx;

  double mass = P[P_MASS];
  double G[6] = {
      ext[0] + r00 * gen[0] + r10 * gen[1] + r20 * gen[2] - mass * (q * w - r * v),
      ext[1] + r01 * gen[0] + r11 * gen[1] + r21 * gen[2] - mass * (r * u - p * w),
      ext[2] + r02 * gen[0] + r12 * gen[1] + r22 * gen[2] - mass * (p * v - q * u),
      ext[3] + gen[3],
      ext[4] + gen[4],
      ext[5] + gen[5],
  };
  const double* ma = P + P_M_A;
  double a0 = ma[0] * ur, a1 = ma[1] * vr, a2 = ma[2] * wr;
  double a3 = ma[3] * p, a4 = ma[4] * q, a5 = ma[5] * r;
  double h[6] = {
      q * a2 - r * a1 + ma[0] * (q * wc - r * vc),
      r * a0 - p * a2 + ma[1] * (r * uc - p * wc),
      p * a1 - q * a0 + ma[2] * (p * vc - q * uc),
      vr * a2 - wr * a1 + q * a5 - r * a4,
      wr * a0 - ur * a2 + r * a3 - p * a5,
      ur * a1 - vr * a0 + p * a4 - q * a3,
  };
  const double* k = P + P_K;
  double t[6];
  for (int i = 0; i < 6; i++) t[i] = ext[i] - h[i] - k[i] * (G[i] - h[i]);
  passive[0] = passive[0] + (r00 * t[0] + r01 * t[1] + r02 * t[2]);
  passive[1] = passive[1] + (r10 * t[0] + r11 * t[1] + r12 * t[2]);
  passive[2] = passive[2] + (r20 * t[0] + r21 * t[1] + r22 * t[2]);
  passive[3] = passive[3] + t[3];
  passive[4] = passive[4] + t[4];
  passive[5] = passive[5] + t[5];
}

/* 4-DOF, roll and pitch locked (Plant._apply_hydrodynamics_4dof). */
static void hydro4(const mjModel* m, mjData* d, double* P) {
  int j = (int)P[P_DOF_ADR], body = (int)P[P_BODY];
  const mjtNum* R = d->xmat + 9 * body;
  double c = R[0], s = R[3];
  const mjtNum* qv = d->qvel + j;
  double xd = qv[0], yd = qv[1], zd = qv[2], r = qv[3];
  mjtNum* passive = d->qfrc_passive + j;
  const mjtNum* applied = d->qfrc_applied + j;
  const mjtNum* bias = d->qfrc_bias + j;
  double gen[4];
  for (int i = 0; i < 4; i++) gen[i] = passive[i] + applied[i] - bias[i];
  double u = c * xd + s * yd, v = c * yd - s * xd, w = zd;
  const double* cur = P + P_CURRENT;
  double uc = c * cur[0] + s * cur[1], vc = c * cur[1] - s * cur[0], wc = cur[2];
  double ur = u - uc, vr = v - vc, wr = w - wc;
  const double* dl = P + P_D_LIN;
  const double* dq = P + P_D_QUAD;
  const double* tq = P + P_WRENCH;
  double e0 = tq[0] + (dl[0] + dq[0] * fabs(ur)) * ur;
  double e1 = tq[1] + (dl[1] + dq[1] * fabs(vr)) * vr;
  double e2 = tq[2] + (dl[2] + dq[2] * fabs(wr)) * wr - P[P_BUOYANCY];
  double e5 = tq[5] + (dl[5] + dq[5] * fabs(r)) * r;
  double mass = P[P_MASS];
  double G0 = c * gen[0] + s * gen[1] + e0 + mass * r * v;
  double G1 = c * gen[1] - s * gen[0] + e1 - mass * r * u;
  double G2 = gen[2] + e2;
  double G5 = gen[3] + e5;
  const double* ma = P + P_M_A;
  const double* k = P + P_K;
  double a0 = ma[0] * ur, a1 = ma[1] * vr;
  double h0 = -r * a1 - ma[0] * r * vc;
  double h1 = r * a0 + ma[1] * r * uc;
  double h5 = ur * a1 - vr * a0;
  double t0 = e0 - h0 - k[0] * (G0 - h0);
  double t1 = e1 - h1 - k[1] * (G1 - h1);
  double t2 = e2 - k[2] * G2;
  double t5 = e5 - h5 - k[5] * (G5 - h5);
  passive[0] = passive[0] + (c * t0 - s * t1);
  passive[1] = passive[1] + (s * t0 + c * t1);
  passive[2] = passive[2] + t2;
  passive[3] = passive[3] + t5;
}

static void passive_callback(const mjModel* m, mjData* d) {
  double* P = g_par;
  if (P == 0) return;
  if (P[P_DOFS] == 4.0)
    hydro4(m, d, P);
  else
    hydro6(m, d, P);
}

/* Quadratic drag on the cable's vertices, held in qfrc_applied (Plant._cable_drag). */
static void cable_drag(const mjModel* m, mjData* d, double* P) {
  int n = (int)P[P_N_VERTICES], dof0 = (int)P[P_VERTEX_DOF0];
  const double* body = P + P_VERTEX_BODIES;
  const double* cur = P + P_CURRENT;
  double k_n = P[P_DRAG], k_t = P[P_DRAG + 1];
  for (int i = 0; i < n; i++) {
    const double* prev = i == 0 ? P + P_ANCHOR : d->xpos + 3 * (int)body[i - 1];
    const double* next =
        i == n - 1 ? d->site_xpos + 3 * (int)P[P_ATTACH_SITE] : d->xpos + 3 * (int)body[i + 1];
    double t[3] = {next[0] - prev[0], next[1] - prev[1], next[2] - prev[2]};
    double norm = sqrt(t[0] * t[0] + t[1] * t[1] + t[2] * t[2]);
    t[0] /= norm;
    t[1] /= norm;
    t[2] /= norm;
    const mjtNum* qv = d->qvel + dof0 + 3 * i;
    double vel[3] = {qv[0] - cur[0], qv[1] - cur[1], qv[2] - cur[2]};
    double along = vel[0] * t[0] + vel[1] * t[1] + vel[2] * t[2];
    double vn[3] = {vel[0] - along * t[0], vel[1] - along * t[1], vel[2] - along * t[2]};
    double speed_n = sqrt(vn[0] * vn[0] + vn[1] * vn[1] + vn[2] * vn[2]);
    double a = k_n * speed_n, b = k_t * fabs(along) * along;
    mjtNum* out = d->qfrc_applied + dof0 + 3 * i;
    for (int c = 0; c < 3; c++) out[c] = -a * vn[c] - b * t[c];
  }
}

/* Explicit Euler step of the attitude hold's integrator (Plant._advance_integral). */
static void advance_integral(const mjModel* m, mjData* d, double* P) {
  int a = (int)P[P_QPOS_ADR], j = (int)P[P_DOF_ADR];
  const mjtNum* quat = d->qpos + a + 3;
  double qw = quat[0], qx = quat[1], qy = quat[2], qz = quat[3];
  double p = d->qvel[j + 3], q = d->qvel[j + 4];
  double phi = atan2(2.0 * (qy * qz + qw * qx), 1.0 - 2.0 * (qx * qx + qy * qy));
  double sn = 2.0 * (qx * qz - qw * qy);
  double theta = -asin(sn < -1.0 ? -1.0 : (sn > 1.0 ? 1.0 : sn));
  double h = m->opt.timestep;
  const double* I = P + P_INTEGRATOR;  /* ki_roll, ki_pitch, angle_p, i_max_roll, i_max_pitch */
  double i_roll = P[P_ATT_INT] + h * I[0] * (-I[2] * phi - p);
  double i_pitch = P[P_ATT_INT + 1] + h * I[1] * (-I[2] * theta - q);
  P[P_ATT_INT] = i_roll > I[3] ? I[3] : (i_roll < -I[3] ? -I[3] : i_roll);
  P[P_ATT_INT + 1] = i_pitch > I[4] ? I[4] : (i_pitch < -I[4] ? -I[4] : i_pitch);
}

/* Speed through the water and body-rate norm after a step (Plant.divergence's inputs). */
static void motion(mjData* d, double* P) {
  const mjtNum* qv = d->qvel + (int)P[P_DOF_ADR];
  const double* c = P + P_CURRENT;
  double vx = qv[0] - c[0], vy = qv[1] - c[1], vz = qv[2] - c[2];
  /* Python's ** is libm's pow; sum() starts from 0 and adds left to right */
  P[P_SPEED] = sqrt(pow(vx, 2.0) + pow(vy, 2.0) + pow(vz, 2.0));
  double rates = 0.0;
  if (P[P_DOFS] == 6.0) {
    for (int i = 3; i < 6; i++) rates += qv[i] * qv[i];
  } else {
    rates += qv[3] * qv[3];
  }
  P[P_SPEED + 1] = sqrt(rates);
}

/* Plant.kinematics: x8, eta, nu into R[0:20], the world velocity into R[20:23] (eta, nu and
 * it contiguous: the sensor suite's inputs), nu_dot into R[23:29];
 * P_PSI is the last reported heading, updated as the Python method updates self._psi. */
static void kinematics(const mjModel* m, mjData* d, double* P, double* R) {
  int body = (int)P[P_BODY], j = (int)P[P_DOF_ADR];
  const mjtNum* X = d->xmat + 9 * body;
  double r00 = X[0], r01 = X[1], r02 = X[2], r10 = X[3], r11 = X[4], r12 = X[5];
  double r20 = X[6], r21 = X[7], r22 = X[8];
  const mjtNum* pos = d->xpos + 3 * body;
  const mjtNum* qv = d->qvel + j;
  const mjtNum* qa = d->qacc + j;
  double p, q, r, pd, qd, rd, phi, theta, psi;
  if (P[P_DOFS] == 6.0) {
    p = qv[3], q = qv[4], r = qv[5];
    pd = qa[3], qd = qa[4], rd = qa[5];
    phi = atan2(r21, r22);
    double s = r20 < 1.0 ? r20 : 1.0; /* Python's min(1.0, r20), then max(-1.0, .) */
    s = s > -1.0 ? s : -1.0;
    theta = -asin(s);
    psi = atan2(r10, r00);
    /* nearest branch to the last reported heading; nearbyint rounds half to even, as round */
    psi += 2.0 * M_PI * nearbyint((P[P_PSI] - psi) / (2.0 * M_PI));
    P[P_PSI] = psi;
  } else {
    p = q = pd = qd = 0.0;
    r = qv[3], rd = qa[3];
    phi = theta = 0.0;
    psi = d->qpos[(int)P[P_QPOS_ADR] + 3];
  }
  double u = r00 * qv[0] + r10 * qv[1] + r20 * qv[2];
  double v = r01 * qv[0] + r11 * qv[1] + r21 * qv[2];
  double w = r02 * qv[0] + r12 * qv[1] + r22 * qv[2];
  double ud = r00 * qa[0] + r10 * qa[1] + r20 * qa[2] - (q * w - r * v);
  double vd = r01 * qa[0] + r11 * qa[1] + r21 * qa[2] - (r * u - p * w);
  double wd = r02 * qa[0] + r12 * qa[1] + r22 * qa[2] - (p * v - q * u);
  double out[29] = {pos[0], pos[1], pos[2], u,     v,     w,     psi, r,  pos[0], pos[1],
                    pos[2], phi,    theta,  psi,   u,     v,     w,   p,  q,      r,
                    qv[0],  qv[1],  qv[2],  ud,    vd,    wd,    pd,  qd, rd};
  for (int i = 0; i < 29; i++) R[i] = out[i];
}

/* Plant.tether_load: the body wrench of the tether's pull about the CG into R[0:6], the
 * tension into R[6], the wrench's 4-DOF part into R[7:11]; and Plant.tether_shape's points (anchor, vertices, attachment) into S. */
static void tether(const mjModel* m, mjData* d, double* P, double* R, double* S) {
  int body = (int)P[P_BODY], attach = (int)P[P_ATTACH_SITE];
  const mjtNum* s = d->site_xpos + 3 * attach;
  double fx = 0.0, fy = 0.0, fz = 0.0;
  for (int i = 0; i < (int)P[P_N_PULLS]; i++) {
    int tendon = (int)P[P_PULLS + 2 * i], far = (int)P[P_PULLS + 2 * i + 1];
    double stretch = d->ten_length[tendon] - m->tendon_lengthspring[2 * tendon + 1];
    const mjtNum* f = d->site_xpos + 3 * far;
    double vx = f[0] - s[0], vy = f[1] - s[1], vz = f[2] - s[2];
    double dist = sqrt(vx * vx + vy * vy + vz * vz);
    if (stretch > 0.0 && dist > 0.0) {
      double k = m->tendon_stiffness[tendon] * stretch;
      fx += k * vx / dist;
      fy += k * vy / dist;
      fz += k * vz / dist;
    }
  }
  const mjtNum* X = d->xmat + 9 * body;
  const mjtNum* c = d->xpos + 3 * body;
  double ax = s[0] - c[0], ay = s[1] - c[1], az = s[2] - c[2];
  double f0 = X[0] * fx + X[3] * fy + X[6] * fz;
  double f1 = X[1] * fx + X[4] * fy + X[7] * fz;
  double f2 = X[2] * fx + X[5] * fy + X[8] * fz;
  double a0 = X[0] * ax + X[3] * ay + X[6] * az;
  double a1 = X[1] * ax + X[4] * ay + X[7] * az;
  double a2 = X[2] * ax + X[5] * ay + X[8] * az;
  double mz = a0 * f1 - a1 * f0;
  double out[11] = {f0, f1, f2, a1 * f2 - a2 * f1, a2 * f0 - a0 * f2, mz,
                    sqrt(fx * fx + fy * fy + fz * fz), f0, f1, f2, mz};
  for (int i = 0; i < 11; i++) R[i] = out[i];
  int n = (int)P[P_N_VERTICES];
  for (int c3 = 0; c3 < 3; c3++) {
    S[c3] = P[P_ANCHOR + c3];
    S[3 * (n + 1) + c3] = s[c3];
  }
  for (int i = 0; i < n; i++)
    for (int c3 = 0; c3 < 3; c3++) S[3 * (i + 1) + c3] = d->xpos[3 * (int)P[P_VERTEX_BODIES + i] + c3];
}

/* Plant.report: kinematics and, with a tether, its load and shape, at the current data. */
static void report(const mjModel* m, mjData* d, double* P) {
  kinematics(m, d, P, P + P_REPORT);
  if (P[P_N_PULLS] > 0.0)
    tether(m, d, P, P + P_REPORT + 29, P + P_VERTEX_BODIES + (int)P[P_N_VERTICES]);
}

/* Keep the qpos of the mj_forward that just ran (see first_step). */
static void keep_qpos(const mjModel* m, mjData* d, double* P) {
  memcpy(P + (int)P[P_QPOS_AT], d->qpos, sizeof(mjtNum) * m->nq);
  P[P_FRESH] = 1.0;
}

/* mj_step for the first physics step of a control step. Its mj_forward runs at the state
 * that the previous call's mj_forward left, with new inputs: every position-dependent
 * quantity (kinematics, inertia, collisions, constraints) would come out the same floats, so
 * with RK4, and the qpos unchanged since (MuJoCo's checks may reset it), it starts from the
 * velocity stage. The rest is mj_step's sequence: checks, forward, check, RK4. */
static void first_step(const mjModel* m, mjData* d, double* P) {
  if (m->opt.integrator != mjINT_RK4 || P[P_FRESH] == 0.0) {
    mj_step(m, d);
    return;
  }
  mj_checkPos(m, d);
  mj_checkVel(m, d);
  int same = memcmp(P + (int)P[P_QPOS_AT], d->qpos, sizeof(mjtNum) * m->nq) == 0;
  mj_forwardSkip(m, d, same ? mjSTAGE_POS : mjSTAGE_NONE, 0);
  mj_checkAcc(m, d);
  mj_RungeKutta(m, d, 4);
}

/* n physics steps holding the inputs in P, then mj_forward (Plant.step's loop), then the
 * report. */
void auv_step(const mjModel* m, mjData* d, double* P, int n) {
  P[P_SATURATED] = 0.0; /* saturated stages during this step */
  /* the instability warnings count anew (mj_resetData zeroes them too) */
  for (int i = 0; i < 3; i++) d->warning[(int)P[P_WARNINGS + i]].number = 0;
  mjfGeneric previous = mjcb_passive;
  double* outer = g_par;
  g_par = P;
  mjcb_passive = passive_callback;
  int cable = P[P_CABLE] != 0.0, integral = P[P_INTEGRAL] != 0.0;
  int every = (int)P[P_DRAG_EVERY];
  /* MuJoCo's sensors only report (nothing integrates them): evaluated once, in the final
   * mj_forward, for the state the step leaves, instead of at every mj_step too */
  mjModel* mutable_m = (mjModel*)m;
  int flags = m->opt.disableflags;
  mutable_m->opt.disableflags = flags | mjDSBL_SENSOR;
  for (int k = 0; k < n; k++) {
    if (cable && k % every == 0) cable_drag(m, d, P);
    if (k == 0)
      first_step(m, d, P);
    else
      mj_step(m, d);
    if (integral) advance_integral(m, d, P);
  }
  mutable_m->opt.disableflags = flags;
  mj_forward(m, d);
  keep_qpos(m, d, P);
  double counted = 0.0;
  for (int i = 0; i < 3; i++) {
    P[P_UNSTABLE + i] = d->warning[(int)P[P_WARNINGS + i]].number;
    counted += P[P_UNSTABLE + i];
  }
  motion(d, P);
  /* Plant.step reads the details only when there is trouble; NaN fails every comparison */
  double speed = P[P_SPEED], rate = P[P_SPEED + 1];
  P[P_TROUBLE] = counted > 0.0 || !(speed <= P[P_LIMITS]) || !(rate <= P[P_LIMITS + 1]);
  report(m, d, P);
  mjcb_passive = previous;
  g_par = outer;
}

/* mj_forward with this plant's hydrodynamics (Plant.forward), then the report. */
void auv_forward(const mjModel* m, mjData* d, double* P) {
  mjfGeneric previous = mjcb_passive;
  double* outer = g_par;
  g_par = P;
  mjcb_passive = passive_callback;
  mj_forward(m, d);
  keep_qpos(m, d, P);
  report(m, d, P);
  mjcb_passive = previous;
  g_par = outer;
}
