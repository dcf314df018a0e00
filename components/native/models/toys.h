/* The toy models have no hidden state. */
#ifndef QL_TOYS_H
#define QL_TOYS_H
typedef struct { int none_; } ModelState;
#endif
