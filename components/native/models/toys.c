/* The toy blocks of components/toys.py in C: closed-form answers that test the FMI layer apart from
   the physics. One file for the three; the build defines which one (TOY_INTEGRATOR, TOY_GAIN,
   TOY_FAULTY) with the layout of that model. */
#include <limits.h>
#include <math.h>
#include <stdio.h>

#include "model.h"

/* Block.param_vector: finite Reals, named */
static int check_finite(QlProblemFn problem, void *ctx, const char *name, double x) {
    if (isfinite(x)) return 0;
    char text[64], buf[QL_REPR_MAX];
    snprintf(text, sizeof text, "must be a finite number, got %s", ql_repr(x, buf));
    problem(ctx, name, text);
    return 1;
}

static void first_problem(void *ctx, const char *name, const char *text) {
    Model *m = ctx;
    if (m->message[0] == '\0') ql_parameter_error(m, name, "%s", text);
}

QlStatus model_setup(Model *m) {
    m->message[0] = '\0';
    if (model_validate(m, first_problem, m)) return QL_ERROR;
#if defined(TOY_INTEGRATOR)
    m->r.x = m->r.x0;
    m->i.steps = 0;
#elif defined(TOY_GAIN)
    model_evaluate(m);
#else
    m->r.time = m->clock;
#endif
    return QL_OK;
}

QlStatus model_step(Model *m, double t, double h) {
#if defined(TOY_INTEGRATOR)
    (void)t;
    if (m->i.steps == INT_MAX) return ql_fail(m, QL_RUNTIME_ERROR, "ToyIntegrator: steps would pass %d", INT_MAX);
    m->r.x += m->r.gain * m->r.u * h;
    m->i.steps += 1;
#elif defined(TOY_GAIN)
    (void)t; (void)h;
    model_evaluate(m);
#else
    if (t >= m->r.fail_time) {
        char buf[QL_REPR_MAX];
        return ql_fail(m, QL_RUNTIME_ERROR, "%s at t = %s", m->s.message, ql_repr(t, buf));
    }
    m->r.time = t + h;
#endif
    return QL_OK;
}

int model_validate(const Model *m, QlProblemFn problem, void *ctx) {
#if defined(TOY_INTEGRATOR)
    return check_finite(problem, ctx, "x0", m->r.x0) + check_finite(problem, ctx, "gain", m->r.gain);
#elif defined(TOY_GAIN)
    return check_finite(problem, ctx, "k", m->r.k);
#else
    return check_finite(problem, ctx, "fail_time", m->r.fail_time);
#endif
}

QlStatus model_evaluate(Model *m) {
#if defined(TOY_GAIN)
    m->r.y = m->b.enabled ? m->r.k * m->r.u : 0.0;
#else
    (void)m;
#endif
    return QL_OK;
}

/* nothing but values: ToyIntegrator's step count is an output, which any value may hold */
int model_validate_state(const Model *m, QlProblemFn problem, void *ctx) {
    (void)m, (void)problem, (void)ctx;
    return 0;
}

QlStatus model_restored(Model *m) { (void)m; return QL_OK; }

void model_free(Model *m) { (void)m; }
