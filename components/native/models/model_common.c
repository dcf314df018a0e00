/* What several models share beyond model_support.c and py_text.c (model_common.h says what each helper is). */
#include "model_common.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#include "py_text.h"

/* -- String parameters -------------------------------------------------------------------------- */

int ql_check_choice(QlProblemFn problem, void *ctx, const char *name, const char *what, const char *value,
                    const char *const *allowed) {
    int k = ql_choice(value, allowed);
    if (k >= 0) return k;
    char repr[QL_MESSAGE_MAX - 600], names[512], text[QL_MESSAGE_MAX];
    snprintf(text, sizeof text, "unknown %s%s; allowed: %s", what, ql_repr_str(value, strlen(value), repr, sizeof repr),
             ql_join(allowed, names, sizeof names));
    problem(ctx, name, text);
    return -1;
}

static void first_problem(void *ctx, const char *name, const char *text) {
    Model *m = ctx;
    if (m->message[0] == '\0') ql_parameter_error(m, name, "%s", text);
}

QlStatus ql_validate_first(Model *m) {
    m->message[0] = '\0';
    return model_validate(m, first_problem, m) ? QL_ERROR : QL_OK;
}

/* -- restored states ---------------------------------------------------------------------------- */

int ql_check_derived(QlProblemFn problem, void *ctx, const char *name, const void *saved, const void *derived,
                     size_t n) {
    if (memcmp(saved, derived, n) == 0) return 0;
    problem(ctx, name, "not what set-up makes of the parameters");
    return 1;
}

int ql_check_finite_state(QlProblemFn problem, void *ctx, const char *name, const double *x, size_t n) {
    for (size_t k = 0; k < n; k++)
        if (!isfinite(x[k])) {
            problem(ctx, name, "not finite");
            return 1;
        }
    return 0;
}

/* -- the Reals of one causality ----------------------------------------------------------------- */

static int is(const QlVariable *v, QlCausality c) { return v->type == QL_REAL && v->causality == c; }

int ql_gather(const double *reals, QlCausality c, double *buf) {
    int k = 0;
    for (int vr = 0; vr < N_VARIABLES; vr++)
        if (is(&QL_VARIABLES[vr], c)) buf[k++] = reals[QL_VARIABLES[vr].slot];
    return k;
}

void ql_scatter(double *reals, QlCausality c, const double *buf) {
    int k = 0;
    for (int vr = 0; vr < N_VARIABLES; vr++)
        if (is(&QL_VARIABLES[vr], c)) reals[QL_VARIABLES[vr].slot] = buf[k++];
}

const QlVariable *ql_nth_real(QlCausality c, int k) {
    for (int vr = 0; vr < N_VARIABLES; vr++)
        if (is(&QL_VARIABLES[vr], c) && k-- == 0) return &QL_VARIABLES[vr];
    return NULL;
}

const QlVariable *ql_first_not_finite(const Reals *reals, QlCausality c) {
    for (int vr = 0; vr < N_VARIABLES; vr++)
        if (is(&QL_VARIABLES[vr], c) && !isfinite(((const double *)reals)[QL_VARIABLES[vr].slot]))
            return &QL_VARIABLES[vr];
    return NULL;
}
