/* The Disturbance's saved state: which profile it publishes. Its table is not saved (it hangs
   from Model.extra and is read again from its file when a state is restored). */
#ifndef QL_DISTURBANCE_H
#define QL_DISTURBANCE_H

typedef struct {
    int profile;               /* index in disturbance.c's PROFILES */
} ModelState;

#endif
