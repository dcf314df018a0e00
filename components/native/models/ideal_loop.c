/* The load controller in closed loop with the reduced model and ideal thrust, in C: what
   components/control/ideal.py IdealLoop does in numpy, fast enough to run the paper's 40 s.

   Each RK4 stage evaluates the load law (components/native/load.c) on the stage's state and the
   Reference's trajectory (components/native/reference.c) at the stage's time, and the reduced
   model's dynamics on the thrusts it asks for: the continuous-time closed loop the paper's
   theorem is about (hold = 0). hold = 1 keeps the thrusts of the step's start over the step, as a
   sampled controller does. After each step the state goes back onto its manifolds.

   The plant is the PlantReduced model itself: its dynamics and its retraction are static
   functions of plant_reduced.c, so this file includes that file and is built with the model's
   sources and generated layout (components/control/paper_gains.py builds it). Parameters and the
   initial state come from the model's Reals (model_setup validates them with the model's
   messages). Ideal thrust: the model reads a quadrotor's attitude only as f_j R_j e3, the force on
   its cable; a stage's copy of the state carries u_j there with f_j = 1, so the force is u_j to
   the bit, and the quadrotors' attitudes are not integrated. */
#include "plant_reduced.c"

#include <stdlib.h>

#define EXPORT __attribute__((visibility("default")))
#define NL PR_R_Q                   /* the load's and the cables' coordinates: what the loop integrates */
#define LAW_STATE 24                /* load.c's inputs before the cables: x, v, R, Omega, a, dOmega */
#define REF_SIZE 36                 /* the Reference's outputs, load.c's last inputs */

int load_sizes(const double *par, double *sizes);
int load_law(const double *par, const double *in, double *out, double *work);
int reference_evaluate(const double *p, const double *t, double *out);

enum { LOOP_OK = 0, LOOP_BAD_PARAMETERS = 1, LOOP_BAD_LAYOUT = 2, LOOP_LAW_FAILED = 3, LOOP_DIVERGED = 4,
       LOOP_OUT_OF_MEMORY = 5 };

typedef struct {
    Model m;                        /* the PlantReduced model, set up */
    const double *law_par, *ref_par;
    double *in, *out, *work;        /* load.c's buffers */
    double quads[PR_NX - NL];       /* the quadrotors' coordinates, as set up: never integrated */
} Loop;

/* The load law's thrusts u (n x 3) for the state y at time t; y's load and cable part only */
static int thrusts(Loop *L, const double *y, double t, double *u) {
    double *in = L->in;
    memset(in, 0, LAW_STATE * sizeof(double));  /* a, dOmega: unread for accel_source = "model" */
    memcpy(in, y + PR_X_L, 6 * sizeof(double));
    memcpy(in + 6, y + PR_R_L, 12 * sizeof(double));
    for (int j = 0; j < N; j++) {
        v3_copy(y + PR_Q + 3 * j, in + LAW_STATE + 6 * j);
        v3_copy(y + PR_W + 3 * j, in + LAW_STATE + 6 * j + 3);
    }
    reference_evaluate(L->ref_par, &t, in + LAW_STATE + 6 * N);
    if (load_law(L->law_par, in, L->out, L->work) != 0) return 0;
    memcpy(u, L->out, 3 * N * sizeof(double));   /* u is load.c's first output group */
    return all_finite(u, 3 * N);
}

/* dy/dt of the load and cable coordinates under thrusts u */
static void rates(Loop *L, const double *y, const double *u, double *k) {
    static const double zero[3 * N] = {0.0};
    double full[PR_NX], d[PR_NX], T[N], f[N];
    memcpy(full, y, NL * sizeof(double));
    memcpy(full + NL, L->quads, sizeof L->quads);
    for (int j = 0; j < N; j++) {
        f[j] = 1.0;
        for (int i = 0; i < 3; i++) full[PR_R_Q + 9 * j + 3 * i + 2] = u[3 * j + i];
    }
    Drive drive = {f, zero, zero, zero};
    derivative(&L->m.st.p, full, &drive, d, T);
    memcpy(k, d, NL * sizeof(double));
}

/* One RK4 step from t (IdealLoop.step), then the retraction; 0 if the law failed */
static int step(Loop *L, double *s, double t, double h, int hold) {
    double k[4][NL], y[NL], u[3 * N];
    static const double c[4] = {0.0, 0.5, 0.5, 1.0};
    for (int stage = 0; stage < 4; stage++) {
        for (int i = 0; i < NL; i++) y[i] = stage ? s[i] + c[stage] * h * k[stage - 1][i] : s[i];
        if ((!hold || stage == 0) && !thrusts(L, y, t + c[stage] * h, u)) return 0;
        rates(L, y, u, k[stage]);
    }
    double w = h / 6.0;
    for (int i = 0; i < NL; i++) s[i] = s[i] + w * (k[0][i] + 2.0 * k[1][i] + 2.0 * k[2][i] + k[3][i]);
    return 1;
}

/* e_x = x - x_d at time t */
static void position_error(Loop *L, const double *s, double t, double *e) {
    double ref[REF_SIZE];
    reference_evaluate(L->ref_par, &t, ref);
    for (int i = 0; i < 3; i++) e[i] = s[PR_X_L + i] - ref[i];
}

static int run(Loop *L, const double *opts, double *e_x, char *message) {
    double t0 = opts[0], h = opts[1], s[PR_NX];
    long steps = (long)opts[2];
    int hold = opts[3] != 0.0;
    memcpy(s, L->m.st.s, sizeof s);
    for (long k = 0; k < steps; k++) {
        double t = t0 + (double)k * h;
        position_error(L, s, t, e_x + 3 * k);
        if (!step(L, s, t, h, hold)) {
            snprintf(message, QL_MESSAGE_MAX, "the load law failed at t = %.6g s (state or thrust not finite)", t);
            return LOOP_LAW_FAILED;
        }
        if (!all_finite(s, NL) || retract(&L->m, s, t + h) != QL_OK) {
            snprintf(message, QL_MESSAGE_MAX, "the closed loop diverged in the step from t = %.6g s: %s", t,
                     all_finite(s, NL) ? "the load's attitude can no longer be brought back onto SO(3)"
                                       : "the state is no longer finite");
            return LOOP_DIVERGED;
        }
    }
    position_error(L, s, t0 + (double)steps * h, e_x + 3 * steps);
    return LOOP_OK;
}

/* reals: the PlantReduced model's Reals (parameters, initial state); law_par: load.c's parameter
   vector; ref_par: reference.c's; opts: {t0, h, steps, hold}; e_x: (steps + 1) x 3, e_x at t0 + k h.
   Returns a LOOP_* code, with what went wrong in message (QL_MESSAGE_MAX bytes) when it is not 0. */
EXPORT int ideal_loop_run(const double *reals, const double *law_par, const double *ref_par, const double *opts,
                          double *e_x, char *message) {
    Loop *L = calloc(1, sizeof *L);
    double sizes[4];
    if (!L) return LOOP_OUT_OF_MEMORY;
    memcpy(&L->m.r, reals, sizeof L->m.r);
    for (int vr = 0; vr < N_VARIABLES; vr++) {  /* the Strings' start values (the Reals are given) */
        const QlVariable *v = &QL_VARIABLES[vr];
        if (v->type == QL_STRING)
            snprintf(((char (*)[QL_STRING_MAX])&L->m.s)[v->slot], QL_STRING_MAX, "%s", v->start_string);
    }
    L->m.clock = opts[0];
    int rc = LOOP_OK;
    if (model_setup(&L->m) != QL_OK) {
        snprintf(message, QL_MESSAGE_MAX, "%s", L->m.message);
        rc = LOOP_BAD_PARAMETERS;
    } else if (load_sizes(law_par, sizes) != 0 || (int)sizes[1] != LAW_STATE + 6 * N + REF_SIZE) {
        snprintf(message, QL_MESSAGE_MAX, "load.c's layout is not for %d cables", N);
        rc = LOOP_BAD_LAYOUT;
    } else {
        L->law_par = law_par;
        L->ref_par = ref_par;
        L->in = calloc((size_t)(sizes[1] + sizes[2] + sizes[3]), sizeof(double));
        if (!L->in) rc = LOOP_OUT_OF_MEMORY;
        else {
            L->out = L->in + (size_t)sizes[1];
            L->work = L->out + (size_t)sizes[2];
            memcpy(L->quads, L->m.st.s + NL, sizeof L->quads);
            rc = run(L, opts, e_x, message);
        }
    }
    free(L->in);
    free(L);
    return rc;
}
