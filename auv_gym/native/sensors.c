/* The physical sensor suite's arithmetic (auv_gym.sensors.SensorSuite._physical), in C.
 *
 * One float64 array per suite holds the constants, the state carried between measurements,
 * the inputs of one measurement (truth and the normal draws, made in Python from the env's
 * numpy Generator in the reference's order) and the outputs. Its layout is
 * auv_gym.native_sensors.LAYOUT; the S_* offsets are generated from it and prepended.
 * Every expression is the Python reference's, term for term and in its order; built without
 * floating-point contraction, the two agree to the bit (tested per measurement).
 * Frames: world NED, body FRD at the CG. Units SI.
 */
#include <math.h>

/* ZYX Euler angles -> body-to-NED rotation, row-major (auv_gym.hydrodynamics order). */
static void rotation(double phi, double theta, double psi, double* r) {
    double cf = cos(phi), sf = sin(phi), ct = cos(theta), st = sin(theta);
    double cp = cos(psi), sp = sin(psi);
    r[0] = cp * ct;
    r[1] = cp * st * sf - sp * cf;
    r[2] = cp * st * cf + sp * sf;
    r[3] = sp * ct;
    r[4] = sp * st * sf + cp * cf;
    r[5] = sp * st * cf - cp * sf;
    r[6] = -st;
    r[7] = ct * sf;
    r[8] = ct * cf;
}

void auv_sensors(double* S) {
    const double* eta = S + S_ETA;
    const double* nu = S + S_NU;
    const double* vw = S + S_V_WORLD;
    const double dt = S[S_DT];
    const double g = S[S_G];
    double* ab = S + S_ACCEL_BIAS;
    double* gb = S + S_GYRO_BIAS;
    double* vprev = S + S_V_PREV;
    double* dvl = S + S_DVL;
    double* pos = S + S_POSITION;
    double* f = S + S_F;
    double* gyro = S + S_GYRO;
    double* out = S + S_OUT;
    double r[9], rh[9];
    rotation(eta[3], eta[4], eta[5], r);
    /* IMU: average specific force over the period, body frame at its end */
    if (dt > 0) {
        const double* n = S + S_N_IMU; /* accel bias, gyro bias, accel noise, gyro noise */
        double sq = sqrt(dt), w[3];
        for (int i = 0; i < 3; i++) {
            w[i] = (vw[i] - vprev[i]) / dt - (i == 2 ? g : 0.0);
            ab[i] += S[S_ACCEL_BIAS_WALK] * sq * n[i];
        }
        for (int i = 0; i < 3; i++) gb[i] += S[S_GYRO_BIAS_WALK] * sq * n[3 + i];
        for (int j = 0; j < 3; j++) {
            f[j] = r[j] * w[0] + r[3 + j] * w[1] + r[6 + j] * w[2] + ab[j]
                   + S[S_ACCEL_NOISE_DENSITY] / sq * n[6 + j];
            gyro[j] = nu[3 + j] + gb[j] + S[S_GYRO_NOISE_DENSITY] / sq * n[9 + j];
        }
    } else {
        for (int j = 0; j < 3; j++) {
            f[j] = -r[6 + j] * g;
            gyro[j] = nu[3 + j];
        }
    }
    for (int i = 0; i < 3; i++) vprev[i] = vw[i];
    /* DVL: a new ensemble when one fell due in the period (drawn in Python) */
    if (S[S_DVL_UPDATE] != 0.0)
        for (int i = 0; i < 3; i++) dvl[i] = nu[i] + S[S_DVL_STD] * S[S_N_DVL + i];
    double depth = eta[2] + S[S_DEPTH_STD] * S[S_N_DEPTH];
    double heading = eta[5] + S[S_HEADING_STD] * S[S_N_HEADING];
    /* position: dead reckoning through the AHRS attitude, or the external fix */
    rotation(eta[3], eta[4], heading, rh);
    if (S[S_DEAD_RECKONING] != 0.0) {
        pos[0] += dt * (rh[0] * dvl[0] + rh[1] * dvl[1] + rh[2] * dvl[2]);
        pos[1] += dt * (rh[3] * dvl[0] + rh[4] * dvl[1] + rh[5] * dvl[2]);
    } else {
        pos[0] = S[S_FIX];
        pos[1] = S[S_FIX + 1];
    }
    pos[2] = depth;
    /* body acceleration from the specific force: f + R^T g - omega x v */
    double cr[3] = {gyro[1] * dvl[2] - gyro[2] * dvl[1], gyro[2] * dvl[0] - gyro[0] * dvl[2],
                    gyro[0] * dvl[1] - gyro[1] * dvl[0]};
    double r_dot = (S[S_HAS_R_PREV] == 0.0 || dt == 0) ? 0.0 : (gyro[2] - S[S_R_PREV]) / dt;
    S[S_R_PREV] = gyro[2];
    S[S_HAS_R_PREV] = 1.0;
    for (int i = 0; i < 3; i++) {
        out[i] = pos[i];
        out[3 + i] = dvl[i];
        out[8 + i] = dt > 0 ? f[i] + rh[6 + i] * g - cr[i] : 0.0;
        S[S_DVL_OUT + i] = dvl[i];
    }
    out[6] = heading;
    out[7] = gyro[2];
    out[11] = r_dot;
}
