/* The Reference block's trajectories: the C side of Trajectory.evaluate (components/control/reference.py),
   which stays the reference (kernel = "numpy"); the tests hold the two to each other.

   The same truncated Taylor arithmetic as components/control/taylor.py, on scalar series of order
   ORDER (c[k] = f^(k)(t) / k!), in the same order of operations, except that a Cauchy product sums
   its terms in a plain loop where taylor.py does one matrix product (BLAS may sum in another order).

   Buffers (float64; components/control/reference_native.py mirrors them):
     p    KIND (0 paper, 1 hover, 2 line, 3 circle), TANGENT (1: heading along the path's tangent,
          0: fixed), RAMP (ramp_time, 0: none), YAW, FADE (1: fade OFFSET out over the ramp),
          SPEED, RADIUS, CENTER (3), DIR (3, normalized), OFFSET (3: ramp_from - path(0)),
          TURN (the start heading's offset that fades out with the ramp; 0: none);
     t    the time;
     out  x, v, a, j, s (3 each), R (9, row-major), Omega, dOmega, ddOmega, dddOmega (3 each):
          the block's output order.
   Reentrant: no global or static mutable state. */
#include <math.h>

enum { REF_OK = 0, REF_BAD_KIND = 1 };
enum { ORDER = 4, N = ORDER + 1 };
enum { K_PAPER, K_HOVER, K_LINE, K_CIRCLE };
enum { P_KIND, P_TANGENT, P_RAMP, P_YAW, P_FADE, P_SPEED, P_RADIUS, P_CENTER, P_DIR = P_CENTER + 3,
       P_OFFSET = P_DIR + 3, P_TURN = P_OFFSET + 3, NP = P_TURN + 1 };
enum { O_X = 0, O_R = 15, O_OMEGA = 24, NOUT = 36 };

static const double PI = 3.141592653589793;
/* the integral of the smoothstep s(x), and 1 - S(x) (reference.py's _PHI, _FADE) */
static const double PHI[9] = {0.0, 0.0, 0.0, 0.0, 0.0, 7.0, -14.0, 10.0, -2.5};
static const double FADE[10] = {1.0, 0.0, 0.0, 0.0, 0.0, -126.0, 420.0, -540.0, 315.0, -70.0};
static const double FACTORIAL[N] = {1.0, 1.0, 2.0, 6.0, 24.0};

int reference_layout(double *sizes) {
    sizes[0] = NP; sizes[1] = NOUT;
    return REF_OK;
}

static void constant(double x, int n, double *out) {
    out[0] = x;
    for (int k = 1; k < n; k++) out[k] = 0.0;
}

static void scale(const double *a, double s, int n, double *out) { for (int k = 0; k < n; k++) out[k] = a[k] * s; }

/* Cauchy product; out may not alias a or b */
static void mul(const double *a, const double *b, int n, double *out) {
    for (int k = 0; k < n; k++) {
        double acc = 0.0;
        for (int i = 0; i <= k; i++) acc += a[i] * b[k - i];
        out[k] = acc;
    }
}

/* q = a / b, Python's sum() order: 0 + the terms for i = 1..k */
static void divide(const double *a, const double *b, int n, double *q) {
    for (int k = 0; k < n; k++) {
        double acc = 0.0;
        for (int i = 1; i <= k; i++) acc += b[i] * q[k - i];
        q[k] = (a[k] - acc) / b[0];
    }
}

static void sin_cos(const double *u, double *s, double *c) {
    s[0] = sin(u[0]);
    c[0] = cos(u[0]);
    for (int k = 1; k < N; k++) {
        double as = 0.0, ac = 0.0;
        for (int j = 1; j <= k; j++) as += j * u[j] * c[k - j];
        for (int j = 1; j <= k; j++) ac += j * u[j] * s[k - j];
        s[k] = as / k;
        c[k] = -ac / k;
    }
}

/* sum_k coeffs[k] x^k by Horner's rule */
static void polyval(const double *coeffs, int m, const double *x, double *out) {
    double tmp[N];
    constant(coeffs[m - 1], N, out);
    for (int i = m - 2; i >= 0; i--) {
        mul(out, x, N, tmp);
        for (int k = 0; k < N; k++) out[k] = tmp[k];
        out[0] = out[0] + coeffs[i];
    }
}

/* t + dt, scaled by 1 / ramp */
static void ramp_clock(double t, double ramp, double *tau) {
    double s = 1.0 / ramp;
    constant(t * s, N, tau);
    tau[1] = 1.0 * s;
}

/* warped_time: phi(t), phi' = s(t / ramp) on [0, ramp], 1 after, 0 before */
static void warped_time(double t, double ramp, double *phi) {
    double tau[N];
    if (ramp <= 0.0 || t >= ramp) {
        constant(ramp <= 0.0 ? t : t + -(0.5 * ramp), N, phi);
        phi[1] = 1.0;
    } else if (t <= 0.0) {
        constant(0.0, N, phi);
    } else {
        ramp_clock(t, ramp, tau);
        polyval(PHI, 9, tau, phi);
        scale(phi, ramp, N, phi);
    }
}

/* fade: 1 - S(t / ramp), 1 before the ramp, 0 after */
static void fade(double t, double ramp, double *out) {
    double tau[N];
    if (t <= 0.0 || t >= ramp) {
        constant(t <= 0.0 ? 1.0 : 0.0, N, out);
        return;
    }
    ramp_clock(t, ramp, tau);
    polyval(FADE, 10, tau, out);
}

/* Trajectory.path: position pos[i][k] and tangent tan[i][k] (i = 0, 1 only: the heading's) */
static int path(const double *p, const double *phi, double pos[3][N], double tan[2][N]) {
    double u[N], s[N], c[N], s2[N], c2[N];
    const double *ctr = p + P_CENTER, *d = p + P_DIR;
    switch ((int)p[P_KIND]) {
    case K_PAPER:
        scale(phi, 0.4 * PI, N, u);
        sin_cos(u, s, c);
        scale(phi, 0.2 * PI, N, u);
        sin_cos(u, s2, c2);
        scale(s, 1.2, N, pos[0]);
        scale(c2, 4.2, N, pos[1]);
        constant(5.0, N, pos[2]);
        scale(c, 0.48 * PI, N, tan[0]);
        scale(s2, -0.84 * PI, N, tan[1]);
        return REF_OK;
    case K_HOVER:
        for (int i = 0; i < 3; i++) constant(ctr[i], N, pos[i]);
        constant(1.0, N, tan[0]);
        constant(0.0, N, tan[1]);
        return REF_OK;
    case K_LINE:
        for (int i = 0; i < 3; i++) {
            for (int k = 0; k < N; k++) pos[i][k] = phi[k] * p[P_SPEED] * d[i];
            pos[i][0] = pos[i][0] + ctr[i];
        }
        for (int i = 0; i < 2; i++) constant(d[i], N, tan[i]);
        return REF_OK;
    case K_CIRCLE: {
        double w = p[P_SPEED] / p[P_RADIUS], sign = w >= 0.0 ? 1.0 : -1.0;
        scale(phi, w, N, u);
        sin_cos(u, s, c);
        scale(c, p[P_RADIUS], N, pos[0]);
        pos[0][0] = pos[0][0] + ctr[0];
        scale(s, p[P_RADIUS], N, pos[1]);
        pos[1][0] = pos[1][0] + ctr[1];
        constant(ctr[2], N, pos[2]);
        scale(s, -sign, N, tan[0]);
        scale(c, sign, N, tan[1]);
        return REF_OK;
    }
    default:
        return REF_BAD_KIND;
    }
}

/* taylor.atan2(y, x) to order ORDER: theta' = (x y' - y x') / (x^2 + y^2) integrated term by term */
static void atan2_series(const double *y, const double *x, double *theta) {
    enum { M = N - 1 };
    double dx[M], dy[M], a[M], b[M], num[M], den[M], rate[M];
    for (int k = 0; k < M; k++) { dx[k] = x[k + 1] * (k + 1); dy[k] = y[k + 1] * (k + 1); }
    mul(x, dy, M, a);
    mul(y, dx, M, b);
    for (int k = 0; k < M; k++) num[k] = a[k] - b[k];
    mul(x, x, M, a);
    mul(y, y, M, b);
    for (int k = 0; k < M; k++) den[k] = a[k] + b[k];
    divide(num, den, M, rate);
    theta[0] = atan2(y[0], x[0]);
    for (int k = 0; k < M; k++) theta[k + 1] = rate[k] / (k + 1);
}

int reference_evaluate(const double *p, const double *t, double *out) {
    double phi[N], pos[3][N], tan[2][N], psi[N], f[N];
    warped_time(*t, p[P_RAMP], phi);
    if (path(p, phi, pos, tan)) return REF_BAD_KIND;
    if (p[P_FADE] != 0.0 || p[P_TURN] != 0.0) fade(*t, p[P_RAMP], f);
    if (p[P_FADE] != 0.0) {
        for (int i = 0; i < 3; i++)
            for (int k = 0; k < N; k++) pos[i][k] = pos[i][k] + f[k] * p[P_OFFSET + i];
    }
    for (int k = 0; k < N; k++)
        for (int i = 0; i < 3; i++) out[O_X + 3 * k + i] = pos[i][k] * FACTORIAL[k];
    if (p[P_TANGENT] != 0.0) {
        atan2_series(tan[1], tan[0], psi);
        if (p[P_TURN] != 0.0)
            for (int k = 0; k < N; k++) psi[k] = psi[k] + f[k] * p[P_TURN];
        for (int k = 0; k < N; k++) psi[k] = psi[k] * FACTORIAL[k];
        psi[0] = psi[0] + p[P_YAW];
    } else {
        constant(p[P_YAW], N, psi);
    }
    double c = cos(psi[0]), s = sin(psi[0]), *R = out + O_R;
    R[0] = c;   R[1] = -s;  R[2] = 0.0;
    R[3] = s;   R[4] = c;   R[5] = 0.0;
    R[6] = 0.0; R[7] = 0.0; R[8] = 1.0;
    for (int k = 1; k < N; k++) {
        double *w = out + O_OMEGA + 3 * (k - 1);
        w[0] = 0.0; w[1] = 0.0; w[2] = psi[k];
    }
    return REF_OK;
}
