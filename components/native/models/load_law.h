/* The load controller's law (load_law.c): LoadLaw.__call__(s, reference_series(d)) of
   components/control/load.py with the LoadController block's input checks, on named structs sized
   by QL_N (the including model's number of quadrotors). The LoadController model fills them from
   its parameters and inputs; the ideal loop (ideal_loop.c) from its own state. */
#ifndef QL_LOAD_LAW_H
#define QL_LOAD_LAW_H

#include "trajectory.h"        /* RefSignals */

#ifndef QL_N
#error "include model.h, whose generated layout defines QL_N, before load_law.h"
#endif

enum {
    LOAD_OK = 0,
    LOAD_INPUT_NOT_FINITE = 1,   /* a NaN or Inf among the inputs */
    LOAD_OFF_MANIFOLD = 2,       /* load.R, ref.R or a q_j off its manifold, or within a margin of the limit */
    LOAD_OUTPUT_NOT_FINITE = 3,
    LOAD_SINGULAR_INERTIA = 4    /* load_params: J_L has no inverse */
};

#define LOAD_MANIFOLD_TOL 1e-6   /* components/manifold.py */
#define LOAD_MU_MIN 1e-9         /* components/control/load.py: a cable asked for less keeps its direction */

/* LoadLaw's parameters. load_params derives J (J_L symmetrized, as PlantParams keeps it), J_inv
   and P_pinv = P^T (P P^T)^-1 from J_L and r, as LoadLaw computes them. */
typedef struct {
    int measured;                /* accel_source = "measured" (else "model") */
    int unused_;                 /* spelled out: no padding, so a state's parameters compare byte for byte */
    double m_L, m_Q, L, g;
    double k_x, k_v, k_R, k_Omega, k_q, k_omega;
    double J[3][3], J_inv[3][3];
    double r[QL_N][3];           /* attach[j].r */
    double P_pinv[3 * QL_N][6];
} LoadParams;

/* The plant's signals the law reads, X(group, name, dimensions) for the input ctrl reads as
   <group>.<name> (load.a, load.dOmega for accel_source = "measured"), in the interface's order */
#define LOAD_MEASURED(X) X(load, x, [3]) X(load, v, [3]) X(load, R, [3][3]) X(load, Omega, [3]) X(load, a, [3]) \
    X(load, dOmega, [3]) X(cable, q, [QL_N][3]) X(cable, omega, [QL_N][3])
#define LOAD_MEASURED_FIELD_(group, name, dims) double name dims;
typedef struct { LOAD_MEASURED(LOAD_MEASURED_FIELD_) } LoadMeasured;

/* The law's outputs, X(name, dimensions) for the output ctrl.<name>, in the interface's order */
#define LOAD_OUTPUTS(X) X(u, [QL_N][3]) X(q_d, [QL_N][3]) X(w_d, [QL_N][3]) X(dw_d, [QL_N][3]) X(mu_d, [QL_N][3]) \
    X(mu, [QL_N][3]) X(e_q, [QL_N][3]) X(e_omega, [QL_N][3]) X(e_x, [3]) X(e_v, [3]) X(e_R, [3]) X(e_Omega, [3]) \
    X(F, [3]) X(M, [3]) X(a, [3]) X(dOmega, [3])
#define LOAD_OUTPUT_FIELD_(name, dims) double name dims;
typedef struct { LOAD_OUTPUTS(LOAD_OUTPUT_FIELD_) } LoadOutputs;

/* J, J_inv and P_pinv from J_L and p->r (set first); LOAD_SINGULAR_INERTIA if J_L has no inverse */
int load_params(LoadParams *p, const double J_L[3][3]);

/* The block's evaluate: the input checks (finite; rotations and unit vectors clearly within
   LOAD_MANIFOLD_TOL, else LOAD_OFF_MANIFOLD for the caller to decide), then the law; out is
   written only if the checks pass. */
int load_evaluate(const LoadParams *p, const LoadMeasured *s, const RefSignals *d, LoadOutputs *out);

/* The law alone (inputs known finite; on their manifolds by the caller's judgement). */
int load_law(const LoadParams *p, const LoadMeasured *s, const RefSignals *d, LoadOutputs *out);

#endif
