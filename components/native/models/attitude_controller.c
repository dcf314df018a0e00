/* The AttitudeController (components/control/attitude.py) as a complete C model around its kernel
   components/native/attitude.c: the parameter checks with AttitudeParams' wording (J_Q with the
   plant's), the kernel's buffers as attitude_native.py builds them, the clock and sample rule of
   evaluate, and the attitude input that is not a rotation yet (Block.not_yet_valid). */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "model.h"
#include "model_common.h"
#include "plant_params.h"
#include "py_text.h"
#include "vec3.h"

int attitude_layout(double *sizes);
int attitude_step(const double *p, double *state, const double *in, double *out);
int attitude_law(const double *p, const double *state, const double *in, double *out);
int attitude_at_desired(const double *p, const double *state, const double *in, double *out);

enum { ATT_OK, ATT_NONFINITE, ATT_OFF_MANIFOLD };           /* attitude_step's answers */
enum { N_INPUTS = 16, N_OUT = 13 };                         /* clock, u, quad.R, quad.Omega; the outputs */
enum { P_RTOL = 8, P_PTOL, P_B1, P_J = P_B1 + 3 };          /* after the eight gains and limits */
enum { M_B3 = 17 };

#define MANIFOLD_TOL 1e-6        /* components/manifold.py: how far quad.R may be from a rotation */
/* the kernel flags quad.R a little inside MANIFOLD_TOL and rotation_problem decides exactly
   (attitude_native.py's ROTATION_FLAG_TOL: its sums of products and ours may round apart) */
#define ROTATION_FLAG_TOL (MANIFOLD_TOL - 1e-12)
#define PARALLEL_TOL 1e-6        /* attitude.py: |b3 x b1| below this gives no b2 */

static const char FALLBACK[] = "the outputs are those for the quadrotor at its desired attitude, not turning,";

/* attitude.py PARAM_DOC's order, the kernel's too; the first three must be > 0, the others >= 0 */
static const char *const SCALARS[] = {"k_R", "k_Omega", "eps", "tau_d", "f_min", "f_max", "M_max", "u_min"};
enum { N_SCALARS = 8, N_GAINS = 3 };

static void scalars(const Model *m, double x[N_SCALARS]) {
    for (int k = 0; k < N_SCALARS; k++) x[k] = QL_REALS(m)[ql_variable_named(SCALARS[k])->slot];
}

/* -- parameters ---------------------------------------------------------------------------------- */

/* J_Q: Block.param_vector's finiteness, element by element, then the plant's inertia check */
static int check_J(const Model *m, QlProblemFn problem, void *ctx) {
    int bad = 0;
    char name[16];
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) {
            snprintf(name, sizeof name, "J_Q[%d,%d]", i + 1, k + 1);
            bad += ql_check_finite(problem, ctx, name, m->r.J_Q[i][k]);
        }
    return bad ? bad : ql_check_inertia(problem, ctx, "J_Q", m->r.J_Q);
}

static int check_range(QlProblemFn problem, void *ctx, const char *name, double x, int zero_ok) {
    if (!isfinite(x) || (zero_ok ? x >= 0 : x > 0)) return 0;     /* not finite: said by param_vector */
    char text[128], b[QL_REPR_MAX];
    snprintf(text, sizeof text, "must be finite and %s 0, got %s", zero_ok ? ">=" : ">", ql_repr(x, b));
    problem(ctx, name, text);
    return 1;
}

/* AttitudeParams.__post_init__ after param_vector: gains > 0, limits >= 0, f_max above f_min, b1 not 0 */
static int check_scalars(const Model *m, QlProblemFn problem, void *ctx) {
    double x[N_SCALARS], f_min = m->r.f_min, f_max = m->r.f_max;
    int bad = 0;
    scalars(m, x);
    for (int k = 0; k < N_SCALARS; k++) bad += ql_check_finite(problem, ctx, SCALARS[k], x[k]);
    char name[8];
    for (int i = 0; i < 3; i++) {
        snprintf(name, sizeof name, "b1[%d]", i + 1);
        bad += ql_check_finite(problem, ctx, name, m->r.b1[i]);
    }
    for (int k = 0; k < N_SCALARS; k++) bad += check_range(problem, ctx, SCALARS[k], x[k], k >= N_GAINS);
    if (isfinite(f_min) && isfinite(f_max) && f_max > 0 && f_max <= f_min) {
        char text[160], a[QL_REPR_MAX], b[QL_REPR_MAX];
        snprintf(text, sizeof text, "must be > f_min = %s N (or 0: no limit), got %s", ql_repr(f_min, a),
                 ql_repr(f_max, b));
        problem(ctx, "f_max", text);
        bad++;
    }
    const double *b1 = m->r.b1;
    if (isfinite(b1[0]) && isfinite(b1[1]) && isfinite(b1[2]) && !(v3_norm(b1) > 0)) {
        problem(ctx, "b1", "the heading direction must be a non-zero vector");
        bad++;
    }
    return bad;
}

int model_validate(const Model *m, QlProblemFn problem, void *ctx) {
    int bad = check_J(m, problem, ctx);
    bad += check_scalars(m, problem, ctx);
    return bad + ql_check_kernel(problem, ctx, m->s.kernel);
}

/* attitude_native.py AttitudeKernel's params: the scalars, the tolerances, b1 / |b1|, and J_Q as
   PlantParams returns it, 0.5 (J + J^T) */
static void build_params(Model *m) {
    double *p = m->st.params, *b1 = m->r.b1, n = v3_norm(b1);
    scalars(m, p);
    p[P_RTOL] = ROTATION_FLAG_TOL;
    p[P_PTOL] = PARALLEL_TOL;
    for (int i = 0; i < 3; i++) p[P_B1 + i] = b1[i] / n;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) p[P_J + 3 * i + k] = 0.5 * (m->r.J_Q[i][k] + m->r.J_Q[k][i]);
}

/* -- the attitude input -------------------------------------------------------------------------- */

/* numpy.linalg.det as numpy computes it on this platform: LU with partial pivoting in OpenBLAS's
   column-by-column order, then sign * exp(sum log |u_ii|); 0 on a zero pivot */
static double numpy_det(const double *R) {
    double a[3][3], sign = 1.0, logdet = 0.0;
    memcpy(a, R, sizeof a);
    for (int j = 0; j < 3; j++) {
        for (int i = 0; i < 3; i++) {
            double s = 0.0;
            for (int k = 0; k < (i < j ? i : j); k++) s += a[i][k] * a[k][j];
            a[i][j] -= s;
        }
        int p = j;
        for (int i = j + 1; i < 3; i++) if (fabs(a[i][j]) > fabs(a[p][j])) p = i;
        if (a[p][j] == 0.0) return 0.0;
        if (p != j) {
            double row[3];
            memcpy(row, a[p], sizeof row);
            memcpy(a[p], a[j], sizeof row);
            memcpy(a[j], row, sizeof row);
            sign = -sign;
        }
        double r = 1.0 / a[j][j];
        for (int i = j + 1; i < 3; i++) a[i][j] *= r;
    }
    for (int i = 0; i < 3; i++) {
        if (a[i][i] < 0) sign = -sign;
        logdet += log(fabs(a[i][i]));
    }
    return sign * exp(logdet);
}

/* manifold.py orthonormality_error: max |R^T R - I| */
static double orthonormality_error(const double *R) {
    double err = 0.0;
    for (int i = 0; i < 3; i++)
        for (int k = 0; k < 3; k++) {
            double g = R[i] * R[k] + R[3 + i] * R[3 + k] + R[6 + i] * R[6 + k];
            err = fmax(err, fabs(g - (i == k)));
        }
    return err;
}

/* AttitudeController.attitude_not_yet_valid's problem: manifold_problem("quad.R", R, "R") and the
   time, or NULL if R is a rotation */
static const char *rotation_problem(const double *R, double t, char *text, size_t size) {
    double err = orthonormality_error(R), det = numpy_det(R);
    if (err <= MANIFOLD_TOL && det > 0) return NULL;
    char a[QL_REPR_MAX], b[QL_REPR_MAX], c[QL_REPR_MAX];
    snprintf(text, size, "quad.R is not a rotation (max |R^T R - I| = %s, det = %s) (t = %s s)", ql_g(err, 3, a),
             ql_g(det, 3, b), ql_g(t, 6, c));
    return text;
}

/* -- evaluate ------------------------------------------------------------------------------------ */

static void publish(Model *m, const double *out) {
    m->r.quad_f = out[0];
    memcpy(m->r.quad_M, out + 1, sizeof m->r.quad_M);
    memcpy(m->r.e_R, out + 4, sizeof m->r.e_R);
    memcpy(m->r.e_Omega, out + 7, sizeof m->r.e_Omega);
    memcpy(m->r.b3_d, out + 10, sizeof m->r.b3_d);
}

/* AttitudeController.evaluate_native at the model's clock: one kernel call unless quad.R is flagged */
static QlStatus evaluate(Model *m) {
    double in[N_INPUTS], out[N_OUT], t = m->st.clock;
    in[0] = t;
    memcpy(in + 1, m->r.u, sizeof m->r.u);
    memcpy(in + 4, m->r.quad_R, sizeof m->r.quad_R);
    memcpy(in + 13, m->r.quad_Omega, sizeof m->r.quad_Omega);
    int code = attitude_step(m->st.params, m->st.memory, in, out);
    char text[256], b[QL_REPR_MAX];
    if (code == ATT_NONFINITE)
        return ql_fail(m, QL_NUMERICAL_ERROR, "AttitudeController: non-finite input at t = %s s", ql_g(t, 6, b));
    if (code == ATT_OFF_MANIFOLD) {
        int fallback = ql_not_yet_valid(m, rotation_problem(in + 4, t, text, sizeof text), FALLBACK);
        if (fallback < 0) return QL_DISCARD;
        (fallback ? attitude_at_desired : attitude_law)(m->st.params, m->st.memory, in, out);
    }
    publish(m, out);
    return QL_OK;
}

QlStatus model_setup(Model *m) {
    if (ql_validate_first(m) != QL_OK) return QL_ERROR;
    double sizes[4];
    attitude_layout(sizes);
    if (sizes[0] != ATT_N_PARAMS || sizes[1] != 2 * ATT_N_MEMORY || sizes[2] != N_INPUTS || sizes[3] != N_OUT)
        return ql_fail(m, QL_RUNTIME_ERROR, "AttitudeController: attitude.c's buffers are not the layout this model "
                       "was written for");
    build_params(m);
    /* AttitudeLaw.initial_memory, twice: no sample yet (samples = 0), the thrust axis e3 */
    memset(m->st.memory, 0, sizeof m->st.memory);
    m->st.memory[M_B3 + 2] = m->st.memory[ATT_N_MEMORY + M_B3 + 2] = 1.0;
    m->st.clock = m->clock;
    return evaluate(m);
}

/* do_step: the inputs of t + h sampled at t + h (a Gauss-Seidel master gives them) */
QlStatus model_step(Model *m, double t, double h) {
    m->st.clock = t + h;
    return evaluate(m);
}

QlStatus model_evaluate(Model *m) { return evaluate(m); }

QlStatus model_restored(Model *m) {
    (void)m;        /* everything lives in st */
    return QL_OK;
}

void model_free(Model *m) { (void)m; }
