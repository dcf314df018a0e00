/* Helpers that several C models share beyond model_support.c and py_text.c: the check of a String
   enumeration, model_setup's validation that fails with the first problem, and the Reals of one
   causality as one array in interface order (the order the Python blocks and the kernels use). */
#ifndef QL_MODEL_COMMON_H
#define QL_MODEL_COMMON_H

#include <string.h>

#include "model.h"

/* The index of `value` in the NULL-terminated `allowed`; else reports
   "unknown <what><repr(value)>; allowed: a, b, c" under `name` and returns -1. */
int ql_check_choice(QlProblemFn problem, void *ctx, const char *name, const char *what, const char *value,
                    const char *const *allowed);

/* model_validate(m), failing with its first problem as the ParameterError (QL_ERROR), else QL_OK. */
QlStatus ql_validate_first(Model *m);

/* The Reals of causality c in interface order, from the Reals array `reals` into buf (returns
   how many), and back. */
int ql_gather(const double *reals, QlCausality c, double *buf);
void ql_scatter(double *reals, QlCausality c, const double *buf);

/* memcpy of one array into another of the same size (else a compile error): a kernel's named
   member into the generated field of the same variable group, or back */
#define QL_COPY(dst, src) ((void)sizeof(char[sizeof(dst) == sizeof(src) ? 1 : -1]), memcpy((dst), (src), sizeof(src)))

/* For model_validate_state: 1 with the problem "<name>: not what set-up makes of the parameters" if
   the n bytes at `saved` differ from `derived` (padding-free data: every byte is a value), else 0 */
int ql_check_derived(QlProblemFn problem, void *ctx, const char *name, const void *saved, const void *derived,
                     size_t n);

/* For model_validate_state: 1 with the problem "<name>: not finite" if a value of x[0, n) is NaN or Inf */
int ql_check_finite_state(QlProblemFn problem, void *ctx, const char *name, const double *x, size_t n);

/* The first Real of causality c in `reals`, in interface order, that is NaN or Inf (NULL: none). */
const QlVariable *ql_first_not_finite(const Reals *reals, QlCausality c);

/* The k-th Real of causality c in interface order (NULL: none). */
const QlVariable *ql_nth_real(QlCausality c, int k);

#endif
