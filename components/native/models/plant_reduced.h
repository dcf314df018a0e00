/* PlantReduced's state as the FMU keeps it: the set-up constants and the paper's coordinates that
   components/plant/coordinates.py integrates, and what the block remembers between steps. Plain
   data: the host copies it byte for byte to save and restore a state. */
#ifndef QL_PLANT_REDUCED_H
#define QL_PLANT_REDUCED_H

#include "cable_compression.h"

/* coordinates.py's CoordState without l and dl (L and 0 at every instant, so RK4 leaves them
   exactly as they are); rotations row-major. The load's and the cables' coordinates come before
   the quadrotors': ideal_loop.c integrates only that leading part. */
typedef struct {
    double x_L[3], v_L[3], R_L[9], Omega_L[3];
    double q[QL_N][3], omega[QL_N][3];
    double R_Q[QL_N][9], Omega_Q[QL_N][3];
} ReducedCoords;

enum { PR_NX = sizeof(ReducedCoords) / sizeof(double) };

/* RK4 combines whole states, so the members must tile the struct with no padding between them */
#define PR_MEMBER_SIZE(member) sizeof(((ReducedCoords *)0)->member)
typedef char pr_coords_unpadded_[sizeof(ReducedCoords) == PR_MEMBER_SIZE(x_L) + PR_MEMBER_SIZE(v_L)
                                 + PR_MEMBER_SIZE(R_L) + PR_MEMBER_SIZE(Omega_L) + PR_MEMBER_SIZE(q)
                                 + PR_MEMBER_SIZE(omega) + PR_MEMBER_SIZE(R_Q) + PR_MEMBER_SIZE(Omega_Q) ? 1 : -1];
#undef PR_MEMBER_SIZE

/* The coordinates by name, or as the one vector RK4's stages combine */
typedef union {
    ReducedCoords c;
    double v[PR_NX];
} ReducedVector;

/* params.py's PlantParams of the reduced plant, as the integrator reads it */
typedef struct {
    double m_L, m_Q, L, g;
    double m_eff;                   /* m_L + n m_Q */
    double J_L[9], J_Q[9];          /* symmetrised, as _check_inertia returns them */
    double J_eff[9];                /* J_L - m_Q sum_j hat(r_j)^2 */
    double r[QL_N][3];              /* attachment points, load body frame */
    double max_step;                /* integrator.max_step */
} ReducedParams;

typedef struct {
    ReducedParams p;
    ReducedVector s;
    CompressionEpisode compression[QL_N]; /* cable j's (ql_note_compression) */
} ModelState;

#endif
