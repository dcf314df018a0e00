/* The LoadController's hidden state: what model_setup builds from the parameters. */
#ifndef QL_LOAD_CONTROLLER_H
#define QL_LOAD_CONTROLLER_H

/* components/native/load.c's buffers for QL_N cables (its header lays them out; model_setup checks
   these sizes against its load_sizes) */
#define LC_PAR (32 + 21 * QL_N)
#define LC_IN (60 + 6 * QL_N)
#define LC_OUT (24 * QL_N + 24)
#define LC_WORK (36 * QL_N)

typedef struct {
    double par[LC_PAR];       /* load.c's parameters */
    double rest[LC_OUT];      /* the rest command: the outputs while the inputs are not valid yet */
} ModelState;

#endif
