/* The elastic plant's state as the FMU keeps it: the constants and state of the kernel
   components/native/plant.c (plant_kernel.h) and what the block remembers between steps. Plain
   data: the host copies it to save a state. */
#ifndef QL_PLANT_H
#define QL_PLANT_H

#include "cable_compression.h"
#include "plant_kernel.h"

typedef struct {
    PlantConstants k;
    PlantState s;                 /* principal frames */
    double max_step;              /* integrator.max_step */
    double h_stable;              /* the largest stable sub-step (cartesian.py) */
    CompressionEpisode compression[QL_N]; /* cable j's (ql_note_compression) */
} ModelState;

#endif
