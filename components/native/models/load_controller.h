/* The LoadController's hidden state: what model_setup builds from the parameters. */
#ifndef QL_LOAD_CONTROLLER_H
#define QL_LOAD_CONTROLLER_H

#include "load_law.h"

typedef struct {
    LoadParams law;
    LoadOutputs rest;         /* the rest command: the outputs while the inputs are not valid yet */
} ModelState;

#endif
