/* PlantReduced's state as the FMU keeps it: the set-up constants and the paper's coordinates that
   components/plant/coordinates.py integrates, and what the block remembers between steps. Plain
   data: the host copies it byte for byte to save and restore a state. */
#ifndef QL_PLANT_REDUCED_H
#define QL_PLANT_REDUCED_H

#include "cable_compression.h"

/* coordinates.py's CoordState as one array, without l and dl (L and 0 at every instant, so RK4
   leaves them exactly as they are): x_L, v_L, R_L (row-major), Omega_L, q (n x 3), omega (n x 3),
   R_Q (n x 3 x 3), Omega_Q (n x 3). */
enum { PR_X_L = 0, PR_V_L = 3, PR_R_L = 6, PR_OM_L = 15, PR_Q = 18, PR_W = 18 + 3 * QL_N,
       PR_R_Q = 18 + 6 * QL_N, PR_OM_Q = 18 + 15 * QL_N, PR_NX = 18 + 18 * QL_N };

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
    double s[PR_NX];
    CompressionEpisode compression[QL_N]; /* cable j's (ql_note_compression) */
} ModelState;

#endif
