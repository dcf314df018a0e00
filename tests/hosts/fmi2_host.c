/* A minimal FMI 2.0 co-simulation host: it loads one FMU binary with dlopen and drives it through
   the whole calling sequence, as a C or C++ importing tool would, with no Python anywhere.

   usage: fmi2_host BINARY GUID RESOURCE_URI STOP STEP [--start T:VR=VALUE,...] [--set T:VR=VALUE,...]
                    [--out T:VR,...]
     T is r (Real), i (Integer), b (Boolean) or s (String, in --start only, a text without commas).
     --start values (parameters) are set before initialisation, --set values (inputs) then and
     again before every step: a Real input may ramp, "r:7=1.5+2t" is 1.5 + 2 * t at each step's
     start t. --out names the variables printed, in that order (r, i or b).

   Prints the run as CSV on stdout: a header "time,r12,i3,..." and one row per communication
   point (%.17g, so every double reads back exactly). Halfway through it saves the FMU state and
   serialises it; after the run it restores the saved state into the same instance and runs the
   second half again, then deserialises the bytes into a fresh instance and runs it there. Both
   reruns must reproduce the first run bit for bit.
   With --hostile N:SEED the run is a campaign instead: at the halfway state it feeds the FMU
   crafted, mutated and random states and absurd steps, and prints how each was received (below,
   hostile()). Exit status: 0 all went well, 1 an FMI call failed, 2 usage, 3 a rerun differed,
   4 the FMU took a hostile input badly (accepted it and then stepped to a non-finite output, or
   refused it without saying why, or could not go on from a good state after it). */
#include <float.h>
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
/* the same host on Windows: a DLL through LoadLibrary, spelled as dlfcn spells it */
#include <windows.h>
#define RTLD_NOW 0
#define RTLD_LOCAL 0
static void *dlopen(const char *path, int flags)
{
    (void)flags;
    return (void *)LoadLibraryA(path);
}
static void *dlsym(void *lib, const char *name)
{
    FARPROC f = GetProcAddress((HMODULE)lib, name);
    void *p;
    memcpy(&p, &f, sizeof p);
    return p;
}
static int dlclose(void *lib)
{
    return !FreeLibrary((HMODULE)lib);
}
static const char *dlerror(void)
{
    static char text[64];
    snprintf(text, sizeof text, "Windows error %lu", (unsigned long)GetLastError());
    return text;
}
#else
#include <dlfcn.h>
#endif

#include "fmi2FunctionTypes.h"

typedef struct {
    fmi2GetTypesPlatformTYPE *GetTypesPlatform;
    fmi2GetVersionTYPE *GetVersion;
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2TerminateTYPE *Terminate;
    fmi2GetRealTYPE *GetReal;
    fmi2GetIntegerTYPE *GetInteger;
    fmi2GetBooleanTYPE *GetBoolean;
    fmi2SetRealTYPE *SetReal;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2SetBooleanTYPE *SetBoolean;
    fmi2SetStringTYPE *SetString;
    fmi2DoStepTYPE *DoStep;
    fmi2GetFMUstateTYPE *GetFMUstate;
    fmi2SetFMUstateTYPE *SetFMUstate;
    fmi2FreeFMUstateTYPE *FreeFMUstate;
    fmi2SerializedFMUstateSizeTYPE *SerializedFMUstateSize;
    fmi2SerializeFMUstateTYPE *SerializeFMUstate;
    fmi2DeSerializeFMUstateTYPE *DeSerializeFMUstate;
} Api;

typedef struct {
    char type;              /* 'r', 'i', 'b' or 's' */
    fmi2ValueReference vr;
    double value, rate;     /* a set value is value + rate * t */
    char *text;             /* a String's value */
} Var;

typedef struct {
    const Api *api;
    const char *guid, *resources;
    double stop, step;
    long steps, half;
    Var *start, *set, *out;
    int nstart, nset, nout;
    long hostile;               /* --hostile N:SEED: N states of each kind */
    uint64_t seed;
} Run;

/* --hostile: the logger keeps the last message instead of printing it */
static int quiet;
static char last_message[4096];

static const char *status_name(fmi2Status s)
{
    static const char *const names[] = {"OK", "Warning", "Discard", "Error", "Fatal", "Pending"};
    return (unsigned)s < sizeof names / sizeof names[0] ? names[s] : "?";
}

static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list ap;
    (void)env;
    if (quiet) {
        va_start(ap, message);
        vsnprintf(last_message, sizeof last_message, message, ap);
        va_end(ap);
        return;
    }
    fprintf(stderr, "[%s] %s %s: ", instance ? instance : "?", status_name(status), category ? category : "");
    va_start(ap, message);
    vfprintf(stderr, message, ap);
    va_end(ap);
    fputc('\n', stderr);
}

static const fmi2CallbackFunctions CALLBACKS = {logger, calloc, free, NULL, NULL};

/* An FMI call's status: OK and Warning go on, anything else ends the run. */
static int ok(fmi2Status s, const char *call)
{
    if (s == fmi2OK || s == fmi2Warning)
        return 1;
    fprintf(stderr, "fmi2_host: %s returned fmi2%s\n", call, status_name(s));
    return 0;
}

static int resolve(void *lib, Api *api)
{
    const struct { const char *name; void **slot; } table[] = {
        {"fmi2GetTypesPlatform", (void **)&api->GetTypesPlatform},
        {"fmi2GetVersion", (void **)&api->GetVersion},
        {"fmi2Instantiate", (void **)&api->Instantiate},
        {"fmi2FreeInstance", (void **)&api->FreeInstance},
        {"fmi2SetupExperiment", (void **)&api->SetupExperiment},
        {"fmi2EnterInitializationMode", (void **)&api->EnterInitializationMode},
        {"fmi2ExitInitializationMode", (void **)&api->ExitInitializationMode},
        {"fmi2Terminate", (void **)&api->Terminate},
        {"fmi2GetReal", (void **)&api->GetReal},
        {"fmi2GetInteger", (void **)&api->GetInteger},
        {"fmi2GetBoolean", (void **)&api->GetBoolean},
        {"fmi2SetReal", (void **)&api->SetReal},
        {"fmi2SetInteger", (void **)&api->SetInteger},
        {"fmi2SetBoolean", (void **)&api->SetBoolean},
        {"fmi2SetString", (void **)&api->SetString},
        {"fmi2DoStep", (void **)&api->DoStep},
        {"fmi2GetFMUstate", (void **)&api->GetFMUstate},
        {"fmi2SetFMUstate", (void **)&api->SetFMUstate},
        {"fmi2FreeFMUstate", (void **)&api->FreeFMUstate},
        {"fmi2SerializedFMUstateSize", (void **)&api->SerializedFMUstateSize},
        {"fmi2SerializeFMUstate", (void **)&api->SerializeFMUstate},
        {"fmi2DeSerializeFMUstate", (void **)&api->DeSerializeFMUstate},
    };
    size_t k;
    for (k = 0; k < sizeof table / sizeof table[0]; k++) {
        *table[k].slot = dlsym(lib, table[k].name);
        if (!*table[k].slot) {
            fprintf(stderr, "fmi2_host: the binary exports no %s\n", table[k].name);
            return 0;
        }
    }
    if (strcmp(api->GetVersion(), "2.0") != 0 || strcmp(api->GetTypesPlatform(), "default") != 0) {
        fprintf(stderr, "fmi2_host: version %s, types platform %s\n", api->GetVersion(), api->GetTypesPlatform());
        return 0;
    }
    return 1;
}

/* One "T:VR" or "T:VR=VALUE" at p into v; where it ends, NULL if malformed. */
static const char *parse_var(const char *p, int with_values, Var *v)
{
    char *end;
    if (!strchr("ribs", p[0]) || !p[0] || p[1] != ':' || (p[0] == 's' && !with_values))
        return NULL;
    v->type = p[0];
    v->vr = (fmi2ValueReference)strtoul(p + 2, &end, 10);
    if (!with_values)
        return end;
    if (*end != '=')
        return NULL;
    if (v->type == 's') {
        size_t n = strcspn(end + 1, ",");
        v->text = calloc(n + 1, 1);
        memcpy(v->text, end + 1, n);
        return end + 1 + n;
    }
    v->value = strtod(end + 1, &end);
    if (v->type == 'r' && (*end == '+' || *end == '-')) {
        v->rate = strtod(end, &end);
        if (*end++ != 't')
            return NULL;
    }
    return end;
}

/* A comma-separated list of variables into a new array; its length, -1 if malformed. */
static int parse_vars(const char *text, int with_values, Var **vars)
{
    int n = 1, k;
    const char *p;
    for (p = text; *p; p++)
        n += *p == ',';
    *vars = calloc((size_t)n, sizeof **vars);
    for (p = text, k = 0; k < n; k++, p++) {
        p = parse_var(p, with_values, &(*vars)[k]);
        if (!p || *p != (k + 1 < n ? ',' : '\0'))
            return -1;
    }
    return n;
}

static void free_vars(Var *vars, int n)
{
    int k;
    for (k = 0; vars && k < n; k++)
        free(vars[k].text);
    free(vars);
}

/* The values at time t. */
static int set_vars(const Api *api, fmi2Component c, const Var *vars, int n, double t)
{
    int k;
    for (k = 0; k < n; k++) {
        const Var *v = &vars[k];
        fmi2Status s;
        if (v->type == 'r') {
            double x = v->value + v->rate * t;
            s = api->SetReal(c, &v->vr, 1, &x);
        } else if (v->type == 's') {
            fmi2String x = v->text;
            s = api->SetString(c, &v->vr, 1, &x);
        } else {
            fmi2Integer x = (fmi2Integer)v->value;  /* Booleans are fmi2Integer too */
            s = v->type == 'i' ? api->SetInteger(c, &v->vr, 1, &x) : api->SetBoolean(c, &v->vr, 1, &x);
        }
        if (!ok(s, "fmi2Set*"))
            return 0;
    }
    return 1;
}

static int get_vars(const Api *api, fmi2Component c, const Var *vars, int n, double *row)
{
    int k;
    for (k = 0; k < n; k++) {
        const Var *v = &vars[k];
        fmi2Status s;
        fmi2Integer x = 0;
        if (v->type == 'r') {
            s = api->GetReal(c, &v->vr, 1, &row[k]);
        } else {
            s = v->type == 'i' ? api->GetInteger(c, &v->vr, 1, &x) : api->GetBoolean(c, &v->vr, 1, &x);
            row[k] = x;
        }
        if (!ok(s, "fmi2Get*"))
            return 0;
    }
    return 1;
}

static fmi2Component instantiate(const Run *run, const char *name)
{
    fmi2Component c = run->api->Instantiate(name, fmi2CoSimulation, run->guid, run->resources,
                                            &CALLBACKS, fmi2False, fmi2True);
    if (!c)
        fprintf(stderr, "fmi2_host: fmi2Instantiate(%s) returned NULL\n", name);
    return c;
}

static int initialise(const Run *run, fmi2Component c, double *row)
{
    const Api *api = run->api;
    return ok(api->SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, run->stop), "fmi2SetupExperiment")
        && set_vars(api, c, run->start, run->nstart, 0.0)
        && set_vars(api, c, run->set, run->nset, 0.0)
        && ok(api->EnterInitializationMode(c), "fmi2EnterInitializationMode")
        && ok(api->ExitInitializationMode(c), "fmi2ExitInitializationMode")
        && get_vars(api, c, run->out, run->nout, row);
}

/* Steps from..to-1 (row k + 1 holds the outputs after step k); at step `save`, if state is
   not NULL, the FMU state is saved there first. The host restores states, so every step says so. */
static int steps(const Run *run, fmi2Component c, long from, long to, double *rows, long save, fmi2FMUstate *state)
{
    const Api *api = run->api;
    long k;
    for (k = from; k < to; k++) {
        if (state && k == save && !ok(api->GetFMUstate(c, state), "fmi2GetFMUstate"))
            return 0;
        if (!set_vars(api, c, run->set, run->nset, k * run->step)
            || !ok(api->DoStep(c, k * run->step, run->step, fmi2False), "fmi2DoStep")
            || !get_vars(api, c, run->out, run->nout, rows + (k + 1) * run->nout))
            return 0;
    }
    return 1;
}

static int serialise(const Api *api, fmi2Component c, fmi2FMUstate state, fmi2Byte **bytes, size_t *size)
{
    if (!ok(api->SerializedFMUstateSize(c, state, size), "fmi2SerializedFMUstateSize"))
        return 0;
    *bytes = malloc(*size ? *size : 1);
    return ok(api->SerializeFMUstate(c, state, *bytes, *size), "fmi2SerializeFMUstate");
}

/* With `state` set in c: the outputs then and the second half again, compared with the first run. */
static int rerun(const Run *run, fmi2Component c, fmi2FMUstate state, const double *rows, double *again,
                 const char *label)
{
    size_t from = (size_t)(run->half * run->nout), count = (size_t)((run->steps - run->half + 1) * run->nout);
    if (!ok(run->api->SetFMUstate(c, state), "fmi2SetFMUstate")
        || !get_vars(run->api, c, run->out, run->nout, again + from)
        || !steps(run, c, run->half, run->steps, again, -1, NULL))
        return 1;
    if (memcmp(rows + from, again + from, count * sizeof *rows)) {
        fprintf(stderr, "fmi2_host: %s: the rerun from the saved state differs from the first run\n", label);
        return 3;
    }
    return 0;
}

static int finish(const Api *api, fmi2Component c, fmi2FMUstate *state)
{
    int good = (!*state || ok(api->FreeFMUstate(c, state), "fmi2FreeFMUstate"))
               && ok(api->Terminate(c), "fmi2Terminate");
    api->FreeInstance(c);
    return good;
}

/* The first run in instance a, its rerun in a from the saved state, and in a fresh instance b
   from the deserialised bytes. 0, or the exit status. */
static int runs(const Run *run, double *rows, double *again)
{
    const Api *api = run->api;
    fmi2Component a = instantiate(run, "a"), b = NULL;
    fmi2FMUstate saved = NULL, copied = NULL;
    fmi2Byte *bytes = NULL;
    size_t size = 0;
    int status = 1;
    if (a && initialise(run, a, rows) && steps(run, a, 0, run->steps, rows, run->half, &saved)
        && serialise(api, a, saved, &bytes, &size)) {
        status = rerun(run, a, saved, rows, again, "same instance");
        b = status ? NULL : instantiate(run, "b");
        if (b && ok(api->DeSerializeFMUstate(b, bytes, size, &copied), "fmi2DeSerializeFMUstate"))
            status = rerun(run, b, copied, rows, again, "fresh instance, deserialised state");
        else if (!status)
            status = 1;
    }
    if (b && !finish(api, b, &copied))
        status = status ? status : 1;
    if (a && !finish(api, a, &saved))
        status = status ? status : 1;
    free(bytes);
    return status;
}

static void print_csv(const Run *run, const double *rows)
{
    long k;
    int j;
    printf("time");
    for (j = 0; j < run->nout; j++)
        printf(",%c%u", run->out[j].type, (unsigned)run->out[j].vr);
    printf("\n");
    for (k = 0; k <= run->steps; k++) {
        printf("%.17g", k * run->step);
        for (j = 0; j < run->nout; j++)
            printf(",%.17g", rows[k * run->nout + j]);
        printf("\n");
    }
}

/* -- --hostile: what a host may hand an FMU ------------------------------------------------------ */

#define HEADER_BYTES 48          /* a state's magic, size and GUID, which are public; its flow follows */
#define FLOW_END (HEADER_BYTES + 24)   /* mode, failed, stale, a spare word, the start time */
#define MAX_FIELDS 64

/* how the states of one kind were received: refused (by field named), restored and stepped, restored
   and the step refused */
typedef struct {
    long refused, stepped, step_failed;
    int nfields;
    char field[MAX_FIELDS][48];
    long count[MAX_FIELDS];
} Tally;

typedef struct {
    const Run *run;
    fmi2Component c;
    fmi2FMUstate good;
    double t;                   /* the good state's time */
    double *row;
} Campaign;

static uint64_t next_random(uint64_t *x)      /* xorshift64* */
{
    *x ^= *x >> 12;
    *x ^= *x << 25;
    *x ^= *x >> 27;
    return *x * 2685821657736338717ull;
}

/* what a refusal's message names: the field after "not valid: ", else the message's start */
static void tally_refusal(Tally *t, const char *message)
{
    const char *at = strstr(message, "not valid: ");
    char name[48];
    int k;
    size_t n;
    at = at ? at + strlen("not valid: ") : message;
    n = strcspn(at, ":;(");
    n = n < sizeof name - 1 ? n : sizeof name - 1;
    memcpy(name, at, n);
    name[n] = '\0';
    for (k = 0; k < t->nfields && strcmp(t->field[k], name); k++)
        ;
    if (k == t->nfields && k < MAX_FIELDS)
        strcpy(t->field[t->nfields++], name);
    if (k < MAX_FIELDS)
        t->count[k]++;
    t->refused++;
}

static int outputs_finite(const Campaign *g)
{
    int k;
    if (!get_vars(g->run->api, g->c, g->run->out, g->run->nout, g->row))
        return 0;
    for (k = 0; k < g->run->nout; k++)
        if (!isfinite(g->row[k]))
            return 0;
    return 1;
}

/* back to the good state, and one step from it that must succeed */
static int recover(const Campaign *g)
{
    const Api *api = g->run->api;
    return api->SetFMUstate(g->c, g->good) == fmi2OK && api->DoStep(g->c, g->t, g->run->step, fmi2False) == fmi2OK
        && outputs_finite(g) && api->SetFMUstate(g->c, g->good) == fmi2OK;
}

/* The state `bytes` deserialised and set, then stepped if it was taken; 0, or 4 with the reason */
static int try_state(const Campaign *g, const fmi2Byte *bytes, size_t size, Tally *t, const char *label)
{
    const Api *api = g->run->api;
    fmi2FMUstate state = NULL;
    fmi2Status s;
    last_message[0] = '\0';
    s = api->DeSerializeFMUstate(g->c, bytes, size, &state);
    if (s == fmi2OK) {
        s = api->SetFMUstate(g->c, state);
        api->FreeFMUstate(g->c, &state);
    }
    if (s != fmi2OK) {
        if (s != fmi2Error || !last_message[0]) {
            fprintf(stderr, "fmi2_host: %s state: refused with fmi2%s, saying \"%s\"\n", label, status_name(s),
                    last_message);
            return 4;
        }
        tally_refusal(t, last_message);
    } else {
        last_message[0] = '\0';
        s = api->DoStep(g->c, g->t, g->run->step, fmi2False);
        if (s == fmi2OK && !outputs_finite(g)) {
            fprintf(stderr, "fmi2_host: %s state: restored, and the step from it gave a non-finite output\n", label);
            return 4;
        }
        if (s != fmi2OK && !last_message[0]) {
            fprintf(stderr, "fmi2_host: %s state: restored, and the step from it was fmi2%s with no message\n", label,
                    status_name(s));
            return 4;
        }
        if (s == fmi2OK)
            t->stepped++;
        else
            t->step_failed++;
    }
    if (!recover(g)) {
        fprintf(stderr, "fmi2_host: after a %s state, the good state no longer steps: %s\n", label, last_message);
        return 4;
    }
    return 0;
}

static void print_tally(const char *label, const Tally *t)
{
    int k;
    printf("%s: refused %ld, stepped %ld, step failed %ld; refused for:", label, t->refused, t->stepped, t->step_failed);
    for (k = 0; k < t->nfields; k++)
        printf("%s %s %ld", k ? "," : "", t->field[k], t->count[k]);
    printf("\n");
}

/* One absurd step from the good state (a host may give any t): "step t=T h=H: STATUS finite|not finite|-: message" */
static void absurd_step(const Campaign *g, double t, double h)
{
    fmi2Status s;
    last_message[0] = '\0';
    g->run->api->SetFMUstate(g->c, g->good);
    s = g->run->api->DoStep(g->c, t, h, fmi2False);
    printf("step t=%.17g h=%.17g: %s %s: %s\n", t, h, status_name(s),
           s == fmi2OK ? (outputs_finite(g) ? "finite" : "not finite") : "-", last_message);
}

/* The campaign: at the halfway state, the crafted state (mode 0x10000000), N states with 1-4 bytes
   of the good one's body changed, N with random model bytes behind the good header and flow, and
   absurd steps */
static int hostile(const Run *run, double *rows)
{
    const Api *api = run->api;
    Campaign g = {run, NULL, NULL, run->half * run->step, rows};
    fmi2Byte *good = NULL, *bytes = NULL;
    size_t size = 0;
    uint64_t x = run->seed * 2 + 1;
    Tally crafted = {0}, mutated = {0}, random = {0};
    int status = 1;
    long k;
    quiet = 1;
    g.c = instantiate(run, "a");
    if (!g.c || !initialise(run, g.c, rows) || !steps(run, g.c, 0, run->half, rows, run->half, NULL)
        || !ok(api->GetFMUstate(g.c, &g.good), "fmi2GetFMUstate") || !serialise(api, g.c, g.good, &good, &size))
        goto done;
    bytes = malloc(size);
    status = 0;
    memcpy(bytes, good, size);
    bytes[HEADER_BYTES + 3] = 0x10;                 /* mode 0x10000000, little-endian */
    bytes[HEADER_BYTES] = bytes[HEADER_BYTES + 1] = bytes[HEADER_BYTES + 2] = 0;
    status = try_state(&g, bytes, size, &crafted, "crafted");
    print_tally("crafted", &crafted);
    for (k = 0; !status && k < run->hostile; k++) {
        int changes = 1 + (int)(next_random(&x) % 4), j;
        memcpy(bytes, good, size);
        for (j = 0; j < changes; j++)
            bytes[HEADER_BYTES + next_random(&x) % (size - HEADER_BYTES)] = (fmi2Byte)(next_random(&x) >> 56);
        status = try_state(&g, bytes, size, &mutated, "mutated");
    }
    print_tally("mutated", &mutated);
    for (k = 0; !status && k < run->hostile; k++) {
        size_t j;
        memcpy(bytes, good, FLOW_END);
        for (j = FLOW_END; j < size; j++)
            bytes[j] = (fmi2Byte)(next_random(&x) >> 56);
        status = try_state(&g, bytes, size, &random, "random");
    }
    print_tally("random", &random);
    if (!status) {
        absurd_step(&g, 0.0, 1e19);
        absurd_step(&g, 0.0, 1e300);
        absurd_step(&g, 0.0, DBL_MAX);
        absurd_step(&g, 1e20, 1e-3);                /* t + h == t */
    }
done:
    free(bytes);
    free(good);
    if (g.c) {
        if (g.good)
            api->FreeFMUstate(g.c, &g.good);
        api->FreeInstance(g.c);
    }
    return status;
}

static int options(int argc, char **argv, Run *run)
{
    int k;
    for (k = 6; k + 1 < argc; k += 2) {
        if (!strcmp(argv[k], "--hostile")) {
            char *end;
            run->hostile = strtol(argv[k + 1], &end, 10);
            if (*end != ':' || run->hostile < 0)
                return 0;
            run->seed = strtoull(end + 1, &end, 10);
            if (*end)
                return 0;
        } else if (!strcmp(argv[k], "--start"))
            run->nstart = parse_vars(argv[k + 1], 1, &run->start);
        else if (!strcmp(argv[k], "--set"))
            run->nset = parse_vars(argv[k + 1], 1, &run->set);
        else if (!strcmp(argv[k], "--out"))
            run->nout = parse_vars(argv[k + 1], 0, &run->out);
        else
            return 0;
    }
    return k == argc && run->nstart >= 0 && run->nset >= 0 && run->nout >= 0;
}

int main(int argc, char **argv)
{
    Api api;
    Run run = {0};
    void *lib;
    double *rows, *again;
    int status;
    if (argc < 6 || !options(argc, argv, &run)) {
        fprintf(stderr, "usage: fmi2_host BINARY GUID RESOURCE_URI STOP STEP [--start T:VR=VALUE,...] "
                        "[--set T:VR=VALUE,...] [--out T:VR,...]\n");
        return 2;
    }
    run.api = &api;
    run.guid = argv[2];
    run.resources = argv[3];
    run.stop = strtod(argv[4], NULL);
    run.step = strtod(argv[5], NULL);
    run.steps = (long)(run.stop / run.step + 0.5);
    run.half = run.steps / 2;
    lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "fmi2_host: %s\n", dlerror());
        return 1;
    }
    if (!resolve(lib, &api)) {
        dlclose(lib);
        return 1;
    }
    rows = calloc((size_t)(run.steps + 1) * (size_t)(run.nout ? run.nout : 1), sizeof *rows);
    again = calloc((size_t)(run.steps + 1) * (size_t)(run.nout ? run.nout : 1), sizeof *again);
    status = run.hostile ? hostile(&run, rows) : runs(&run, rows, again);
    if (dlclose(lib)) {
        fprintf(stderr, "fmi2_host: dlclose: %s\n", dlerror());
        status = status ? status : 1;
    }
    if (!status && !run.hostile)
        print_csv(&run, rows);
    free(rows);
    free(again);
    free_vars(run.start, run.nstart);
    free_vars(run.set, run.nset);
    free_vars(run.out, run.nout);
    return status;
}
