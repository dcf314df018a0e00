/* The one reader of CSV tables (table.h): components/tables.py's read_table in C, with its messages.

   Reading as Python reads it: the whole file (text_file.h says which files are read at all)
   decoded as UTF-8, then csv.reader over its text with the excel dialect; the records (not the
   physical lines: a quoted field may hold a newline) are what read_table's "line" counts.
   Messages name the file as given and quote nothing of its content but the column names. */
#include "table.h"

#include <math.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "model.h"
#include "py_text.h"
#include "text_file.h"

#define FIELD_LIMIT 131072       /* csv.field_size_limit(), in characters */
#define REPR_MAX 512             /* a quoted field in a message: longer ones are cut with "..." */

/* a table problem: "<the file as given>: <what>" */
typedef struct {
    const char *path;
    char *text;
    size_t size;
    const char *const *columns;
    int width;                 /* how many columns */
} Problem;

static int bad(Problem *p, const char *fmt, ...) QL_PRINTF_LIKE(2, 3);
static int bad(Problem *p, const char *fmt, ...) {
    int at = snprintf(p->text, p->size, "%s: ", p->path);
    if (at < 0 || (size_t)at >= p->size) return 1;
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->text + at, p->size - (size_t)at, fmt, ap);
    va_end(ap);
    return 1;
}

static int unreadable(Problem *p, const char *why) { return bad(p, "cannot be read as a CSV table (%s)", why); }

/* -- the file's bytes --------------------------------------------------------------------------- */

static int is_absolute(const char *path) {
    return path[0] == '/' || path[0] == '\\' || (path[0] && path[1] == ':');
}

/* the file as given, else a relative name inside the resources folder; what refuses it is said
   for the name as given */
static char *file_bytes(const char *given, const char *resources, size_t cap, const char *cap_name, size_t *n,
                        Problem *p) {
    char why[512];
    QlFileStatus status;
    char *bytes = ql_read_file(given, cap, cap_name, n, &status, why, sizeof why);
    if (!bytes && status == QL_FILE_ABSENT && !is_absolute(given) && resources && resources[0]) {
        char *inside = malloc(strlen(resources) + strlen(given) + 2), other[512];
        if (inside) {
            sprintf(inside, "%s/%s", resources, given);
            bytes = ql_read_file(inside, cap, cap_name, n, &status, other, sizeof other);
            if (status != QL_FILE_ABSENT) memcpy(why, other, sizeof why);
            free(inside);
        }
    }
    if (!bytes) unreadable(p, why);
    return bytes;
}

/* -- UTF-8, as Python decodes the file ---------------------------------------------------------- */

/* the first byte at which bytes [0, n) stop being UTF-8 (Python's UnicodeDecodeError.start) */
static int utf8_problem(const char *b, size_t n, Problem *p) {
    for (size_t i = 0; i < n;) {
        unsigned cp;
        int len = ql_utf8_decode(b + i, n - i, &cp);
        if (len <= 0) {
            char why[128];
            snprintf(why, sizeof why, "not UTF-8 text: byte %zu is invalid", i);
            return unreadable(p, why);
        }
        i += (size_t)len;
    }
    return 0;
}

/* -- csv.reader --------------------------------------------------------------------------------- */

typedef struct {
    size_t at, len;
} Span;

typedef struct {
    char *chars;               /* every field's characters, one field after another */
    size_t n_chars;
    Span *fields;              /* into chars */
    size_t n_fields, cap_fields;
    Span *records;             /* into fields: the first, how many */
    size_t n_records, cap_records;
    size_t field_at, field_chars, record_at;
    int state;
} Csv;

enum { START_RECORD, START_FIELD, IN_FIELD, IN_QUOTED_FIELD, QUOTE_IN_QUOTED_FIELD, EAT_CRNL };
#define EOL (-1)                 /* the end of a line, after its characters */

static int append(Span **a, size_t *n, size_t *cap, Span x) {
    if (*n == *cap) {
        size_t more = *cap ? 2 * *cap : 64;
        Span *grown = realloc(*a, more * sizeof **a);
        if (!grown) return 0;
        *a = grown;
        *cap = more;
    }
    (*a)[(*n)++] = x;
    return 1;
}

static int add_char(Csv *c, int ch, Problem *p) {
    if ((ch & 0xC0) != 0x80) {                    /* a character starts (not a UTF-8 continuation) */
        if (c->field_chars >= FIELD_LIMIT) {
            char why[64];
            snprintf(why, sizeof why, "field larger than field limit (%d)", FIELD_LIMIT);
            return unreadable(p, why);
        }
        c->field_chars++;
    }
    c->chars[c->n_chars++] = (char)ch;
    return 0;
}

static int save_field(Csv *c, Problem *p) {
    Span f = {c->field_at, c->n_chars - c->field_at};
    c->field_at = c->n_chars;
    c->field_chars = 0;
    return append(&c->fields, &c->n_fields, &c->cap_fields, f) ? 0 : unreadable(p, "out of memory");
}

static int end_record(Csv *c, Problem *p) {
    Span r = {c->record_at, c->n_fields - c->record_at};
    c->record_at = c->n_fields;
    return append(&c->records, &c->n_records, &c->cap_records, r) ? 0 : unreadable(p, "out of memory");
}

/* the end of a field at a delimiter (next: START_FIELD), a newline or the line's end */
static int field_ends(Csv *c, int ch, Problem *p) {
    c->state = ch == ',' ? START_FIELD : ch == EOL ? START_RECORD : EAT_CRNL;
    return save_field(c, p);
}

/* one character of the excel dialect's state machine (delimiter ',', quote '"' doubled inside
   quotes, not strict). EAT_CRNL meets nothing but the rest of a line ending and EOL here, as
   lines end at every newline. */
static int csv_char(Csv *c, int ch, Problem *p) {
    int newline = ch == '\n' || ch == '\r' || ch == EOL;
    switch (c->state) {
        case START_RECORD:
            if (ch == EOL) return 0;                  /* an empty line: a record of no fields */
            if (newline) {
                c->state = EAT_CRNL;
                return 0;
            }
            c->state = START_FIELD;
            /* fall through */
        case START_FIELD:
            if (newline || ch == ',') return field_ends(c, ch, p);
            if (ch == '"') {
                c->state = IN_QUOTED_FIELD;
                return 0;
            }
            c->state = IN_FIELD;
            return add_char(c, ch, p);
        case IN_FIELD:
            return newline || ch == ',' ? field_ends(c, ch, p) : add_char(c, ch, p);
        case IN_QUOTED_FIELD:
            if (ch == EOL) return 0;                  /* the newline itself was a character of the field */
            if (ch != '"') return add_char(c, ch, p);
            c->state = QUOTE_IN_QUOTED_FIELD;
            return 0;
        case QUOTE_IN_QUOTED_FIELD:
            if (newline || ch == ',') return field_ends(c, ch, p);
            c->state = ch == '"' ? IN_QUOTED_FIELD : IN_FIELD;
            return add_char(c, ch, p);
        default:                                      /* EAT_CRNL */
            if (ch == EOL) c->state = START_RECORD;
            return 0;
    }
}

/* where the line starting at i ends, as a file opened with newline="" splits lines: after "\n",
   "\r\n", or a "\r" not followed by "\n" */
static size_t line_end(const char *b, size_t n, size_t i) {
    for (; i < n; i++) {
        if (b[i] == '\n') return i + 1;
        if (b[i] == '\r') return i + 1 < n && b[i + 1] == '\n' ? i + 2 : i + 1;
    }
    return n;
}

/* every record, as list(csv.reader(file)) gives them */
static int csv_records(const char *b, size_t n, Csv *c, Problem *p) {
    c->chars = malloc(n + 1);
    if (!c->chars) return unreadable(p, "out of memory");
    for (size_t i = 0; i < n;) {
        for (size_t end = line_end(b, n, i); i < end; i++)
            if (csv_char(c, (unsigned char)b[i], p)) return 1;
        if (csv_char(c, EOL, p)) return 1;
        if (c->state == START_RECORD && end_record(c, p)) return 1;
    }
    /* the file ends inside quotes: the field and its record end there */
    if (c->state == IN_QUOTED_FIELD) return save_field(c, p) || end_record(c, p);
    return 0;
}

static void csv_free(Csv *c) {
    free(c->chars);
    free(c->fields);
    free(c->records);
}

/* -- read_table's checks ------------------------------------------------------------------------ */

/* field f of the records, stripped */
static Span stripped(const Csv *c, size_t f) {
    Span s = c->fields[f];
    ql_strip(c->chars, &s.at, &s.len);
    return s;
}

static int span_is(const Csv *c, Span s, const char *word) {
    return s.len == strlen(word) && memcmp(c->chars + s.at, word, s.len) == 0;
}

static int spans_equal(const Csv *c, Span a, Span b) {
    return a.len == b.len && memcmp(c->chars + a.at, c->chars + b.at, a.len) == 0;
}

/* not blank (some field not only whitespace) and not a comment (the first field starts with '#') */
static int kept(const Csv *c, Span r) {
    int blank = 1;
    for (size_t f = r.at; f < r.at + r.len; f++) blank = blank && stripped(c, f).len == 0;
    if (blank) return 0;
    Span first = stripped(c, r.at);
    return first.len == 0 || c->chars[first.at] != '#';
}

static const char *repr(const Csv *c, Span s, char buf[REPR_MAX]) {
    return ql_repr_str(c->chars + s.at, s.len, buf, REPR_MAX);
}

static const char *column(const Problem *p, int k, char buf[REPR_MAX]) {
    return ql_repr_str(p->columns[k], strlen(p->columns[k]), buf, REPR_MAX);
}

/* order[k]: the field of column k in the header record h */
static int header_order(const Csv *c, Span h, int *order, Problem *p) {
    char names[512], name[REPR_MAX];
    ql_join(p->columns, names, sizeof names);
    for (size_t f = h.at; f < h.at + h.len; f++) {
        Span s = stripped(c, f);
        int k = 0, count = 0;
        while (p->columns[k] && !span_is(c, s, p->columns[k])) k++;
        if (!p->columns[k])
            return bad(p, "field %zu of the header is not a column name; allowed: %s", f - h.at + 1, names);
        for (size_t g = h.at; g < h.at + h.len; g++) count += spans_equal(c, s, stripped(c, g));
        if (count > 1) return bad(p, "column %s appears twice in the header", repr(c, s, name));
        order[k] = (int)(f - h.at);
    }
    for (int k = 0; k < p->width; k++) {
        size_t f = h.at;
        while (f < h.at + h.len && !span_is(c, stripped(c, f), p->columns[k])) f++;
        if (f == h.at + h.len)
            return bad(p, "column %s is missing; the header must name %s (any order)", column(p, k, name), names);
    }
    return 0;
}

/* the row of record r (line `line`) in the columns' order into v */
static int row_values(const Csv *c, Span r, size_t line, const int *order, double *v, Problem *p) {
    char name[REPR_MAX];
    if (r.len != (size_t)p->width)       /* the header has them all, once each */
        return bad(p, "line %zu has %zu fields, the header has %d", line, r.len, p->width);
    for (int k = 0; k < p->width; k++) {
        Span s = c->fields[r.at + (size_t)order[k]];
        if (!ql_parse_float(c->chars + s.at, s.len, &v[k]))
            return bad(p, "line %zu, column %s: not a number", line, column(p, k, name));
        if (!isfinite(v[k]))
            return bad(p, "line %zu, column %s: not a finite number; values must be finite", line,
                       column(p, k, name));
    }
    return 0;
}

static int table_rows(const Csv *c, QlTable **out, Problem *p) {
    char names[512];
    size_t r = 0, prev_line = 0, w = (size_t)p->width;
    while (r < c->n_records && !kept(c, c->records[r])) r++;
    if (r == c->n_records)
        return bad(p, "is empty; it needs a header naming %s", ql_join(p->columns, names, sizeof names));
    int order[QL_TABLE_MAX_COLUMNS];
    if (header_order(c, c->records[r], order, p)) return 1;
    QlTable *t = malloc(sizeof *t + (c->n_records - r) * w * sizeof(double));
    if (!t) return unreadable(p, "out of memory");
    t->n = 0;
    t->width = w;
    for (r++; r < c->n_records; r++) {
        if (!kept(c, c->records[r])) continue;
        double *v = t->v + w * t->n;
        int wrong = row_values(c, c->records[r], r + 1, order, v, p);
        if (!wrong && t->n && !(v[0] > v[-(ptrdiff_t)w]))
            wrong = bad(p, "line %zu: its %s does not follow line %zu's; %s must increase strictly", r + 1,
                        p->columns[0], prev_line, p->columns[0]);
        if (wrong) {
            free(t);
            return 1;
        }
        t->n++;
        prev_line = r + 1;
    }
    if (!t->n) {
        free(t);
        return bad(p, "has a header but no data rows");
    }
    *out = t;
    return 0;
}

QlTable *ql_read_table(const char *given, const char *resources, const char *const *columns, size_t cap,
                       const char *cap_name, char *text, size_t size) {
    Problem p = {given, text, size, columns, 0};
    while (columns[p.width]) p.width++;
    if (p.width < 1 || p.width > QL_TABLE_MAX_COLUMNS) {
        bad(&p, "a table of %d columns is asked for; 1 to %d are read", p.width, QL_TABLE_MAX_COLUMNS);
        return NULL;
    }
    size_t n = 0;
    char *bytes = file_bytes(given, resources, cap, cap_name, &n, &p);
    Csv c;
    memset(&c, 0, sizeof c);
    QlTable *t = NULL;
    if (bytes && !utf8_problem(bytes, n, &p) && !csv_records(bytes, n, &c, &p)) table_rows(&c, &t, &p);
    csv_free(&c);
    free(bytes);
    return t;
}

/* -- interpolation ------------------------------------------------------------------------------ */

double ql_table_interp(const QlTable *tab, double t, int k) {
    const double *v = tab->v;
    size_t n = tab->n, w = tab->width;
#define X(j) v[w * (j)]
#define Y(j) v[w * (j) + (size_t)k]
    if (n == 1) return Y(0);
    if (isnan(t)) return t;
    if (t <= X(0)) return Y(0);
    if (t >= X(n - 1)) return Y(n - 1);
    size_t lo = 0, hi = n - 1;                    /* X(lo) < t < X(hi) */
    while (hi - lo > 1) {
        size_t mid = lo + (hi - lo) / 2;
        if (X(mid) <= t) lo = mid;
        else hi = mid;
    }
    if (X(lo) == t) return Y(lo);
    double slope = (Y(lo + 1) - Y(lo)) / (X(lo + 1) - X(lo)), y = slope * (t - X(lo)) + Y(lo);
    if (isnan(y)) {                               /* numpy: if one direction gives nan, try the other */
        y = slope * (t - X(lo + 1)) + Y(lo + 1);
        if (isnan(y) && Y(lo) == Y(lo + 1)) y = Y(lo);
    }
    return y;
#undef X
#undef Y
}
