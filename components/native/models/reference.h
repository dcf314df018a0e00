/* The Reference's hidden state: its trajectory's parameters, built by model_setup. */
#ifndef QL_REFERENCE_H
#define QL_REFERENCE_H

#include "trajectory.h"

typedef struct {
    TrajectoryParams p;
} ModelState;

#endif
