/* The elastic plant's state as the FMU keeps it: the buffers of the kernel components/native/plant.c
   (its constants and its state, laid out as components/plant/native_kernel.py documents them) and
   what the block remembers between steps. Plain data: the host copies it to save a state. */
#ifndef QL_PLANT_H
#define QL_PLANT_H

#include "cable_compression.h"

#define PLANT_PRM_SIZE (11 + 3 * (QL_N + 1) + 9 + 9 + 3 * QL_N + 3 + 3 + 3 * QL_N + 9 + 9)
#define PLANT_STATE_SIZE (6 + 6 * QL_N + 12 * (QL_N + 1))
#define PLANT_IN_SIZE (4 * QL_N + 6)                   /* f, M, dist.F, dist.M; then hs and m */
#define PLANT_WORK_SIZE (20 * QL_N + 2 * QL_N * QL_N + 6)
#define PLANT_OUT_SIZE (27 * QL_N + 28)                /* the outputs, then two manifold errors */

typedef struct {
    double prm[PLANT_PRM_SIZE];
    double s[PLANT_STATE_SIZE];   /* x_L, v_L, x_Q, v_Q, R, Pi (principal frames) */
    double max_step;              /* integrator.max_step */
    double h_stable;              /* the largest stable sub-step (cartesian.py) */
    CompressionEpisode compression[QL_N]; /* cable j's (ql_note_compression) */
} ModelState;

#endif
