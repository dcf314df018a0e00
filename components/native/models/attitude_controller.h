/* The AttitudeController's saved state: its kernel's parameters and memories (attitude_law.h). */
#ifndef QL_ATTITUDE_CONTROLLER_H
#define QL_ATTITUDE_CONTROLLER_H

#include "attitude_law.h"

typedef struct {
    AttitudeParams params;
    AttitudeState memory;     /* the differentiator's memories `before` and `mem` */
    double clock;             /* when evaluate samples: the start time, then t + h of the last step
                                 tried (a failed one too, as the Python block's _clock) */
} ModelState;

#endif
