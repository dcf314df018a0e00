/* The elastic plant's Cartesian kernel (plant.c): its constants, state and results, sized by QL_N
   (model_layout.h), which the Plant model (models/plant.c) fills and keeps. The inputs are read
   from, and the outputs written to, the model's generated Reals fields. */
#ifndef QUADLOAD_PLANT_KERNEL_H
#define QUADLOAD_PLANT_KERNEL_H

#include "cable.h"

enum { PLANT_OK, PLANT_BAD_PARAMS, PLANT_SINGULAR, PLANT_BAD_INPUT, PLANT_NOT_FINITE };

/* What cartesian.py's CartesianIntegrator computes from PlantParams once. */
typedef struct {
    int order;                  /* 2: Stoermer-Verlet splitting, 4: its Yoshida composition */
    int unused_;                /* spelled out: no padding, so a state's constants compare byte for byte */
    double m_L, m_Q, g;
    double w1, w2;              /* Yoshida weights (w1, w2, w1) */
    Cable cable;
    double I[QL_N + 1][3];      /* principal inertias, load first */
    double V_L[3][3], V_Q[3][3];   /* principal axes of J_L, J_Q (columns) */
    double r[QL_N][3];          /* attachment points, load principal frame */
    double e3_Q[3];             /* thrust axis, quadrotor principal frame */
    double g_vec[3];            /* gravity, inertial */
    double r_body[QL_N][3];     /* attachment points, load body frame (attach[j].r) */
    double J_L[3][3], J_Q[3][3];   /* symmetrised inertias */
} PlantConstants;

/* cartesian.py's state buffer: positions, velocities, attitudes and body angular momenta in the
   principal frames */
typedef struct {
    double x_L[3], v_L[3];
    double x_Q[QL_N][3], v_Q[QL_N][3];
    double R[QL_N + 1][3][3];
    double Pi[QL_N + 1][3];
} PlantState;

/* how far plant_publish found the bodies off their manifolds */
typedef struct {
    double rotation;            /* max |R^T R - I| over every body */
    double unit;                /* max ||q| - 1| over the cables */
} PlantDrift;

/* CartesianIntegrator.step: m sub-steps of hs with the inputs of `in` held. PLANT_BAD_INPUT for a
   NaN or infinite input (s untouched), PLANT_SINGULAR when the damper's solve meets an exactly zero
   pivot (numpy.linalg.solve raises LinAlgError there), PLANT_BAD_PARAMS for another order than 2, 4. */
int plant_step(const PlantConstants *p, const Reals *in, double hs, long m, PlantState *s);

/* What block.py publish computes from the state and the inputs of `in`, into out's output fields,
   and the manifold errors; PLANT_NOT_FINITE when an output is NaN or infinite. */
int plant_publish(const PlantConstants *p, const Reals *in, const PlantState *s, Reals *out, PlantDrift *drift);

#endif
