/* ql_state_problem (instance.h): what a restored FMU state must be before any of it is used. A state
   comes back as bytes a host hands over (fmi2DeSerializeFMUstate), and its header (magic, size, GUID)
   is public, so every field behind it is checked here as untrusted input. */
#include "instance.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

const char *const QL_MODE_NAMES[N_MODES] = {"instantiated", "initialization mode", "step mode", "terminated", "error"};

typedef struct {
    char *why;
    size_t size;
    int found;
} Problems;

static int note(Problems *p, const char *fmt, ...) QL_PRINTF_LIKE(2, 3);
static int note(Problems *p, const char *fmt, ...) {
    if (p->found++) return 1;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->why, p->size, fmt, ap);
    va_end(ap);
    return 1;
}

static void parameter_problem(void *ctx, const char *name, const char *text) {
    note(ctx, "parameter '%s': %s", name, text);
}

static void state_problem(void *ctx, const char *name, const char *text) { note(ctx, "%s: %s", name, text); }

static int flag(Problems *p, const char *name, long long x) {
    return x == 0 || x == 1 ? 0 : note(p, "%s: %lld; a flag is 0 or 1", name, x);
}

static int finite_time(Problems *p, const char *name, double x) {
    return isfinite(x) ? 0 : note(p, "%s: not a finite time", name);
}

static int flow_problem(Problems *p, const Flow *f, const Model *m) {
    if (f->mode >= N_MODES) return note(p, "mode: %lu; a state's mode is 0 to %d", (unsigned long)f->mode, N_MODES - 1);
    if (f->unused_) return note(p, "unused_: %ld; it is 0", (long)f->unused_);
    int bad = flag(p, "failed", f->failed) + flag(p, "stale", f->stale);
    bad += finite_time(p, "start_time", f->start_time) + finite_time(p, "clock", m->clock);
    bad += flag(p, "initialized", m->initialized) + flag(p, "stepped", m->stepped);
    bad += flag(p, "told_not_yet", m->told_not_yet);
    if (bad) return bad;
    /* set-up makes a model initialised and the instance in step mode, which it leaves only to terminate;
       an error may come before set-up or after it */
    int want = f->mode == MODE_STEP || f->mode == MODE_TERMINATED ? 1 : f->mode == MODE_ERROR ? m->initialized : 0;
    if (m->initialized != want) return note(p, "initialized: %d in %s", m->initialized, QL_MODE_NAMES[f->mode]);
    if (m->stepped && !m->initialized) return note(p, "stepped: 1 in a model not initialised");
    return 0;
}

#define BOOLEANS(m) ((const int *)&(m)->b)
#define STRINGS(m) ((const char (*)[QL_STRING_MAX])&(m)->s)

/* Booleans 0 or 1 and Strings terminated, as a set stores them; Reals and Integers may be anything
   a host may set (parameters are judged by model_validate, inputs by the step that reads them) */
static int values_problem(Problems *p, const Model *m) {
    for (int vr = 0; vr < N_VARIABLES; vr++) {
        const QlVariable *v = &QL_VARIABLES[vr];
        if (v->type == QL_BOOLEAN && flag(p, v->name, BOOLEANS(m)[v->slot])) return 1;
        if (v->type == QL_STRING && !memchr(STRINGS(m)[v->slot], '\0', QL_STRING_MAX))
            return note(p, "%s: not a terminated string of at most %d bytes", v->name, QL_STRING_MAX - 1);
    }
    return 0;
}

QlStatus ql_check_outputs(Model *m, double t) {
    const double *reals = QL_REALS(m);
    for (int k = 0; k < N_OUTPUT_REALS; k++) {
        double value = reals[QL_OUTPUT_REALS[k]];
        if (isfinite(value)) continue;
        char x[QL_REPR_MAX], b[QL_REPR_MAX];
        return ql_fail(m, QL_NUMERICAL_ERROR, "%s: output %s is %s at t = %s", MODEL_IDENTIFIER,
                       ql_variable_of_real(QL_OUTPUT_REALS[k])->name, ql_repr(value, x), ql_repr(t, b));
    }
    return QL_OK;
}

int ql_state_problem(const Flow *f, const Model *m, char *why, size_t size) {
    Problems p = {why, size, 0};
    if (flow_problem(&p, f, m) || values_problem(&p, m)) return 1;
    if (!m->initialized) return 0;      /* set-up has not judged the parameters yet, and will */
    if (model_validate(m, parameter_problem, &p)) return 1;
    return model_validate_state(m, state_problem, &p) ? 1 : 0;
}
