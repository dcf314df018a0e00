/* The Reference's trajectories (trajectory.c): Trajectory.evaluate of components/control/reference.py
   on a TrajectoryParams that the Reference model builds from its parameters, into the ref.* signals
   that the Reference publishes and the LoadController reads. */
#ifndef QL_TRAJECTORY_H
#define QL_TRAJECTORY_H

enum { TRAJ_OK = 0, TRAJ_BAD_KIND = 1 };
enum { TRAJ_PAPER, TRAJ_HOVER, TRAJ_LINE, TRAJ_CIRCLE };    /* reference.py TRAJECTORIES' order */

typedef struct {
    int kind;
    int tangent;             /* the heading follows the path's tangent (else it is the fixed yaw) */
    int fade;                /* the smooth start fades `offset` out over the ramp */
    int unused_;             /* spelled out: no padding, so a state's parameters compare byte for byte */
    double ramp_time;        /* 0: no smooth start */
    double yaw, speed, radius, center[3];
    double direction[3];     /* the line's unit direction (0 for the other kinds) */
    double offset[3];        /* ramp_from - path(0) */
    double turn;             /* the start heading's offset that fades out with the ramp (0: none) */
} TrajectoryParams;

/* The ref.* signals, the Reference's outputs and the LoadController's inputs: X(name, dimensions)
   for each, in the interfaces' order (reference_outputs), so both models copy them by name. */
#define REF_SIGNALS(X) X(x, [3]) X(v, [3]) X(a, [3]) X(j, [3]) X(s, [3]) X(R, [3][3]) X(Omega, [3]) \
    X(dOmega, [3]) X(ddOmega, [3]) X(dddOmega, [3])
#define REF_SIGNAL_FIELD_(name, dims) double name dims;
typedef struct { REF_SIGNALS(REF_SIGNAL_FIELD_) } RefSignals;

/* The signals at time t; TRAJ_BAD_KIND for a kind this file does not know */
int trajectory_evaluate(const TrajectoryParams *p, double t, RefSignals *out);

#endif
