/* The AttitudeController's step: the C side of components/control/attitude.py (AttitudeLaw and
   AttitudeController.evaluate), which stays the reference (kernel = "numpy"); the tests hold the two
   to each other. Same formulas in the same order of operations; the results differ from numpy's
   by rounding only (numpy's 3x3 products and norms may sum in another order or fuse).

   Buffers (float64, layouts below; components/control/attitude_native.py mirrors them and checks
   them against attitude_layout when it loads the library):
     p      the parameters, written once at setup;
     state  two memories of the differentiator, `before` then `mem` (AttitudeController._before,
            _mem): the hidden state that get_state/set_state copy;
     in     the clock and the inputs u, quad.R (row-major), quad.Omega;
     out    quad.f, quad.M, e_R, e_Omega, b3_d in the block's output order.
   Reentrant: every datum lives in these buffers, no global or static mutable state. */
#include <math.h>
#include "vec3.h"

enum { ATT_OK = 0, ATT_NONFINITE = 1, ATT_OFF_MANIFOLD = 2 };

/* p: gains and limits as in AttitudeParams; R_TOL: a rotation passes if max |R^T R - I| <= R_TOL;
   P_TOL: PARALLEL_TOL of desired_attitude; B1: the normalized heading; J: J_Q row-major */
enum { P_KR, P_KOM, P_EPS, P_TAU, P_FMIN, P_FMAX, P_MMAX, P_UMIN, P_RTOL, P_PTOL, P_B1, P_J = P_B1 + 3,
       NP = P_J + 9 };
/* a memory (AttitudeLaw.initial_memory): samples = 0 is the initial one (t None, R_d None) */
enum { M_T, M_SAMPLES, M_RD, M_OM = M_RD + 9, M_DOM = M_OM + 3, M_B3 = M_DOM + 3, NM = M_B3 + 3 };
enum { I_T, I_U, I_R = I_U + 3, I_OM = I_R + 9, NIN = I_OM + 3 };
enum { O_F, O_M, O_ER = O_M + 3, O_EOM = O_ER + 3, O_B3 = O_EOM + 3, NOUT = O_B3 + 3 };

/* the sizes, for the Python side to check its layout against */
int attitude_layout(double *sizes) {
    sizes[0] = NP; sizes[1] = 2 * NM; sizes[2] = NIN; sizes[3] = NOUT;
    return ATT_OK;
}

static double det3(const double *M) {
    return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6])
         + M[2] * (M[3] * M[7] - M[4] * M[6]);
}

/* manifold_problem(..., "R") is None: max |R^T R - I| <= tol and det R > 0 */
static int is_rotation(const double *R, double tol) {
    double G[9], err = 0.0;
    m3t_mul(R, R, G);
    for (int i = 0; i < 9; i++) {
        double e = fabs(G[i] - (i % 4 == 0 ? 1.0 : 0.0));
        if (e > err) err = e;
    }
    return err <= tol && det3(R) > 0.0;
}

/* log_so3: the rotation vector of R (|angle| < pi) */
static void log_so3(const double *R, double *out) {
    double c = 0.5 * (R[0] + R[4] + R[8] - 1.0), s[3];
    c = c > -1.0 ? c : -1.0;                      /* min(1.0, max(-1.0, c)) */
    c = c < 1.0 ? c : 1.0;
    double th = acos(c);
    m3_vee(R, s);
    double k = th < 1e-4 ? 1.0 + th * th / 6.0 : th / sin(th);
    for (int i = 0; i < 3; i++) out[i] = k * s[i];
}

/* desired_attitude: R_d = [b2 x b3, b2, b3], b2 = b3 x heading normalized, the first heading of
   b1, fallback, the coordinate axis least aligned with b3 that gives |b3 x heading| >= ptol */
static void desired_attitude(const double *b3, const double *b1, const double *fallback, double ptol,
                             double *Rd) {
    double axis[3] = {0.0, 0.0, 0.0}, b2[3], x[3];
    int k = 0;
    for (int i = 1; i < 3; i++) if (fabs(b3[i]) < fabs(b3[k])) k = i;   /* argmin: the first on ties */
    axis[k] = 1.0;
    const double *heading[3] = {b1, fallback, axis};
    for (int i = 0; i < 3; i++) {
        v3_cross(b3, heading[i], b2);
        if (v3_norm(b2) >= ptol) break;
    }
    double n = v3_norm(b2);
    for (int i = 0; i < 3; i++) b2[i] = b2[i] / n;
    v3_cross(b2, b3, x);
    for (int i = 0; i < 3; i++) {
        Rd[3 * i] = x[i]; Rd[3 * i + 1] = b2[i]; Rd[3 * i + 2] = b3[i];
    }
}

/* AttitudeLaw.desired: mem from before, the clock t and the thrust demand u */
static void desired(const double *p, const double *before, double t, const double *u, double *mem) {
    double nu = v3_norm(u), fallback[3];
    if (nu > p[P_UMIN]) for (int i = 0; i < 3; i++) mem[M_B3 + i] = u[i] / nu;
    else v3_copy(before + M_B3, mem + M_B3);
    for (int i = 0; i < 3; i++) fallback[i] = before[M_SAMPLES] > 0.0 ? before[M_RD + 3 * i] : p[P_B1 + i];
    desired_attitude(mem + M_B3, p + P_B1, fallback, p[P_PTOL], mem + M_RD);
    mem[M_T] = t;
    mem[M_SAMPLES] = before[M_SAMPLES] + 1.0;
    v3_copy(before + M_OM, mem + M_OM);
    v3_copy(before + M_DOM, mem + M_DOM);
    if (before[M_SAMPLES] == 0.0 || !(t > before[M_T])) {
        mem[M_SAMPLES] = 1.0;
        return;
    }
    double dt = t - before[M_T], alpha = dt / (p[P_TAU] + dt), E[9], Om[3];
    const double *Om0 = before + M_OM, *dOm0 = before + M_DOM;
    m3t_mul(before + M_RD, mem + M_RD, E);
    log_so3(E, Om);
    for (int i = 0; i < 3; i++) Om[i] = Om[i] / dt;
    if (before[M_SAMPLES] >= 2.0) {
        for (int i = 0; i < 3; i++) {
            Om[i] = Om0[i] + alpha * (Om[i] - Om0[i]);
            double dOm = (Om[i] - Om0[i]) / dt;
            mem[M_DOM + i] = before[M_SAMPLES] == 2.0 ? dOm : dOm0[i] + alpha * (dOm - dOm0[i]);
        }
    }
    v3_copy(Om, mem + M_OM);
    if (mem[M_SAMPLES] > 3.0) mem[M_SAMPLES] = 3.0;
}

/* AttitudeLaw.__call__ */
static void law(const double *p, const double *mem, const double *u, const double *R, const double *Om,
                double *out) {
    const double *Rd = mem + M_RD, *Omd = mem + M_OM, *dOmd = mem + M_DOM, *J = p + P_J;
    double E[9], RtRd[9], H[9], HR[9], x[3], JOm[3], gyro[3], a[3], b[3], w[3], Jw[3];
    double *M = out + O_M, *e_R = out + O_ER, *e_Om = out + O_EOM;
    m3t_mul(Rd, R, E);
    for (int i = 0; i < 9; i++) H[i] = E[i] - E[3 * (i % 3) + i / 3];   /* E - E^T */
    m3_vee(H, e_R);
    for (int i = 0; i < 3; i++) e_R[i] = 0.5 * e_R[i];
    m3t_mul(R, Rd, RtRd);
    m3_vec(RtRd, Omd, x);
    for (int i = 0; i < 3; i++) e_Om[i] = Om[i] - x[i];
    m3_vec(J, Om, JOm);
    v3_cross(Om, JOm, gyro);
    m3_hat(Om, H);
    m3_mul(H, RtRd, HR);
    m3_vec(HR, Omd, a);
    m3_vec(RtRd, dOmd, b);
    for (int i = 0; i < 3; i++) w[i] = a[i] - b[i];
    m3_vec(J, w, Jw);
    double kR = p[P_KR] / (p[P_EPS] * p[P_EPS]), kOm = p[P_KOM] / p[P_EPS], lim = p[P_MMAX];
    for (int i = 0; i < 3; i++) {
        M[i] = (-kR * e_R[i] - kOm * e_Om[i] + gyro[i]) - Jw[i];
        if (lim != 0.0) M[i] = M[i] < -lim ? -lim : (M[i] > lim ? lim : M[i]);
    }
    double f = u[0] * R[2] + u[1] * R[5] + u[2] * R[8];
    if (p[P_FMIN] > f) f = p[P_FMIN];                   /* max(f, f_min), min(f, f_max) as Python's */
    if (p[P_FMAX] != 0.0 && p[P_FMAX] < f) f = p[P_FMAX];
    out[O_F] = f;
    v3_copy(mem + M_B3, out + O_B3);
}

/* AttitudeController.evaluate up to its manifold check: ATT_NONFINITE (nothing changed) if an
   input is NaN or Inf; the sample rule (a new clock moves mem to before, the same clock replaces
   mem) and AttitudeLaw.desired; ATT_OFF_MANIFOLD (mem updated, out not written) if quad.R is not
   a rotation to p[P_RTOL], else the law's outputs. */
int attitude_step(const double *p, double *state, const double *in, double *out) {
    double *before = state, *mem = state + NM, t = in[I_T];
    if (!all_finite(in + I_U, NIN - I_U)) return ATT_NONFINITE;
    if (mem[M_SAMPLES] == 0.0 || t != mem[M_T])
        for (int i = 0; i < NM; i++) before[i] = mem[i];
    desired(p, before, t, in + I_U, mem);
    if (!is_rotation(in + I_R, p[P_RTOL])) return ATT_OFF_MANIFOLD;
    law(p, mem, in + I_U, in + I_R, in + I_OM, out);
    return ATT_OK;
}

/* After ATT_OFF_MANIFOLD: the law's outputs for quad.R and quad.Omega as given */
int attitude_law(const double *p, const double *state, const double *in, double *out) {
    law(p, state + NM, in + I_U, in + I_R, in + I_OM, out);
    return ATT_OK;
}

/* After ATT_OFF_MANIFOLD: the outputs for the quadrotor at its desired attitude, not turning */
int attitude_at_desired(const double *p, const double *state, const double *in, double *out) {
    const double zero[3] = {0.0, 0.0, 0.0};
    law(p, state + NM, in + I_U, state + NM + M_RD, zero, out);
    return ATT_OK;
}
