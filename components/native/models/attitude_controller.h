/* The AttitudeController's saved state: the buffers of its kernel (components/native/attitude.c),
   laid out as that file's enums say (model_setup checks the sizes against attitude_layout). */
#ifndef QL_ATTITUDE_CONTROLLER_H
#define QL_ATTITUDE_CONTROLLER_H

#define ATT_N_PARAMS 22
#define ATT_N_MEMORY 20

typedef struct {
    double params[ATT_N_PARAMS];        /* gains, limits, tolerances, the unit heading, J_Q */
    double memory[2 * ATT_N_MEMORY];    /* the differentiator's memories `before` and `mem` */
    double clock;                       /* when evaluate samples: the start time, then t + h of the last step
                                           tried (a failed one too, as the Python block's _clock) */
} ModelState;

#endif
