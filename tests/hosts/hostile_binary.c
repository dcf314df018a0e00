/* An FMU binary that misbehaves around a real one, for the tests of signals that come during an
   FMI call (tests/reliability/test_reliability_signals.py; tests/support/hostile_fmu.py packs it).

   It is linked against the real binary, REAL beside it: every fmi2 function it does not define is
   the real one (a library's dependencies answer dlsym on its handle). The functions below pass the
   call on too, except that one chosen call first misbehaves as hostile.txt beside the binary says,
   in one line

       FUNCTION NTH ACT MARKER REAL

   FUNCTION: Instantiate, ExitInitializationMode, DoStep, Terminate or GetReal; NTH: its nth call in
   the process (from 1); MARKER: a file written when the act begins (what a test waits for); ACT:
       raise:N[,N...]  raise signal N (then each next one) in this process, then log three messages: the
                 signal comes as C code runs and Python first sees it inside the logger callback
       wait      wait until a signal comes, then log three messages
       inf       (GetReal) from the nth call on, every value read is +inf: an FMU that publishes what
                 ours never do, for the master's own checks of the values it passes on
   The messages are fmi2Warning "hostile: message K of 3 after the signal". */
#define _GNU_SOURCE   /* dladdr */
#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <pthread.h>
#include <math.h>
#include <signal.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

/* leave.py tells a native binary by these bytes: this one embeds no Python either */
__attribute__((used)) static const char NATIVE_MARK[] = "quadload native FMU: no Python inside";

static struct {
    int loaded;
    char function[64], act[32], marker[PATH_MAX], real_name[256];
    long nth, calls;
    void *real;
    fmi2CallbackFunctions cb;
    char name[256];
} hostile;

static void load(void) {
    if (hostile.loaded) return;
    hostile.loaded = 1;
    Dl_info me;
    if (!dladdr((void *)load, &me)) abort();
    char dir[PATH_MAX], path[PATH_MAX + 300];
    snprintf(dir, sizeof dir, "%s", me.dli_fname);
    char *slash = strrchr(dir, '/');
    if (slash) *slash = '\0';
    snprintf(path, sizeof path, "%s/hostile.txt", dir);
    FILE *f = fopen(path, "r");
    if (!f || fscanf(f, "%63s %ld %31s %4095s %255s", hostile.function, &hostile.nth, hostile.act, hostile.marker,
                     hostile.real_name) != 5)
        abort();
    fclose(f);
    snprintf(path, sizeof path, "%s/%s", dir, hostile.real_name);
    hostile.real = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!hostile.real) abort();
}

static void *real(const char *function) {
    load();
    void *fn = dlsym(hostile.real, function);
    if (!fn) abort();
    return fn;
}

static void say(const char *text) {
    FILE *f = fopen(hostile.marker, "w");
    if (f) { fputs(text, f); fclose(f); }
}

static void log_three(void) {
    for (int k = 1; k <= 3; k++)
        if (hostile.cb.logger)
            hostile.cb.logger(hostile.cb.componentEnvironment, hostile.name, fmi2Warning, "logStatusWarning",
                              "hostile: message %d of 3 after the signal", k);
}

/* the chosen call misbehaves; any other returns at once */
static void misbehave(const char *function) {
    load();
    if (strcmp(function, hostile.function) != 0 || ++hostile.calls != hostile.nth) return;
    if (strncmp(hostile.act, "raise:", 6) == 0) {
        say("raising\n");
        for (char *next = hostile.act + 5; *next == ':' || *next == ',';) raise((int)strtol(next + 1, &next, 10));
    } else if (strcmp(hostile.act, "wait") == 0) {
        /* the ending signals blocked from before the marker until the wait, which unblocks them as it
           begins: one sent once the marker is there cannot come before the wait and be missed */
        sigset_t ending, before;
        sigemptyset(&ending);
        sigaddset(&ending, SIGINT);
        sigaddset(&ending, SIGTERM);
        sigaddset(&ending, SIGHUP);
        pthread_sigmask(SIG_BLOCK, &ending, &before);
        say("sleeping until a signal\n");
        sigsuspend(&before);
        pthread_sigmask(SIG_SETMASK, &before, NULL);
    } else {
        abort();
    }
    log_three();
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String resources,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible, fmi2Boolean logging) {
    fmi2InstantiateTYPE *next = (fmi2InstantiateTYPE *)real("fmi2Instantiate");
    if (functions) hostile.cb = *functions;
    snprintf(hostile.name, sizeof hostile.name, "%s", name ? name : "");
    misbehave("Instantiate");
    return next(name, type, guid, resources, functions, visible, logging);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    fmi2ExitInitializationModeTYPE *next = (fmi2ExitInitializationModeTYPE *)real("fmi2ExitInitializationMode");
    misbehave("ExitInitializationMode");
    return next(c);
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior) {
    fmi2DoStepTYPE *next = (fmi2DoStepTYPE *)real("fmi2DoStep");
    misbehave("DoStep");
    return next(c, t, h, no_prior);
}

fmi2Status fmi2Terminate(fmi2Component c) {
    fmi2TerminateTYPE *next = (fmi2TerminateTYPE *)real("fmi2Terminate");
    misbehave("Terminate");
    return next(c);
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    fmi2GetRealTYPE *next = (fmi2GetRealTYPE *)real("fmi2GetReal");
    fmi2Status s = next(c, vr, n, value);
    if (strcmp(hostile.function, "GetReal") == 0 && strcmp(hostile.act, "inf") == 0 && ++hostile.calls >= hostile.nth) {
        if (hostile.calls == hostile.nth) say("publishing inf\n");
        for (size_t k = 0; k < n; k++) value[k] = INFINITY;
    }
    return s;
}
