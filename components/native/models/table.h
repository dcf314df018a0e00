/* A table of numbers read from a CSV file, as components/tables.py reads it (table.c): a header
   naming the columns in any order, one row per line after it, every value a finite number, the
   first column strictly increasing; blank lines and '#' lines skipped. The Disturbance's gust
   table is one; a route of waypoints is another. */
#ifndef QL_TABLE_H
#define QL_TABLE_H

#include <stddef.h>

#define QL_TABLE_MAX_COLUMNS 32

/* rows of the columns in the order they were asked for, row-major */
typedef struct {
    size_t n, width;
    double v[];
} QlTable;

/* The table in the file `given` (as given, else a relative name inside `resources`) of the
   NULL-terminated `columns`, read if it is a regular file of at most `cap` bytes (the limit
   `cap_name` sets); free() it. NULL with "<given>: <what is wrong>" in text. */
QlTable *ql_read_table(const char *given, const char *resources, const char *const *columns, size_t cap,
                       const char *cap_name, char *text, size_t size);

/* numpy.interp(x, column 0, column k): linear, the end values held outside */
double ql_table_interp(const QlTable *t, double x, int k);

#endif
