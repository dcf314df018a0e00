/* The elastic plant's Cartesian integrator and its published outputs, in C: the compiled twin of
   components/plant/cartesian.py (CartesianIntegrator.step, accelerations) and of the parts of
   components/plant/block.py's publish that read the state (bodies, cable kinematics, energies,
   manifold errors). The numpy code is the reference; every formula here follows it, operation by
   operation where that is cheap, so the two differ by rounding only (tests/test_plant_native.py).

   Buffers (float64, laid out by components/plant/native_kernel.py, which also documents them):
     prm   constants of one plant: sizes, masses, principal inertias and axes, attachment points
     u     inputs f (n), M (n x 3), F_d (3), M_d (3), then the sub-step hs and the number of
           sub-steps m of the step (computed by the Python side, as the numpy step does)
     s     state x_L, v_L, x_Q (n x 3), v_Q (n x 3), R (n+1 x 3 x 3, principal frames), Pi (n+1 x 3)
     work  scratch (sizes from plant_sizes), owned by the caller: no static state, so reentrant
     out   the block's outputs in its order (block.py _out_names), then two manifold errors

   Return values: 0 ok; PLANT_BAD_PARAMS when prm is not a plant's; PLANT_SINGULAR when the damper's
   n x n solve meets an exactly zero pivot (numpy.linalg.solve raises LinAlgError there);
   PLANT_BAD_INPUT when plant_step is given a NaN or infinite input (the state is left untouched);
   PLANT_NOT_FINITE when plant_publish wrote a NaN or infinite output (the state has blown up). */
#include <math.h>
#include "vec3.h"

#define PLANT_OK 0
#define PLANT_BAD_PARAMS 1
#define PLANT_SINGULAR 2
#define PLANT_BAD_INPUT 3
#define PLANT_NOT_FINITE 4

/* prm: scalars first, then arrays (offsets from P_HEAD on) */
enum { P_N, P_ORDER, P_M_L, P_M_Q, P_K, P_C, P_L, P_G, P_TENSION_ONLY,
       P_W1, P_W2, P_HEAD };

typedef struct {
    int n, order, tension_only;
    double m_L, m_Q, k, c, L, g, w1, w2;
    const double *I;      /* (n+1) x 3 principal inertias, load first */
    const double *V_L;    /* 3 x 3 principal axes of J_L (columns) */
    const double *V_Q;    /* 3 x 3 principal axes of J_Q */
    const double *r;      /* n x 3 attachment points, load principal frame */
    const double *e3_Q;   /* thrust axis, quadrotor principal frame */
    const double *g_vec;  /* gravity, inertial */
    const double *r_body; /* n x 3 attachment points, load body frame (as the parameters give them) */
    const double *J_L, *J_Q;
} Plant;

static int prm_size(int n) { return P_HEAD + 3 * (n + 1) + 9 + 9 + 3 * n + 3 + 3 + 3 * n + 9 + 9; }

static int unpack(const double *prm, Plant *p) {
    p->n = (int)prm[P_N];
    p->order = (int)prm[P_ORDER];
    if (p->n < 1 || (double)p->n != prm[P_N] || (p->order != 2 && p->order != 4)) return PLANT_BAD_PARAMS;
    p->m_L = prm[P_M_L]; p->m_Q = prm[P_M_Q]; p->k = prm[P_K]; p->c = prm[P_C]; p->L = prm[P_L];
    p->g = prm[P_G]; p->tension_only = prm[P_TENSION_ONLY] != 0.0; p->w1 = prm[P_W1]; p->w2 = prm[P_W2];
    const double *a = prm + P_HEAD;
    int n = p->n;
    p->I = a;        a += 3 * (n + 1);
    p->V_L = a;      a += 9;
    p->V_Q = a;      a += 9;
    p->r = a;        a += 3 * n;
    p->e3_Q = a;     a += 3;
    p->g_vec = a;    a += 3;
    p->r_body = a;   a += 3 * n;
    p->J_L = a;      a += 9;
    p->J_Q = a;
    return PLANT_OK;
}

/* state layout */
typedef struct { double *x_L, *v_L, *x_Q, *v_Q, *R, *Pi; } State;

static int state_size(int n) { return 6 + 6 * n + 12 * (n + 1); }

static State state_of(double *s, int n) {
    State st = { s, s + 3, s + 6, s + 6 + 3 * n, s + 6 + 6 * n, s + 6 + 6 * n + 9 * (n + 1) };
    return st;
}

/* scratch layout */
typedef struct {
    double *l, *q, *b;          /* cable geometry at the present positions (cartesian.py _geometry) */
    double *dl, *T, *stretch, *spring, *T_d, *active;
    double *W, *A, *rhs;        /* Delassus matrix, the damper's system, its right-hand side */
    double *saved;              /* v_L, Pi, v_Q before the implicit kick's first try */
} Work;

static int work_size(int n) { return 7 * n + 6 * n + 2 * n * n + n + 3 + 3 * (n + 1) + 3 * n; }

static Work work_of(double *w, int n) {
    Work k;
    k.l = w;            w += n;
    k.q = w;            w += 3 * n;
    k.b = w;            w += 3 * n;
    k.dl = w;           w += n;
    k.T = w;            w += n;
    k.stretch = w;      w += n;
    k.spring = w;       w += n;
    k.T_d = w;          w += n;
    k.active = w;       w += n;
    k.W = w;            w += n * n;
    k.A = w;            w += n * n;
    k.rhs = w;          w += n;
    k.saved = w;
    return k;
}

static int out_size(int n) { return 24 + 9 * n + 18 * n + 2 + 2; }   /* outputs, then the two errors */

/* out = A B^T (out may alias neither) */
static void m3_mul_t(const double *A, const double *B, double *out) {
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++)
            out[3 * i + k] = A[3 * i] * B[3 * k] + A[3 * i + 1] * B[3 * k + 1] + A[3 * i + 2] * B[3 * k + 2];
}

/* -- forces (cartesian.py) ------------------------------------------------------------------ */

/* l, q, b of every cable: d = x_L + R_L r_j - x_Qj, q = d / |d|, b = r_j x (R_L^T q) */
static void geometry(const Plant *p, const State *s, Work *w) {
    const double *RL = s->R;
    for (int j = 0; j < p->n; j++) {
        double Rr[3], d[3], qb[3];
        m3_vec(RL, p->r + 3 * j, Rr);
        for (int i = 0; i < 3; i++) d[i] = (s->x_L[i] + Rr[i]) - s->x_Q[3 * j + i];
        double l = sqrt(v3_dot(d, d));
        w->l[j] = l;
        for (int i = 0; i < 3; i++) w->q[3 * j + i] = d[i] / l;
        m3t_vec(RL, w->q + 3 * j, qb);
        v3_cross(p->r + 3 * j, qb, w->b + 3 * j);
    }
}

/* rate of length of every cable, from the velocities and the load's body angular momentum */
static void rates(const Plant *p, const State *s, const Work *w, double *dl) {
    double Om[3];
    for (int i = 0; i < 3; i++) Om[i] = s->Pi[i] / p->I[i];
    for (int j = 0; j < p->n; j++)
        dl[j] = (v3_dot(w->q + 3 * j, s->v_L) + v3_dot(w->b + 3 * j, Om)) - v3_dot(w->q + 3 * j, s->v_Q + 3 * j);
}

/* mechanics.py tension: k (l - L) + c dl; tension-only cables carry nothing while short and never push */
static double tension(const Plant *p, double l, double dl) {
    double T = p->k * (l - p->L) + p->c * dl;
    if (p->tension_only) T = l > p->L ? (T < 0.0 ? 0.0 : T) : 0.0;   /* NaN stays NaN, as np.maximum */
    return T;
}

/* velocity change of the generalized force -G^T T over time h */
static void impulse(const Plant *p, State *s, const Work *w, const double *T, double h) {
    double Tq[3] = {0.0, 0.0, 0.0}, Tb[3] = {0.0, 0.0, 0.0};
    for (int j = 0; j < p->n; j++)
        for (int i = 0; i < 3; i++) {
            Tq[i] += T[j] * w->q[3 * j + i];
            Tb[i] += T[j] * w->b[3 * j + i];
        }
    double hL = h / p->m_L, hQ = h / p->m_Q;
    for (int i = 0; i < 3; i++) {
        s->v_L[i] -= hL * Tq[i];
        s->Pi[i] -= h * Tb[i];
    }
    for (int j = 0; j < p->n; j++)
        for (int i = 0; i < 3; i++) s->v_Q[3 * j + i] += hQ * (T[j] * w->q[3 * j + i]);
}

/* gravity, thrusts, moments and disturbances over time h */
static void external(const Plant *p, State *s, const double *u, double h) {
    int n = p->n;
    const double *f = u, *M = u + n, *F_d = u + 4 * n, *M_d = u + 4 * n + 3;
    double tmp[3];
    for (int i = 0; i < 3; i++) s->v_L[i] += h * (p->g_vec[i] + F_d[i] / p->m_L);
    m3t_vec(p->V_L, M_d, tmp);
    for (int i = 0; i < 3; i++) s->Pi[i] += h * tmp[i];
    for (int j = 0; j < n; j++) {
        double thrust[3], fm = f[j] / p->m_Q;
        m3_vec(s->R + 9 * (j + 1), p->e3_Q, thrust);
        for (int i = 0; i < 3; i++) s->v_Q[3 * j + i] += h * (p->g_vec[i] + fm * thrust[i]);
        m3t_vec(p->V_Q, M + 3 * j, tmp);
        for (int i = 0; i < 3; i++) s->Pi[3 * (j + 1) + i] += h * tmp[i];
    }
}

static void kick_explicit(const Plant *p, State *s, Work *w, const double *u, double h) {
    rates(p, s, w, w->dl);
    for (int j = 0; j < p->n; j++) w->T[j] = tension(p, w->l[j], w->dl[j]);
    external(p, s, u, h);
    impulse(p, s, w, w->T, h);
}

/* Solve A x = rhs (m x m, row-major, overwritten) by Gaussian elimination with partial pivoting,
   as LAPACK's dgesv behind numpy.linalg.solve; x replaces rhs. */
static int solve(double *A, double *rhs, int m) {
    for (int c = 0; c < m; c++) {
        int piv = c;
        double best = fabs(A[c * m + c]);
        for (int r = c + 1; r < m; r++)
            if (fabs(A[r * m + c]) > best) { best = fabs(A[r * m + c]); piv = r; }
        if (A[piv * m + c] == 0.0) return PLANT_SINGULAR;
        if (piv != c) {
            for (int k = 0; k < m; k++) { double t = A[c * m + k]; A[c * m + k] = A[piv * m + k]; A[piv * m + k] = t; }
            double t = rhs[c]; rhs[c] = rhs[piv]; rhs[piv] = t;
        }
        for (int r = c + 1; r < m; r++) {
            double f = A[r * m + c] / A[c * m + c];
            for (int k = c + 1; k < m; k++) A[r * m + k] -= f * A[c * m + k];
            rhs[r] -= f * rhs[c];
        }
    }
    for (int c = m - 1; c >= 0; c--) {
        double x = rhs[c];
        for (int k = c + 1; k < m; k++) x -= A[c * m + k] * rhs[k];
        rhs[c] = x / A[c * m + c];
    }
    return PLANT_OK;
}

/* Kick with the damper at the new velocities: (I + h c W) dl+ = dl*, W = G M^-1 G^T; tension-only
   cables that would push are slack for this kick, and the solve is repeated without them. */
static int kick_implicit(const Plant *p, State *s, Work *w, const double *u, double h) {
    int n = p->n, have_W = 0;
    double *stretch = w->stretch;
    for (int j = 0; j < n; j++) {
        stretch[j] = w->l[j] - p->L;
        w->active[j] = p->tension_only ? (stretch[j] > 0.0) : 1.0;
    }
    for (int i = 0; i < 3; i++) w->saved[i] = s->v_L[i];
    for (int i = 0; i < 3 * (n + 1); i++) w->saved[3 + i] = s->Pi[i];
    for (int i = 0; i < 3 * n; i++) w->saved[3 + 3 * (n + 1) + i] = s->v_Q[i];
    for (int attempt = 0; attempt < n + 1; attempt++) {
        for (int i = 0; i < 3; i++) s->v_L[i] = w->saved[i];
        for (int i = 0; i < 3 * (n + 1); i++) s->Pi[i] = w->saved[3 + i];
        for (int i = 0; i < 3 * n; i++) s->v_Q[i] = w->saved[3 + 3 * (n + 1) + i];
        external(p, s, u, h);
        for (int j = 0; j < n; j++) w->spring[j] = w->active[j] != 0.0 ? p->k * stretch[j] : 0.0;
        impulse(p, s, w, w->spring, h);
        if (p->c == 0.0) return PLANT_OK;
        if (!have_W) {
            for (int a = 0; a < n; a++)
                for (int b = 0; b < n; b++) {
                    double bb = 0.0;
                    for (int i = 0; i < 3; i++) bb += (w->b[3 * a + i] / p->I[i]) * w->b[3 * b + i];
                    w->W[a * n + b] = (v3_dot(w->q + 3 * a, w->q + 3 * b) / p->m_L + bb) + (a == b ? 1.0 / p->m_Q : 0.0);
                }
            have_W = 1;
        }
        rates(p, s, w, w->dl);
        int m = 0, na = 0;
        double hc = h * p->c;
        for (int a = 0; a < n; a++) na += w->active[a] != 0.0;
        for (int a = 0; a < n; a++) {
            if (w->active[a] == 0.0) continue;
            int col = 0;
            for (int b = 0; b < n; b++) {
                if (w->active[b] == 0.0) continue;
                w->A[m * na + col] = (a == b ? 1.0 : 0.0) + hc * w->W[a * n + b];
                col++;
            }
            w->rhs[m] = w->dl[a];
            m++;
        }
        if (m) {
            int err = solve(w->A, w->rhs, m);
            if (err) return err;
        }
        for (int a = 0, i = 0; a < n; a++) w->T_d[a] = w->active[a] != 0.0 ? p->c * w->rhs[i++] : 0.0;
        impulse(p, s, w, w->T_d, h);
        if (!p->tension_only) return PLANT_OK;
        int any = 0;
        for (int a = 0; a < n; a++) {
            int push = w->active[a] != 0.0 && (w->spring[a] + w->T_d[a] < 0.0);
            if (push) { w->active[a] = 0.0; any = 1; }
        }
        if (!any) return PLANT_OK;
    }
    return PLANT_OK;
}

/* x += h v; every rigid body rotates freely, split over its principal axes (exact rotations) */
static void drift(const Plant *p, State *s, double h) {
    static const int axes[5] = {0, 1, 2, 1, 0};
    static const double fracs[5] = {0.5, 0.5, 1.0, 0.5, 0.5};
    int n = p->n;
    for (int i = 0; i < 3; i++) s->x_L[i] += h * s->v_L[i];
    for (int i = 0; i < 3 * n; i++) s->x_Q[i] += h * s->v_Q[i];
    for (int k = 0; k < 5; k++) {
        int axis = axes[k], i = (axis + 1) % 3, j = (axis + 2) % 3;
        for (int bdy = 0; bdy < n + 1; bdy++) {
            double *R = s->R + 9 * bdy, *Pi = s->Pi + 3 * bdy;
            double th = ((fracs[k] * h) * Pi[axis]) / p->I[3 * bdy + axis];
            double c = cos(th), sn = sin(th);
            for (int row = 0; row < 3; row++) {
                double Ri = R[3 * row + i], Rj = R[3 * row + j];
                R[3 * row + i] = c * Ri + sn * Rj;
                R[3 * row + j] = c * Rj - sn * Ri;
            }
            double Pii = Pi[i], Pij = Pi[j];
            Pi[i] = c * Pii + sn * Pij;
            Pi[j] = c * Pij - sn * Pii;
        }
    }
}

/* -- exported ------------------------------------------------------------------------------- */

/* sizes[0] = n in; out: sizes[1..4] = doubles of prm, state, work, out */
int plant_sizes(double *sizes) {
    int n = (int)sizes[0];
    if (n < 1 || (double)n != sizes[0]) return PLANT_BAD_PARAMS;
    sizes[1] = prm_size(n);
    sizes[2] = state_size(n);
    sizes[3] = work_size(n);
    sizes[4] = out_size(n);
    return PLANT_OK;
}

/* CartesianIntegrator.step: m sub-steps of hs, each one Stoermer-Verlet splitting step (order 2) or
   the Yoshida triple jump of it (order 4), inputs held. */
int plant_step(const double *prm, const double *u, double *s_, double *work) {
    Plant p;
    int err = unpack(prm, &p);
    if (err) return err;
    int n = p.n;
    if (!all_finite(u, 4 * n + 6)) return PLANT_BAD_INPUT;
    State s = state_of(s_, n);
    Work w = work_of(work, n);
    double hs = u[4 * n + 6];
    long m = (long)u[4 * n + 7];
    double weights[3] = {p.w1, p.w2, p.w1};
    int nw = 3;
    if (p.order == 2) { weights[0] = 1.0; nw = 1; }
    geometry(&p, &s, &w);
    for (long k = 0; k < m; k++)
        for (int a = 0; a < nw; a++) {
            double h = weights[a] * hs;
            kick_explicit(&p, &s, &w, u, 0.5 * h);
            drift(&p, &s, h);
            geometry(&p, &s, &w);
            err = kick_implicit(&p, &s, &w, u, 0.5 * h);
            if (err) return err;
        }
    return PLANT_OK;
}

/* What block.py publish computes from the state: bodies, cable kinematics (from the bodies, in the
   load's body frame), accelerations and tensions (CartesianIntegrator.accelerations), energies;
   then out[N] = max |R^T R - I| over every body and out[N+1] = max ||q| - 1| over the cables. */
int plant_publish(const double *prm, const double *u, const double *s_, double *work, double *out) {
    Plant p;
    int err = unpack(prm, &p);
    if (err) return err;
    int n = p.n;
    State s = state_of((double *)s_, n);   /* read only */
    Work w = work_of(work, n);
    const double *F_d = u + 4 * n, *M_d = u + 4 * n + 3;
    double *o = out;

    /* load: x, v, R = R0 V_L^T, Omega = V_L (Pi0 / I0) */
    double R_L[9], Om0[3], Om_L[3];
    for (int i = 0; i < 3; i++) Om0[i] = s.Pi[i] / p.I[i];
    m3_mul_t(s.R, p.V_L, R_L);
    m3_vec(p.V_L, Om0, Om_L);
    v3_copy(s.x_L, o); v3_copy(s.v_L, o + 3);
    for (int i = 0; i < 9; i++) o[6 + i] = R_L[i];
    v3_copy(Om_L, o + 15);

    /* accelerations at the integrator's geometry (principal frame) */
    geometry(&p, &s, &w);
    rates(&p, &s, &w, w.dl);
    double Tq[3] = {0.0, 0.0, 0.0}, Tb[3] = {0.0, 0.0, 0.0}, tau[3], MV[3], OxP[3], tI[3];
    for (int j = 0; j < n; j++) {
        w.T[j] = tension(&p, w.l[j], w.dl[j]);
        for (int i = 0; i < 3; i++) {
            Tq[i] += w.T[j] * w.q[3 * j + i];
            Tb[i] += w.T[j] * w.b[3 * j + i];
        }
    }
    for (int i = 0; i < 3; i++) o[18 + i] = p.g_vec[i] + (F_d[i] - Tq[i]) / p.m_L;
    m3t_vec(p.V_L, M_d, MV);
    v3_cross(Om0, s.Pi, OxP);
    for (int i = 0; i < 3; i++) {
        tau[i] = (MV[i] - Tb[i]) - OxP[i];
        tI[i] = tau[i] / p.I[i];
    }
    m3_vec(p.V_L, tI, o + 21);
    o += 24;

    /* cables, from the bodies (state.py cable_kinematics) */
    double unit = 0.0, elastic = 0.0;
    double OmL_x_r[3], vel_off[3], pos_off[3];
    for (int j = 0; j < n; j++, o += 9) {
        double d[3], dd[3], cr[3];
        m3_vec(R_L, p.r_body + 3 * j, pos_off);
        v3_cross(Om_L, p.r_body + 3 * j, OmL_x_r);
        m3_vec(R_L, OmL_x_r, vel_off);
        for (int i = 0; i < 3; i++) {
            d[i] = (s.x_L[i] + pos_off[i]) - s.x_Q[3 * j + i];
            dd[i] = (s.v_L[i] + vel_off[i]) - s.v_Q[3 * j + i];
        }
        double l = sqrt(v3_dot(d, d)), q[3];
        for (int i = 0; i < 3; i++) q[i] = d[i] / l;
        v3_cross(q, dd, cr);
        v3_copy(q, o);
        for (int i = 0; i < 3; i++) o[3 + i] = cr[i] / l;
        o[6] = l;
        o[7] = v3_dot(q, dd);
        o[8] = w.T[j];
        double e = fabs(sqrt(v3_dot(q, q)) - 1.0);
        if (!(e <= unit)) unit = e;        /* NaN wins, as np.max */
        double st = l - p.L;
        if (p.tension_only && st < 0.0) st = 0.0;
        elastic += st * st;
    }

    /* quadrotors, and the rotation errors of every body */
    double rot = 0.0, kin_Q = 0.0, rot_Q = 0.0, z_Q = 0.0;
    double P[9];
    m3t_mul(R_L, R_L, P);
    for (int i = 0; i < 9; i++) {
        double e = fabs(P[i] - (i % 4 == 0 ? 1.0 : 0.0));
        if (!(e <= rot)) rot = e;
    }
    for (int j = 0; j < n; j++, o += 18) {
        double Om[3], Om_Q[3], JO[3], R_Q[9];
        for (int i = 0; i < 3; i++) Om[i] = s.Pi[3 * (j + 1) + i] / p.I[3 * (j + 1) + i];
        m3_mul_t(s.R + 9 * (j + 1), p.V_Q, R_Q);
        m3_vec(p.V_Q, Om, Om_Q);
        v3_copy(s.x_Q + 3 * j, o);
        v3_copy(s.v_Q + 3 * j, o + 3);
        for (int i = 0; i < 9; i++) o[6 + i] = R_Q[i];
        v3_copy(Om_Q, o + 15);
        kin_Q += v3_dot(s.v_Q + 3 * j, s.v_Q + 3 * j);
        m3_vec(p.J_Q, Om_Q, JO);
        rot_Q += v3_dot(Om_Q, JO);
        z_Q += s.x_Q[3 * j + 2];
        m3t_mul(R_Q, R_Q, P);
        for (int i = 0; i < 9; i++) {
            double e = fabs(P[i] - (i % 4 == 0 ? 1.0 : 0.0));
            if (!(e <= rot)) rot = e;
        }
    }

    /* energies (mechanics.py kinetic_energy; block.py publish's potential) */
    double JOL[3];
    m3_vec(p.J_L, Om_L, JOL);
    o[0] = ((0.5 * p.m_L * v3_dot(s.v_L, s.v_L) + 0.5 * v3_dot(Om_L, JOL)) + 0.5 * p.m_Q * kin_Q) + 0.5 * rot_Q;
    o[1] = p.g * (p.m_L * s.x_L[2] + p.m_Q * z_Q) + 0.5 * p.k * elastic;
    o[2] = rot;
    o[3] = unit;
    return all_finite(out, out_size(n) - 2) ? PLANT_OK : PLANT_NOT_FINITE;
}
