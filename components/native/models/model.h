/* The interface between a component's complete C model and the layer that hosts it (the FMI 2.0
   layer in fmus/native, or any other): no FMI type appears here.

   A model is a struct of values and a few functions. The values are the component's variables,
   laid out by the generated header model_layout.h (fmus/layout.py writes it from the component's
   Interface at build time): Reals, Integers, Booleans and Strings, one field per variable group,
   so model code says m->r.m_L or m->r.quad_M[j][i] and never a slot number. Everything else the
   model remembers lives in `st`, a ModelState that the model's own header (models/<name>.h,
   included by model_layout.h) defines: plain data, no pointers, since the host copies the values
   and `st` byte for byte to save and restore an FMU state. What cannot be copied so (a table read
   from a file) hangs from `extra`, rebuilt by model_restored.

   Errors: a model function that fails calls ql_fail (or ql_parameter_error), which records the
   message and its kind, and returns the status it gives back. Warnings go out at once (ql_warn). */
#ifndef QL_MODEL_H
#define QL_MODEL_H

#include <stddef.h>

#include "portable.h"

#define QL_STRING_MAX 1024     /* longest String value, terminator included */
#define QL_MESSAGE_MAX 2048

typedef enum { QL_OK = 0, QL_WARNING = 1, QL_DISCARD = 2, QL_ERROR = 3 } QlStatus;

/* the Python blocks' exception classes, whose names the messages carry */
typedef enum { QL_PARAMETER_ERROR, QL_NUMERICAL_ERROR, QL_CALLING_SEQUENCE_ERROR, QL_RUNTIME_ERROR } QlErrorKind;

typedef enum { QL_REAL, QL_INTEGER, QL_BOOLEAN, QL_STRING } QlType;
typedef enum { QL_PARAMETER, QL_INPUT, QL_OUTPUT } QlCausality;

/* one variable of the generated table QL_VARIABLES (index: the value reference) */
typedef struct {
    const char *name;
    QlType type;
    QlCausality causality;
    int slot;                  /* index in the array of its type (Reals seen as double[N_REALS], ...) */
    double start;              /* Real, Integer and Boolean start value */
    const char *start_string;  /* String start value */
} QlVariable;

typedef void (*QlLogFn)(void *host, QlStatus status, const char *message);

#include "model_layout.h"      /* generated: Reals, Integers, Booleans, Strings, QL_VARIABLES, MODEL_IDENTIFIER,
                                  ... and the model's header with its ModelState */

typedef struct Model {
    Reals r;
    Integers i;
    Booleans b;
    Strings s;
    double clock;              /* the model's time: the start time after setup, t + h after a step */
    int initialized;           /* model_setup succeeded */
    int stepped;               /* a step has completed since */
    int told_not_yet;          /* ql_not_yet_valid has warned */
    ModelState st;
    /* not part of a saved state */
    const char *resources;     /* folder of the component's resources (no trailing '/'), or "" */
    void *extra;               /* heap data the model owns; model_free releases it */
    void *host;
    QlLogFn log;
    QlErrorKind error_kind;    /* of the last ql_fail */
    char message[QL_MESSAGE_MAX];
} Model;

/* -- what every model implements (components/native/models/<name>.c) ----------------------- */

/* Every problem with the parameter values, one call of `problem` each (name: the parameter as
   the user spells it, e.g. "m_L" or "attach[j].r"; text: the ParameterError message after
   "parameter '<name>': "); returns how many. Pure: changes nothing in m. */
typedef void (*QlProblemFn)(void *ctx, const char *name, const char *text);
int model_validate(const Model *m, QlProblemFn problem, void *ctx);

/* Every problem of the model's own part of a restored FMU state, `st`, whose parameters passed
   model_validate: what set-up derives from the parameters equal, bit for bit, to what it derives from
   them now, every index in range, the state and memories finite. One call of `problem` each (name:
   the field, e.g. "st.k"; text: what is wrong with it); returns how many. Pure: changes nothing in m. */
int model_validate_state(const Model *m, QlProblemFn problem, void *ctx);

/* Validate (failing with the first problem), build, set the initial state and publish the
   outputs at m->clock (the start time, set by the host). */
QlStatus model_setup(Model *m);

/* From t to t + h with the inputs present; outputs at t + h. */
QlStatus model_step(Model *m, double t, double h);

/* Direct feedthrough models: the outputs from the present inputs and state (others: QL_OK). */
QlStatus model_evaluate(Model *m);

/* After the host restored values and `st` of an initialised model: rebuild `extra`. */
QlStatus model_restored(Model *m);

/* Release `extra`. */
void model_free(Model *m);

/* -- shared helpers (model_support.c) --------------------------------------------------------- */

/* Record "<text>" with its kind as the failure, and return its status: QL_DISCARD for a
   numerical error (a rejected step the host may retry from a saved state), else QL_ERROR. */
QlStatus ql_fail(Model *m, QlErrorKind kind, const char *fmt, ...) QL_PRINTF_LIKE(3, 4);

/* ql_fail(QL_PARAMETER_ERROR, "parameter '<name>': <text>") */
QlStatus ql_parameter_error(Model *m, const char *name, const char *fmt, ...) QL_PRINTF_LIKE(3, 4);

/* Sub-steps one communication step may take (components/plant/params.py MAX_SUBSTEPS) */
#define QL_MAX_SUBSTEPS 10000000L

/* The number of sub-steps of at most `sub` seconds that cover a step of h (at least 1), as the Python
   integrators count them, into *count; QL_ERROR with a ParameterError naming `param`, the parameter
   that sets `sub`, when that is more than QL_MAX_SUBSTEPS (params.py substeps, in its words). */
QlStatus ql_substeps(Model *m, double h, double sub, const char *param, long *count);

/* Log a warning now. */
void ql_warn(Model *m, const char *fmt, ...) QL_PRINTF_LIKE(2, 3);

/* Python's repr(float): shortest round-trip digits, "1.0", "1e-05", "nan", "inf", "-inf". */
#define QL_REPR_MAX 32
const char *ql_repr(double x, char buf[QL_REPR_MAX]);

/* Python's format(x, ".<prec>g") ("nan" never signed). */
const char *ql_g(double x, int prec, char buf[QL_REPR_MAX]);

/* Python's repr of a list of floats: "[1.0, nan, 2.5]" into buf (size bytes, truncated "..."). */
const char *ql_repr_list(const double *x, int n, char *buf, size_t size);

/* Block.not_yet_valid: `problem` NULL -> 0 (valid). Else, before the first step has completed,
   warn once "<MODEL_IDENTIFIER>: <problem> before the first step completed, ..." and return 1
   (the caller outputs its fallback); after it, fail with a NumericalError "<MODEL_IDENTIFIER>:
   <problem>" and return -1 (the caller returns m's failure status, QL_DISCARD). */
int ql_not_yet_valid(Model *m, const char *problem, const char *fallback);

/* The Reals as one array (the layout's slots index it), and the variable table's lookups. */
#define QL_REALS(m) ((double *)&(m)->r)
const QlVariable *ql_variable_of_real(int slot);     /* NULL: no such slot */
const QlVariable *ql_variable_named(const char *name);

/* Whether a String value is one of the NULL-terminated list `allowed`; its index, or -1. */
int ql_choice(const char *value, const char *const *allowed);
/* "a, b, c" of a NULL-terminated list, into buf */
const char *ql_join(const char *const *allowed, char *buf, size_t size);

#endif
