/* The Reference's hidden state: components/native/reference.c's parameters, built by model_setup. */
#ifndef QL_REFERENCE_H
#define QL_REFERENCE_H

#define REF_PARAMS 17          /* reference.c's p (its header lays it out) */

typedef struct {
    double p[REF_PARAMS];
} ModelState;

#endif
