/* The AttitudeController's step (attitude_law.c): AttitudeLaw and AttitudeController.evaluate of
   components/control/attitude.py on named structs, which the AttitudeController model fills from
   its parameters and inputs and copies into its outputs. */
#ifndef QL_ATTITUDE_LAW_H
#define QL_ATTITUDE_LAW_H

enum { ATT_OK = 0, ATT_NONFINITE = 1, ATT_OFF_MANIFOLD = 2 };

#define ATT_MANIFOLD_TOL 1e-6    /* components/manifold.py: how far quad.R may be from a rotation */
/* the kernel flags quad.R a little inside ATT_MANIFOLD_TOL and the caller decides with
   manifold.py's rule: its sums of products and numpy's may round apart (~1e-16), far below this margin */
#define ATT_ROTATION_FLAG_TOL (ATT_MANIFOLD_TOL - 1e-12)
#define ATT_PARALLEL_TOL 1e-6    /* attitude.py PARALLEL_TOL: |b3 x b1| below this gives no b2 */

/* AttitudeParams, with the heading normalized and J_Q as PlantParams keeps it, 0.5 (J + J^T) */
typedef struct {
    double k_R, k_Omega, eps, tau_d, f_min, f_max, M_max, u_min;
    double b1[3];
    double J_Q[3][3];
} AttitudeParams;

/* AttitudeLaw.initial_memory and what desired() makes of it: samples = 0 is the initial memory
   (t and R_d None there) */
typedef struct {
    double t;
    int samples;
    double R_d[3][3], Omega_d[3], dOmega_d[3], b3[3];
} AttitudeMemory;

/* AttitudeController._before and _mem: the hidden state */
typedef struct {
    AttitudeMemory before, mem;
} AttitudeState;

typedef struct {
    double u[3], R[3][3], Omega[3];      /* u, quad.R, quad.Omega */
} AttitudeInputs;

typedef struct {
    double f, M[3], e_R[3], e_Omega[3], b3_d[3];     /* quad.f, quad.M, e_R, e_Omega, b3_d */
} AttitudeOutputs;

/* The two memories of AttitudeLaw.initial_memory */
void attitude_init(AttitudeState *s);

/* AttitudeController.evaluate at clock t up to its manifold check: ATT_NONFINITE (nothing changed)
   if an input is NaN or Inf; the sample rule (a new clock moves mem to before, the same clock
   replaces mem) and AttitudeLaw.desired; ATT_OFF_MANIFOLD (mem updated, out not written) if quad.R
   is not clearly a rotation (ATT_ROTATION_FLAG_TOL), else the law's outputs. */
int attitude_step(const AttitudeParams *p, AttitudeState *s, double t, const AttitudeInputs *in,
                  AttitudeOutputs *out);

/* After ATT_OFF_MANIFOLD: the law's outputs for quad.R and quad.Omega as given */
void attitude_law(const AttitudeParams *p, const AttitudeState *s, const AttitudeInputs *in, AttitudeOutputs *out);

/* After ATT_OFF_MANIFOLD: the outputs for the quadrotor at its desired attitude, not turning */
void attitude_at_desired(const AttitudeParams *p, const AttitudeState *s, const AttitudeInputs *in,
                         AttitudeOutputs *out);

#endif
