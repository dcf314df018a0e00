/* What an instance of a native FMU is beside its model, whatever FMI version hosts it: its mode in
   the life cycle, the flags a saved FMU state carries besides the model's own part, and the check
   a state gets before it is installed. No FMI type appears here, so each FMI binding uses it as it
   is. */
#ifndef QL_INSTANCE_H
#define QL_INSTANCE_H

#include <stddef.h>
#include <stdint.h>

#include "model.h"

typedef enum { MODE_INSTANTIATED, MODE_INITIALIZATION, MODE_STEP, MODE_TERMINATED, MODE_ERROR, N_MODES } Mode;
extern const char *const QL_MODE_NAMES[N_MODES];

/* what a saved FMU state holds besides the model's values and state */
typedef struct {
    uint32_t mode;              /* a Mode; fixed width, as it is read back from bytes */
    int32_t failed;             /* a step was rejected: no step until a state is restored or a reset */
    int32_t stale;              /* feedthrough outputs need recomputing before a get */
    int32_t unused_;            /* spelled out: no padding bytes in a state */
    double start_time;
} Flow;

/* the part of Model that a saved state copies: the values, the clock, the flags and `st` */
#define MODEL_SAVED offsetof(Model, resources)

/* Whether a state may be installed: its flow and its model's saved part (in m, whose host fields
   are the instance's) checked as strictly as set-up checks parameters: every flag and the mode in
   range and consistent, every String terminated, the times finite, and, for an initialised model,
   the parameters valid (model_validate) and the model's own state sound (model_validate_state).
   0, or 1 with the first problem in `why`, naming the field. */
int ql_state_problem(const Flow *f, const Model *m, char *why, size_t size);

/* After a step to t or an evaluation: QL_OK when every Real output is finite, else a NumericalError
   naming the first that is not and its value (components/block.py check_outputs, in its words) */
QlStatus ql_check_outputs(Model *m, double t);

#endif
