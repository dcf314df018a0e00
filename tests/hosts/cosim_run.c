/* Runs an OspSystemStructure.xml in libcosim through its C library (libcosimc), with no Python
   in the process, and writes the observed values as CSV on stdout, sampled like quadload's
   recorder (orchestrator/export/libcosim_run.py states the rule).

   usage: cosim_run CONFIG START_NS STOP_NS INTERVAL_NS SAMPLES INSTANCE.VARIABLE...
     rows at START + k * INTERVAL < STOP and at STOP (times in integer nanoseconds, as libcosim
     counts them); SAMPLES: how many samples per variable the observer keeps (at least the
     number of steps of the fastest instance, plus one).
   An output shows its value at the instance's latest communication point <= t, an input the
   value of the instance's step that covers t (the first sample at or after t).
   Exit status: 0 the run reached STOP and every value was read, 1 otherwise, 2 usage.

   The few declarations of libcosimc's public C API that this uses are written here. */
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define NAME_MAX_SIZE 1024  /* libcosimc's SLAVE_NAME_MAX_SIZE */

typedef struct cosim_execution_s cosim_execution;
typedef struct cosim_observer_s cosim_observer;
typedef int64_t cosim_time_point;
typedef int64_t cosim_step_number;
typedef uint32_t cosim_value_reference;
typedef int cosim_slave_index;

enum { TYPE_REAL = 0, TYPE_INTEGER = 1 };
enum { CAUSALITY_INPUT = 0 };
enum { LOG_WARNING = 3 };

typedef struct {
    char name[NAME_MAX_SIZE];
    cosim_slave_index index;
} cosim_slave_info;

typedef struct {
    char name[NAME_MAX_SIZE];
    cosim_value_reference reference;
    int type, causality, variability;
} cosim_variable_description;

typedef struct {
    cosim_time_point current_time;
    int state;
    int error_code;
    double total_average_real_time_factor, rolling_average_real_time_factor, real_time_factor_target;
    int is_real_time_simulation, steps_to_monitor;
} cosim_execution_status;

const char *cosim_last_error_message(void);
void cosim_log_set_output_level(int level);
cosim_execution *cosim_osp_config_execution_create(const char *path, bool start_time_defined, cosim_time_point start);
int cosim_execution_destroy(cosim_execution *execution);
size_t cosim_execution_get_num_slaves(cosim_execution *execution);
int cosim_execution_get_slave_infos(cosim_execution *execution, cosim_slave_info infos[], size_t n);
int cosim_slave_get_num_variables(cosim_execution *execution, cosim_slave_index slave);
int cosim_slave_get_variables(cosim_execution *execution, cosim_slave_index slave,
                              cosim_variable_description variables[], size_t n);
int cosim_execution_get_status(cosim_execution *execution, cosim_execution_status *status);
int cosim_execution_simulate_until(cosim_execution *execution, cosim_time_point target);
cosim_observer *cosim_buffered_time_series_observer_create(size_t buffer_size);
int cosim_observer_start_observing(cosim_observer *observer, cosim_slave_index slave, int type,
                                   cosim_value_reference reference);
int cosim_execution_add_observer(cosim_execution *execution, cosim_observer *observer);
int cosim_observer_destroy(cosim_observer *observer);
int64_t cosim_observer_slave_get_real_samples(cosim_observer *observer, cosim_slave_index slave,
                                              cosim_value_reference reference, cosim_step_number from,
                                              size_t n, double values[], cosim_step_number steps[],
                                              cosim_time_point times[]);
int64_t cosim_observer_slave_get_integer_samples(cosim_observer *observer, cosim_slave_index slave,
                                                 cosim_value_reference reference, cosim_step_number from,
                                                 size_t n, int values[], cosim_step_number steps[],
                                                 cosim_time_point times[]);

typedef struct {
    const char *name;
    cosim_slave_index slave;
    cosim_value_reference reference;
    int integer, input;
    int64_t n;              /* samples read */
    double *values;
    cosim_time_point *times;
} Watched;

static int fail(const char *what)
{
    fprintf(stderr, "cosim_run: %s: %s\n", what, cosim_last_error_message());
    return 0;
}

/* The variable's description in slave `slave`, into w; 1 found (whatever its type), else 0. */
static int describe(cosim_execution *ex, cosim_slave_index slave, const char *variable, Watched *w)
{
    int n = cosim_slave_get_num_variables(ex, slave), j, found = 0;
    cosim_variable_description *vars = calloc(n > 0 ? (size_t)n : 1, sizeof *vars);
    n = cosim_slave_get_variables(ex, slave, vars, n > 0 ? (size_t)n : 0);
    for (j = 0; j < n && !found; j++) {
        found = !strcmp(vars[j].name, variable);
        if (found && (vars[j].type == TYPE_REAL || vars[j].type == TYPE_INTEGER)) {
            w->slave = slave;
            w->reference = vars[j].reference;
            w->integer = vars[j].type == TYPE_INTEGER;
            w->input = vars[j].causality == CAUSALITY_INPUT;
        }
    }
    free(vars);
    return found;
}

/* The slave and variable of "instance.variable" (instance names hold no dot). */
static int find(cosim_execution *ex, const cosim_slave_info *infos, size_t slaves, Watched *w)
{
    const char *dot = strchr(w->name, '.');
    size_t k, length = dot ? (size_t)(dot - w->name) : 0;
    w->slave = -1;
    for (k = 0; dot && k < slaves; k++)
        if (strlen(infos[k].name) == length && !strncmp(infos[k].name, w->name, length)
            && describe(ex, infos[k].index, dot + 1, w))
            break;
    if (w->slave < 0)
        fprintf(stderr, "cosim_run: no Real or Integer variable %s (libcosim observes only these)\n", w->name);
    return w->slave >= 0;
}

static int watch(cosim_execution *ex, cosim_observer *obs, Watched *w, int n)
{
    size_t slaves = cosim_execution_get_num_slaves(ex);
    cosim_slave_info *infos = calloc(slaves ? slaves : 1, sizeof *infos);
    int k, good = cosim_execution_get_slave_infos(ex, infos, slaves) == 0 || fail("slave infos");
    for (k = 0; good && k < n; k++)
        good = find(ex, infos, slaves, &w[k])
               && (cosim_observer_start_observing(obs, w[k].slave, w[k].integer ? TYPE_INTEGER : TYPE_REAL,
                                                  w[k].reference) == 0 || fail(w[k].name));
    free(infos);
    return good;
}

/* Every sample of one variable, from step 0 on. */
static int read_samples(cosim_observer *obs, Watched *w, size_t capacity)
{
    cosim_step_number *steps = calloc(capacity, sizeof *steps);
    int *ints = w->integer ? calloc(capacity, sizeof *ints) : NULL;
    int64_t k;
    w->values = calloc(capacity, sizeof *w->values);
    w->times = calloc(capacity, sizeof *w->times);
    w->n = w->integer
        ? cosim_observer_slave_get_integer_samples(obs, w->slave, w->reference, 0, capacity, ints, steps, w->times)
        : cosim_observer_slave_get_real_samples(obs, w->slave, w->reference, 0, capacity, w->values, steps, w->times);
    for (k = 0; ints && k < w->n; k++)
        w->values[k] = ints[k];
    free(steps);
    free(ints);
    if (w->n <= 0)
        return fail(w->name);
    if ((size_t)w->n >= capacity) {   /* the buffer may have dropped the first samples */
        fprintf(stderr, "cosim_run: %s: more than %zu samples; raise SAMPLES\n", w->name, capacity);
        return 0;
    }
    return 1;
}

/* Outputs: the last sample at or before t; inputs: the first at or after t (clipped to the samples). */
static double value_at(const Watched *w, cosim_time_point t)
{
    int64_t lo = 0, hi = w->n;   /* first index with times > t (outputs) or >= t (inputs) */
    while (lo < hi) {
        int64_t mid = lo + (hi - lo) / 2;
        if (w->input ? w->times[mid] < t : w->times[mid] <= t)
            lo = mid + 1;
        else
            hi = mid;
    }
    if (!w->input)
        lo -= 1;
    return w->values[lo < 0 ? 0 : lo >= w->n ? w->n - 1 : lo];
}

static void csv_name(const char *name)
{
    if (strchr(name, ','))
        printf(",\"%s\"", name);
    else
        printf(",%s", name);
}

static void write_rows(const Watched *w, int n, cosim_time_point start, cosim_time_point stop,
                       cosim_time_point interval)
{
    cosim_time_point t;
    int k;
    printf("time");
    for (k = 0; k < n; k++)
        csv_name(w[k].name);
    printf("\n");
    for (t = start;; t += interval) {
        if (t >= stop)
            t = stop;
        printf("%.17g", (double)t / 1e9);
        for (k = 0; k < n; k++)
            printf(",%.17g", value_at(&w[k], t));
        printf("\n");
        if (t == stop)
            break;
    }
}

static int simulate(cosim_execution *ex, cosim_time_point stop)
{
    cosim_execution_status status;
    if (cosim_execution_simulate_until(ex, stop) == 1)
        return 1;
    cosim_execution_get_status(ex, &status);
    fprintf(stderr, "cosim_run: the run stopped at t = %.17g s: %s\n", (double)status.current_time / 1e9,
            cosim_last_error_message());
    return 0;
}

int main(int argc, char **argv)
{
    cosim_execution *ex;
    cosim_observer *obs;
    cosim_time_point start, stop, interval;
    size_t capacity;
    Watched *w;
    int n = argc - 6, k, good;
    if (argc < 7) {
        fprintf(stderr, "usage: cosim_run CONFIG START_NS STOP_NS INTERVAL_NS SAMPLES INSTANCE.VARIABLE...\n");
        return 2;
    }
    start = strtoll(argv[2], NULL, 10);
    stop = strtoll(argv[3], NULL, 10);
    interval = strtoll(argv[4], NULL, 10);
    capacity = (size_t)strtoull(argv[5], NULL, 10);
    if (interval <= 0 || stop < start || capacity < 2) {
        fprintf(stderr, "cosim_run: need START_NS <= STOP_NS, INTERVAL_NS > 0, SAMPLES >= 2\n");
        return 2;
    }
    cosim_log_set_output_level(LOG_WARNING);
    ex = cosim_osp_config_execution_create(argv[1], false, 0);  /* the file's own start time */
    if (!ex) {
        fail(argv[1]);
        return 1;
    }
    obs = cosim_buffered_time_series_observer_create(capacity);
    w = calloc((size_t)n, sizeof *w);
    for (k = 0; k < n; k++)
        w[k].name = argv[6 + k];
    good = obs && (cosim_execution_add_observer(ex, obs) == 0 || fail("add observer"))
           && watch(ex, obs, w, n) && simulate(ex, stop);
    for (k = 0; good && k < n; k++)
        good = read_samples(obs, &w[k], capacity);
    if (good)
        write_rows(w, n, start, stop, interval);
    for (k = 0; k < n; k++) {
        free(w[k].values);
        free(w[k].times);
    }
    free(w);
    if (cosim_execution_destroy(ex) != 0)
        good = fail("destroy execution");
    if (obs && cosim_observer_destroy(obs) != 0)
        good = fail("destroy observer");
    return good ? 0 : 1;
}
