/* The load controller in closed loop with the reduced model and ideal thrust, in C: what
   components/control/ideal.py IdealLoop does in numpy, fast enough to run the paper's 40 s.

   Each RK4 stage evaluates the load law (load_law.c) on the stage's state and the Reference's
   trajectory (trajectory.c) at the stage's time, and the reduced
   model's dynamics on the thrusts it asks for: the continuous-time closed loop the paper's
   theorem is about (hold = 0). hold = 1 keeps the thrusts of the step's start over the step, as a
   sampled controller does. After each step the state goes back onto its manifolds.

   The plant is the PlantReduced model itself: its dynamics and its retraction are static
   functions of plant_reduced.c, so this file includes that file and is built with the model's
   sources and generated layout (components/control/paper_gains.py builds it). Parameters and the
   initial state come from the model's Reals (model_setup validates them with the model's
   messages), the law's gains from the caller, its other parameters from the plant's. Ideal thrust: the model reads a quadrotor's attitude only as f_j R_j e3, the force on
   its cable; a stage's copy of the state carries u_j there with f_j = 1, so the force is u_j to
   the bit, and the quadrotors' attitudes are not integrated. */
#include "plant_reduced.c"

#include <stddef.h>
#include <stdlib.h>

#include "load_law.h"
#include "trajectory.h"

/* the load's and the cables' coordinates, ReducedCoords' leading part: what the loop integrates */
enum { NL = offsetof(ReducedCoords, R_Q) / sizeof(double) };

enum { LOOP_OK = 0, LOOP_BAD_PARAMETERS = 1, LOOP_LAW_FAILED = 3, LOOP_DIVERGED = 4, LOOP_OUT_OF_MEMORY = 5 };

typedef struct {
    Model m;                        /* the PlantReduced model, set up */
    LoadParams law;
    TrajectoryParams ref;
} Loop;

/* The load law's thrusts u for the state y at time t; y's load and cable part only */
static int thrusts(const Loop *L, const ReducedCoords *y, double t, double u[QL_N][3]) {
    LoadMeasured s;                 /* a, dOmega: unread for accel_source = "model" */
    RefSignals d;
    LoadOutputs out;
    memset(&s, 0, sizeof s);
    v3_copy(y->x_L, s.x);
    v3_copy(y->v_L, s.v);
    QL_COPY(s.R, y->R_L);
    v3_copy(y->Omega_L, s.Omega);
    for (int j = 0; j < N; j++) {
        v3_copy(y->q[j], s.q[j]);
        v3_copy(y->omega[j], s.omega[j]);
    }
    trajectory_evaluate(&L->ref, t, &d);
    if (load_law(&L->law, &s, &d, &out) != LOAD_OK) return 0;
    memcpy(u, out.u, sizeof out.u);
    return 1;
}

/* dy/dt of the load and cable coordinates under thrusts u, into k's load and cable part; y's and
   k's quadrotor parts are not read */
static void rates(Loop *L, const ReducedVector *y, const double u[QL_N][3], ReducedVector *k) {
    static const double zero[N][3] = {{0.0}};
    ReducedVector full = L->m.st.s; /* the quadrotors as set up: never integrated */
    double T[N], f[N];
    memcpy(full.v, y->v, NL * sizeof(double));
    for (int j = 0; j < N; j++) {
        f[j] = 1.0;
        for (int i = 0; i < 3; i++) full.c.R_Q[j][3 * i + 2] = u[j][i];
    }
    Drive drive = {f, zero, zero[0], zero[0]};
    derivative(&L->m.st.p, &full.c, &drive, &k->c, T);
}

/* One RK4 step from t (IdealLoop.step), then the retraction; 0 if the law failed */
static int step(Loop *L, ReducedVector *s, double t, double h, int hold) {
    ReducedVector k[4], y;
    double u[QL_N][3];
    static const double c[4] = {0.0, 0.5, 0.5, 1.0};
    for (int stage = 0; stage < 4; stage++) {
        for (int i = 0; i < NL; i++) y.v[i] = stage ? s->v[i] + c[stage] * h * k[stage - 1].v[i] : s->v[i];
        if ((!hold || stage == 0) && !thrusts(L, &y.c, t + c[stage] * h, u)) return 0;
        rates(L, &y, (const double (*)[3])u, &k[stage]);
    }
    double w = h / 6.0;
    for (int i = 0; i < NL; i++) s->v[i] = s->v[i] + w * (k[0].v[i] + 2.0 * k[1].v[i] + 2.0 * k[2].v[i] + k[3].v[i]);
    return 1;
}

/* e_x = x - x_d at time t */
static void position_error(const Loop *L, const ReducedCoords *s, double t, double *e) {
    RefSignals d;
    trajectory_evaluate(&L->ref, t, &d);
    for (int i = 0; i < 3; i++) e[i] = s->x_L[i] - d.x[i];
}

static int run(Loop *L, double t0, double h, long steps, int hold, double *e_x, char *message) {
    ReducedVector s = L->m.st.s;
    for (long k = 0; k < steps; k++) {
        double t = t0 + (double)k * h;
        position_error(L, &s.c, t, e_x + 3 * k);
        if (!step(L, &s, t, h, hold)) {
            snprintf(message, QL_MESSAGE_MAX, "the load law failed at t = %.6g s (state or thrust not finite)", t);
            return LOOP_LAW_FAILED;
        }
        if (!all_finite(s.v, NL) || retract(&L->m, &s.c, t + h) != QL_OK) {
            snprintf(message, QL_MESSAGE_MAX, "the closed loop diverged in the step from t = %.6g s: %s", t,
                     all_finite(s.v, NL) ? "the load's attitude can no longer be brought back onto SO(3)"
                                         : "the state is no longer finite");
            return LOOP_DIVERGED;
        }
    }
    position_error(L, &s.c, t0 + (double)steps * h, e_x + 3 * steps);
    return LOOP_OK;
}

/* The law's parameters beside its gains (set): the plant's, equal to the LoadController's defaults */
static int law_params(Loop *L) {
    const Reals *r = &L->m.r;
    LoadParams *p = &L->law;
    p->measured = 0;
    p->m_L = r->m_L;
    p->m_Q = r->m_Q;
    p->L = r->L;
    p->g = r->g;
    QL_COPY(p->r, r->attach_r);
    return load_params(p, r->J_L);
}

/* reals: the PlantReduced model's Reals (parameters, initial state); k_*: the load law's gains; the
   loop runs `steps` steps of h from t0 (hold: the thrusts held over each); e_x: (steps + 1) x 3, e_x
   at t0 + k h. The Reference is the paper's trajectory, heading along its tangent (its defaults).
   Returns a LOOP_* code, with what went wrong in message (QL_MESSAGE_MAX bytes) when it is not 0. */
QL_EXPORT int ideal_loop_run(const double *reals, double k_x, double k_v, double k_R, double k_Omega, double k_q,
                          double k_omega, double t0, double h, long steps, int hold, double *e_x, char *message) {
    Loop *L = calloc(1, sizeof *L);
    if (!L) return LOOP_OUT_OF_MEMORY;
    L->law = (LoadParams){.k_x = k_x, .k_v = k_v, .k_R = k_R, .k_Omega = k_Omega, .k_q = k_q, .k_omega = k_omega};
    memcpy(&L->m.r, reals, sizeof L->m.r);
    for (int vr = 0; vr < N_VARIABLES; vr++) {  /* the Strings' start values (the Reals are given) */
        const QlVariable *v = &QL_VARIABLES[vr];
        if (v->type == QL_STRING)
            snprintf(((char (*)[QL_STRING_MAX])&L->m.s)[v->slot], QL_STRING_MAX, "%s", v->start_string);
    }
    L->m.clock = t0;
    L->ref = (TrajectoryParams){.kind = TRAJ_PAPER, .tangent = 1, .speed = 1.0, .radius = 1.0, .center = {0.0, 0.0, 5.0}};
    int rc = LOOP_OK;
    if (model_setup(&L->m) != QL_OK) {
        snprintf(message, QL_MESSAGE_MAX, "%s", L->m.message);
        rc = LOOP_BAD_PARAMETERS;
    } else if (law_params(L) != LOAD_OK) {
        snprintf(message, QL_MESSAGE_MAX, "J_L passed its checks but is singular");
        rc = LOOP_BAD_PARAMETERS;
    } else {
        rc = run(L, t0, h, steps, hold, e_x, message);
    }
    free(L);
    return rc;
}
