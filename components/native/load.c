/* The load controller of components/control/load.py in C: LoadLaw.__call__(s, reference_series(d))
   with the LoadController block's input checks, from the block's raw inputs to its flat outputs.

   The numpy implementation is the reference; tests/test_control_load_native.py holds the two
   together. The formulas are load.py's, in the same order where the order is load.py's own (which
   operand is added first, where a factor is applied); the sums inside numpy's matrix products and
   Cauchy products have no order this code could copy, so the results agree to rounding, not bits.

   Series are truncated Taylor series as in taylor.py, c[k] = f^(k)(t) / k!, k = 0..ORDER.
   Coefficient k of a product needs coefficients 0..k of its factors only, so LoadLaw.flow (which
   recomputes the allocation on series one order longer at each step of its loop) is one pass over
   k here: allocation coefficient k, then closed-loop accelerations coefficient k, which give the
   load state's coefficient k + 1.

   Layouts (components/control/load_native.py builds them and checks them against load_sizes):
   par   n, accel_measured (0: "model", 1: "measured"), MANIFOLD_TOL, MU_MIN, m_L, m_Q, L, g,
         k_x, k_v, k_R, k_Omega, k_q, k_omega, J_L[9], J_inv[9], r[n][3], P_pinv[3n][6]
         (matrices row-major; P_pinv = P^T (P P^T)^-1 and J_inv as LoadLaw computes them)
   in    the block's inputs in interface order: load.x, v, R[9], Omega, a, dOmega; per cable j
         q_j, omega_j; ref.x, v, a, j, s, R[9], Omega, dOmega, ddOmega, dddOmega
   out   the block's outputs in OUTPUTS order: u, q_d, w_d, dw_d, mu_d, mu, e_q, e_omega (n x 3
         each, row j for cable j), then e_x, e_v, e_R, e_Omega, F, M, a, dOmega (3 each)
   work  scratch of nwork doubles (load_sizes), owned by the caller: no state survives a call. */
#include "vec3.h"

#define ORDER 2            /* q_d to its second time derivative, as LoadLaw.flow's default */
#define NC (ORDER + 1)     /* coefficients of a series */

/* return codes */
enum {
    LOAD_OK = 0,
    LOAD_INPUT_NOT_FINITE = 1,   /* a NaN or Inf among the inputs */
    LOAD_OFF_MANIFOLD = 2,       /* load.R, ref.R or a q_j off its manifold, or within MARGIN of the limit */
    LOAD_OUTPUT_NOT_FINITE = 3,
    LOAD_BAD_LAYOUT = 4          /* n is not a cable count this file can lay out */
};

/* par */
enum { P_N, P_MEASURED, P_TOL, P_MU_MIN, P_M_L, P_M_Q, P_L, P_G, P_KX, P_KV, P_KR, P_KOM, P_KQ, P_KW,
       P_J, P_JINV = P_J + 9, P_R = P_JINV + 9 };
/* in: the load, then 6 per cable, then the reference */
enum { I_X = 0, I_V = 3, I_R = 6, I_OM = 15, I_A = 18, I_DOM = 21, I_CABLES = 24 };
enum { D_X = 0, D_V = 3, D_A = 6, D_J = 9, D_S = 12, D_R = 15, D_OM = 24, D_DOM = 27, D_DDOM = 30,
       D_DDDOM = 33, D_SIZE = 36 };
/* out: 8 groups of n x 3, then 8 groups of 3 */
enum { O_U, O_QD, O_WD, O_DWD, O_MUD, O_MU, O_EQ, O_EW, O_CABLE_GROUPS };
enum { O_EX, O_EV, O_ER, O_EOM, O_F, O_M, O_A, O_DOM, O_LOAD_GROUPS };
/* work: nu, mu~, mu (NC x n x 3 each), q_j . mu~_j (NC x n), the cables' series q_j, dq_j (2 x 3 per cable) */
#define WORK_PER_CABLE (NC * 10 + 6)

/* An input within MARGIN of MANIFOLD_TOL is reported as LOAD_OFF_MANIFOLD whichever side it is
   on, and the caller decides with components/manifold.py: then this file and numpy never
   disagree about an input. The two compute |R^T R - I| and | |q| - 1 | with a few roundings of
   numbers ~1 (1e-15 at most), far inside the margin. */
#define MARGIN 1e-12
#define N_LIMIT 1000000    /* any real cable count; keeps the sizes exact in doubles and ints */

static int cables(const double *par) {
    double n = par[P_N];
    return (n >= 1.0 && n <= N_LIMIT && n == (double)(int)n) ? (int)n : 0;
}

static int par_size(int n) { return P_R + 21 * n; }
static int in_size(int n) { return I_CABLES + 6 * n + D_SIZE; }
static int out_size(int n) { return 3 * n * O_CABLE_GROUPS + 3 * O_LOAD_GROUPS; }

/* sizes = {par, in, out, work} for n = par[0] */
int load_sizes(const double *par, double *sizes) {
    int n = cables(par);
    if (!n) return LOAD_BAD_LAYOUT;
    sizes[0] = par_size(n);
    sizes[1] = in_size(n);
    sizes[2] = out_size(n);
    sizes[3] = WORK_PER_CABLE * n;
    return LOAD_OK;
}

/* -- helpers beyond vec3.h ------------------------------------------------------------------------ */
static inline void v3_add(double *acc, const double *a) { for (int i = 0; i < 3; i++) acc[i] += a[i]; }

static inline void v3_scale(double s, const double *a, double *out) { for (int i = 0; i < 3; i++) out[i] = s * a[i]; }

/* out = q x (q x a) */
static inline void v3_cross2(const double *q, const double *a, double *out) {
    double t[3];
    v3_cross(q, a, t);
    v3_cross(q, t, out);
}

/* Coefficient k of the Cauchy products, sum_{i=0..k} A_i b_(k-i): A_i b (matrix-vector), A_i^T b,
   A_i B, A_i^T B, a_i x b. The stacks are series: A[i] is coefficient i. */
static void cauchy_mv(const double (*A)[9], const double (*b)[3], int k, double *out) {
    double t[3];
    m3_vec(A[0], b[k], out);
    for (int i = 1; i <= k; i++) { m3_vec(A[i], b[k - i], t); v3_add(out, t); }
}

static void cauchy_mtv(const double (*A)[9], const double (*b)[3], int k, double *out) {
    double t[3];
    m3t_vec(A[0], b[k], out);
    for (int i = 1; i <= k; i++) { m3t_vec(A[i], b[k - i], t); v3_add(out, t); }
}

static void cauchy_mtm(const double (*A)[9], const double (*B)[9], int k, double *out) {
    double t[9];
    m3t_mul(A[0], B[k], out);
    for (int i = 1; i <= k; i++) {
        m3t_mul(A[i], B[k - i], t);
        for (int e = 0; e < 9; e++) out[e] += t[e];
    }
}

static void cauchy_cross(const double (*a)[3], const double (*b)[3], int k, double *out) {
    double t[3];
    v3_cross(a[0], b[k], out);
    for (int i = 1; i <= k; i++) { v3_cross(a[i], b[k - i], t); v3_add(out, t); }
}

/* R_i hat(w_(k-i)) summed: the coefficient k of R hat(Omega) (R' = R hat(Omega)) */
static void cauchy_rate(const double (*R)[9], const double (*w)[3], int k, double *out) {
    double H[9], t[9];
    for (int e = 0; e < 9; e++) out[e] = 0.0;
    for (int i = 0; i <= k; i++) {
        m3_hat(w[k - i], H);
        m3_mul(R[i], H, t);
        for (int e = 0; e < 9; e++) out[e] += t[e];
    }
}

/* -- the reference: reference_series(d) ------------------------------------------------------------- */
typedef struct {
    double x[NC][3], v[NC][3], a[NC][3], R[NC][9], Om[NC][3], dOm[NC][3];
} Reference;

static void reference_series(const double *d, Reference *ref) {
    static const double fact[] = {1.0, 1.0, 2.0, 6.0, 24.0};
    double X[5][3], W[4][3], rate[9];
    for (int i = 0; i < 3; i++) {
        for (int k = 0; k < 5; k++) X[k][i] = d[D_X + 3 * k + i] / fact[k];    /* Taylor.from_derivs */
        for (int k = 0; k < 4; k++) W[k][i] = d[D_OM + 3 * k + i] / fact[k];
        for (int k = 0; k < NC; k++) {
            double v1 = X[k + 2][i] * (k + 2);                                 /* V = X.d(), coefficient k + 1 */
            ref->x[k][i] = X[k][i];
            ref->v[k][i] = X[k + 1][i] * (k + 1);
            ref->a[k][i] = v1 * (k + 1);                                       /* V.d() */
            ref->Om[k][i] = W[k][i];
            ref->dOm[k][i] = W[k + 1][i] * (k + 1);
        }
    }
    for (int e = 0; e < 9; e++) ref->R[0][e] = d[D_R + e];                   /* rotation_series */
    for (int k = 0; k < ORDER; k++) {
        cauchy_rate((const double (*)[9])ref->R, (const double (*)[3])W, k, rate);
        for (int e = 0; e < 9; e++) ref->R[k + 1][e] = rate[e] / (k + 1);
    }
}

/* -- the law -------------------------------------------------------------------------------------- */
typedef struct {
    int n, measured;
    double mu_min, m_L, m_Q, L, g, k_x, k_v, k_R, k_Om, k_q, k_w;
    const double *J, *J_inv, *r, *P_pinv;
} Params;

static Params unpack(const double *par, int n) {
    Params p = {n, par[P_MEASURED] != 0.0, par[P_MU_MIN], par[P_M_L], par[P_M_Q], par[P_L], par[P_G],
                par[P_KX], par[P_KV], par[P_KR], par[P_KOM], par[P_KQ], par[P_KW],
                par + P_J, par + P_JINV, par + P_R, par + P_R + 3 * n};
    return p;
}

/* The load state along the closed loop and the allocation's series (LoadLaw.allocate). */
typedef struct {
    double x[NC][3], v[NC][3], R[NC][9], Om[NC][3];
    double RtRd[NC][9], Omd[NC][3], JOmd[NC][3], F[NC][3], M[NC][3];
    double e_x[3], e_v[3], e_R[3], e_Om[3];      /* coefficient 0, for the outputs */
} Flow;

/* series of n x 3 in work: coefficient k, cable j */
static inline double *row(double *a, int n, int k, int j) { return a + 3 * (k * n + j); }

/* Coefficient k of F~, M~ (cont2, cont3), the errors and nu = P_pinv [R^T F~; M~], mu~_j = R nu_j. */
static void allocate(const Params *p, const Reference *ref, Flow *f, int k, double *nu, double *mud) {
    int n = p->n;
    double e_x[3], e_v[3], t[3], D[9], e_R[3], e_Om[3], gyro[3], ff[3], w6[6];
    for (int i = 0; i < 3; i++) {
        e_x[i] = f->x[k][i] - ref->x[k][i];
        e_v[i] = f->v[k][i] - ref->v[k][i];
        t[i] = e_x[i] * -p->k_x - e_v[i] * p->k_v + ref->a[k][i];
    }
    if (k == 0) t[2] += p->g;                                   /* + g e3, on the value only */
    v3_scale(p->m_L, t, f->F[k]);

    cauchy_mtm((const double (*)[9])f->R, (const double (*)[9])ref->R, k, f->RtRd[k]);   /* R^T R_d */
    for (int a = 0; a < 3; a++)                                 /* E - E^T with E = R_d^T R = (R^T R_d)^T */
        for (int b = 0; b < 3; b++) D[3 * a + b] = f->RtRd[k][3 * b + a] - f->RtRd[k][3 * a + b];
    m3_vee(D, e_R);
    v3_scale(0.5, e_R, e_R);
    cauchy_mv((const double (*)[9])f->RtRd, (const double (*)[3])ref->Om, k, f->Omd[k]);
    v3_lin(1.0, f->Om[k], -1.0, f->Omd[k], e_Om);
    m3_vec(p->J, f->Omd[k], f->JOmd[k]);
    cauchy_cross((const double (*)[3])f->Omd, (const double (*)[3])f->JOmd, k, gyro);
    cauchy_mv((const double (*)[9])f->RtRd, (const double (*)[3])ref->dOm, k, t);
    m3_vec(p->J, t, ff);
    for (int i = 0; i < 3; i++)
        f->M[k][i] = e_R[i] * -p->k_R - e_Om[i] * p->k_Om + gyro[i] + ff[i];

    cauchy_mtv((const double (*)[9])f->R, (const double (*)[3])f->F, k, w6);
    v3_copy(f->M[k], w6 + 3);
    for (int r = 0; r < 3 * n; r++) {
        const double *P = p->P_pinv + 6 * r;
        double s = 0.0;
        for (int c = 0; c < 6; c++) s += P[c] * w6[c];
        nu[3 * (k * n) + r] = s;
    }
    for (int j = 0; j < n; j++) {                               /* mu~_j = sum_i R_i nu_(k-i),j */
        double *m = row(mud, n, k, j);
        m3_vec(f->R[0], row(nu, n, k, j), m);
        for (int i = 1; i <= k; i++) { m3_vec(f->R[i], row(nu, n, k - i, j), t); v3_add(m, t); }
    }
    if (k == 0) {
        v3_copy(e_x, f->e_x);
        v3_copy(e_v, f->e_v);
        v3_copy(e_R, f->e_R);
        v3_copy(e_Om, f->e_Om);
    }
}

/* Coefficient k of the closed-loop accelerations (LoadLaw.accelerations) when cable j pulls with
   mu_j = q_j q_j^T mu~_j, q the cables' series (order 1), and from them the load state's
   coefficient k + 1 (LoadLaw.flow: the rates v, a, R hat(Omega), dOmega, divided by k + 1). */
static void advance(const Params *p, Flow *f, int k, const double *q, double *mud, double *qm, double *mu) {
    int n = p->n;
    double a[3] = {0.0, 0.0, 0.0}, torque[3] = {0.0, 0.0, 0.0}, t[3], y[3], JOm[NC][3], gyro[3], rate[9];
    for (int j = 0; j < n; j++) {
        double s = 0.0, *m = row(mu, n, k, j);
        for (int c = 0; c < 3; c++) {                           /* dot(q, mu~): Cauchy per component, then summed */
            double pc = 0.0;
            for (int i = 0; i <= k; i++) pc += q[6 * j + 3 * i + c] * row(mud, n, k - i, j)[c];
            s += pc;
        }
        qm[k * n + j] = s;
        for (int c = 0; c < 3; c++) {                           /* q * dot(q, mu~) */
            double pc = 0.0;
            for (int i = 0; i <= k; i++) pc += q[6 * j + 3 * i + c] * qm[(k - i) * n + j];
            m[c] = pc;
        }
        v3_add(a, m);
        m3t_vec(f->R[0], row(mu, n, k, j), y);                  /* (R^T mu_j), coefficient k */
        for (int i = 1; i <= k; i++) { m3t_vec(f->R[i], row(mu, n, k - i, j), t); v3_add(y, t); }
        v3_cross(p->r + 3 * j, y, t);
        v3_add(torque, t);
    }
    for (int i = 0; i < 3; i++) a[i] /= p->m_L;
    if (k == 0) a[2] -= p->g;                                   /* - g e3, on the value only */
    for (int i = 0; i <= k; i++) m3_vec(p->J, f->Om[i], JOm[i]);
    cauchy_cross((const double (*)[3])f->Om, (const double (*)[3])JOm, k, gyro);
    v3_lin(1.0, torque, -1.0, gyro, t);
    m3_vec(p->J_inv, t, y);                                     /* dOmega, coefficient k */
    cauchy_rate((const double (*)[9])f->R, (const double (*)[3])f->Om, k, rate);
    for (int i = 0; i < 3; i++) {
        f->x[k + 1][i] = f->v[k][i] / (k + 1);
        f->v[k + 1][i] = a[i] / (k + 1);
        f->Om[k + 1][i] = y[i] / (k + 1);
    }
    for (int e = 0; e < 9; e++) f->R[k + 1][e] = rate[e] / (k + 1);
}

/* The cable outputs of LoadLaw.__call__ for cable j (desired_directions included), given mu~_j's
   series m[k] = coefficient k and the load acceleration dv, dOm used in a_j. */
static void cable(const Params *p, const double *s, const double *q, const double *w, const double *m0,
                  const double *m1, const double *m2, const double *dv, const double *dOm, double *out, int j) {
    int n3 = 3 * p->n;
    double mm[NC][3], nrm[NC] = {0.0, 0.0, 0.0}, qs[NC][3], r[3], y[3], t[3], aj[3];
    double *u = out + n3 * O_U + 3 * j, *qd = out + n3 * O_QD + 3 * j, *wd = out + n3 * O_WD + 3 * j;
    double *dwd = out + n3 * O_DWD + 3 * j, *mu = out + n3 * O_MU + 3 * j;
    double *e_q = out + n3 * O_EQ + 3 * j, *e_w = out + n3 * O_EW + 3 * j;
    /* desired_directions: a cable asked for less than MU_MIN keeps its direction */
    int idle = v3_norm(m0) < p->mu_min;
    for (int i = 0; i < 3; i++) {
        mm[0][i] = idle ? -q[i] : m0[i];
        mm[1][i] = idle ? 0.0 : m1[i];
        mm[2][i] = idle ? 0.0 : m2[i];
    }
    for (int c = 0; c < 3; c++) {                               /* dot(mm, mm), per component then summed */
        nrm[0] += mm[0][c] * mm[0][c];
        nrm[1] += mm[0][c] * mm[1][c] + mm[1][c] * mm[0][c];
        nrm[2] += mm[0][c] * mm[2][c] + mm[1][c] * mm[1][c] + mm[2][c] * mm[0][c];
    }
    double s0 = sqrt(nrm[0]), s1 = nrm[1] / (2.0 * s0), s2 = (nrm[2] - s1 * s1) / (2.0 * s0);   /* taylor.sqrt */
    for (int i = 0; i < 3; i++) {                               /* -mm / |mm| (Taylor division) */
        qs[0][i] = -mm[0][i] / s0;
        qs[1][i] = (-mm[1][i] - s1 * qs[0][i]) / s0;
        qs[2][i] = (-mm[2][i] - (s1 * qs[1][i] + s2 * qs[0][i])) / s0;
        qd[i] = qs[0][i];
        t[i] = qs[2][i] * 2.0;                                  /* ddq_d */
    }
    v3_cross(qd, qs[1], wd);
    v3_cross(qd, t, dwd);
    v3_scale(v3_dot(q, m0), q, mu);
    /* a_j = dv + g e3 + R (Omega x (Omega x r_j) + dOmega x r_j) */
    const double *rj = p->r + 3 * j;
    v3_cross2(s + I_OM, rj, r);
    v3_cross(dOm, rj, t);
    v3_add(r, t);
    m3_vec(s + I_R, r, y);
    for (int i = 0; i < 3; i++) aj[i] = (dv[i] + (i == 2 ? p->g : 0.0)) + y[i];
    double qa = v3_dot(q, aj), w2 = v3_dot(w, w), qwd = v3_dot(q, wd), mQL = p->m_Q * p->L;
    v3_cross(qd, q, e_q);
    v3_cross2(q, wd, t);
    v3_lin(1.0, w, 1.0, t, e_w);
    double dq[3], inner[3], perp[3], qqa[3];
    v3_cross(w, q, dq);
    v3_cross2(q, dwd, t);
    for (int i = 0; i < 3; i++) inner[i] = -p->k_q * e_q[i] - p->k_w * e_w[i] - qwd * dq[i] - t[i];
    v3_cross(q, inner, perp);
    v3_cross2(q, aj, qqa);
    for (int i = 0; i < 3; i++) {
        double par = mu[i] + mQL * w2 * q[i] + p->m_Q * qa * q[i];
        u[i] = par + (mQL * perp[i] - p->m_Q * qqa[i]);
    }
}

static int law(const double *par, const double *in, double *out, double *work) {
    int n = cables(par);
    if (!n) return LOAD_BAD_LAYOUT;
    Params p = unpack(par, n);
    Reference ref;
    Flow f;
    double *nu = work, *mud = work + 3 * NC * n, *mu = work + 6 * NC * n, *qm = work + 9 * NC * n;
    double *q = work + 10 * NC * n;                             /* q_j at q + 6j, dq_j at q + 6j + 3 */
    const double *d = in + I_CABLES + 6 * n;
    reference_series(d, &ref);
    v3_copy(in + I_X, f.x[0]);
    v3_copy(in + I_V, f.v[0]);
    for (int e = 0; e < 9; e++) f.R[0][e] = in[I_R + e];
    v3_copy(in + I_OM, f.Om[0]);
    for (int j = 0; j < n; j++) {                               /* q and dq = omega x q */
        v3_copy(in + I_CABLES + 6 * j, q + 6 * j);
        v3_cross(in + I_CABLES + 6 * j + 3, q + 6 * j, q + 6 * j + 3);
    }
    for (int k = 0; k < ORDER; k++) {                           /* LoadLaw.flow */
        allocate(&p, &ref, &f, k, nu, mud);
        advance(&p, &f, k, q, mud, qm, mu);
    }
    allocate(&p, &ref, &f, ORDER, nu, mud);
    const double *dv = p.measured ? in + I_A : f.v[1], *dOm = p.measured ? in + I_DOM : f.Om[1];
    for (int j = 0; j < n; j++) {
        const double *cab = in + I_CABLES + 6 * j;
        cable(&p, in, cab, cab + 3, row(mud, n, 0, j), row(mud, n, 1, j), row(mud, n, 2, j), dv, dOm, out, j);
        v3_copy(row(mud, n, 0, j), out + 3 * n * O_MUD + 3 * j);
    }
    double *o = out + 3 * n * O_CABLE_GROUPS;
    v3_copy(f.e_x, o + 3 * O_EX);
    v3_copy(f.e_v, o + 3 * O_EV);
    v3_copy(f.e_R, o + 3 * O_ER);
    v3_copy(f.e_Om, o + 3 * O_EOM);
    v3_copy(f.F[0], o + 3 * O_F);
    v3_copy(f.M[0], o + 3 * O_M);
    v3_copy(dv, o + 3 * O_A);
    v3_copy(dOm, o + 3 * O_DOM);
    return all_finite(out, out_size(n)) ? LOAD_OK : LOAD_OUTPUT_NOT_FINITE;
}

/* -- input checks (LoadController.inputs and input_problem) ------------------------------------------ */
static double det3(const double *M) {
    return M[0] * (M[4] * M[8] - M[5] * M[7]) - M[1] * (M[3] * M[8] - M[5] * M[6]) + M[2] * (M[3] * M[7] - M[4] * M[6]);
}

static int clearly_rotation(const double *R, double tol) {
    double G[9], err = 0.0;
    m3t_mul(R, R, G);
    for (int e = 0; e < 9; e++) {
        double d = fabs(G[e] - (e % 4 == 0 ? 1.0 : 0.0));
        if (d > err) err = d;
    }
    return err <= tol - MARGIN && det3(R) > 0.0;
}

static int clearly_unit(const double *q, double tol) { return fabs(v3_norm(q) - 1.0) <= tol - MARGIN; }

static int check(const double *par, const double *in) {
    int n = cables(par);
    if (!n) return LOAD_BAD_LAYOUT;
    if (!all_finite(in, in_size(n))) return LOAD_INPUT_NOT_FINITE;
    double tol = par[P_TOL];
    if (!clearly_rotation(in + I_R, tol) || !clearly_rotation(in + I_CABLES + 6 * n + D_R, tol))
        return LOAD_OFF_MANIFOLD;
    for (int j = 0; j < n; j++)
        if (!clearly_unit(in + I_CABLES + 6 * j, tol)) return LOAD_OFF_MANIFOLD;
    return LOAD_OK;
}

/* -- exported --------------------------------------------------------------------------------------- */
/* The block's evaluate: the checks, then the law; the outputs are written only if the checks pass. */
int load_evaluate(const double *par, const double *in, double *out, double *work) {
    int rc = check(par, in);
    return rc ? rc : law(par, in, out, work);
}

/* The law alone (inputs known finite; on their manifolds by the caller's judgement). */
int load_law(const double *par, const double *in, double *out, double *work) {
    return law(par, in, out, work);
}
