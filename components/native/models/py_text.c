/* Python's text rules in C (py_text.h). The character tables are those of the Python the blocks
   run on (3.11, Unicode 14.0): tests/components/test_native_py_text.py holds them to unicodedata. */
#include "py_text.h"

#include <locale.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* -- UTF-8 --------------------------------------------------------------------------------------- */

int ql_utf8_decode(const char *s, size_t n, unsigned *cp) {
    const unsigned char *u = (const unsigned char *)s;
    unsigned c = u[0];
    if (c < 0x80) {
        *cp = c;
        return 1;
    }
    int len = c >= 0xC2 && c <= 0xDF ? 2 : c >= 0xE0 && c <= 0xEF ? 3 : c >= 0xF0 && c <= 0xF4 ? 4 : 0;
    if (!len) return 0;
    /* the second byte's range excludes overlong forms, surrogates and code points past U+10FFFF */
    unsigned lo = c == 0xE0 ? 0xA0 : c == 0xF0 ? 0x90 : 0x80, hi = c == 0xED ? 0x9F : c == 0xF4 ? 0x8F : 0xBF;
    unsigned value = c & (0x7Fu >> len);
    for (int k = 1; k < len; k++) {
        if ((size_t)k >= n) return -4;
        unsigned b = u[k];
        if (k == 1 ? b < lo || b > hi : (b & 0xC0) != 0x80) return -k;
        value = value << 6 | (b & 0x3F);
    }
    *cp = value;
    return len;
}

/* one code point of s[at, n) (an invalid byte counts as one character, itself) */
static int next_char(const char *s, size_t at, size_t n, unsigned *cp) {
    int len = ql_utf8_decode(s + at, n - at, cp);
    if (len > 0) return len;
    *cp = 0xFFFFFFFFu;
    return 1;
}

/* -- character classes --------------------------------------------------------------------------- */

int ql_is_space(unsigned c) {
    return (c >= 0x09 && c <= 0x0D) || (c >= 0x1C && c <= 0x20) || c == 0x85 || c == 0xA0 || c == 0x1680
        || (c >= 0x2000 && c <= 0x200A) || c == 0x2028 || c == 0x2029 || c == 0x202F || c == 0x205F || c == 0x3000;
}

/* str.isprintable() is false for these assigned code points above U+007F (categories Cc, Cf, Zs, Zl, Zp,
   Cs, Co); unassigned ones (Cn) Python also escapes, this table does not know them */
static const unsigned NOT_PRINTABLE[][2] = {
    {0x80, 0xa0}, {0xad, 0xad}, {0x600, 0x605}, {0x61c, 0x61c}, {0x6dd, 0x6dd}, {0x70f, 0x70f},
    {0x890, 0x891}, {0x8e2, 0x8e2}, {0x1680, 0x1680}, {0x180e, 0x180e}, {0x2000, 0x200f}, {0x2028, 0x202f},
    {0x205f, 0x2064}, {0x2066, 0x206f}, {0x3000, 0x3000}, {0xd800, 0xf8ff}, {0xfeff, 0xfeff}, {0xfff9, 0xfffb},
    {0x110bd, 0x110bd}, {0x110cd, 0x110cd}, {0x13430, 0x13438}, {0x1bca0, 0x1bca3}, {0x1d173, 0x1d17a},
    {0xe0001, 0xe0001}, {0xe0020, 0xe007f}, {0xf0000, 0xffffd}, {0x100000, 0x10fffd}};

static int printable(unsigned c) {
    if (c < 0x7F) return c >= 0x20;
    for (size_t k = 0; k < sizeof NOT_PRINTABLE / sizeof NOT_PRINTABLE[0]; k++)
        if (c >= NOT_PRINTABLE[k][0] && c <= NOT_PRINTABLE[k][1]) return 0;
    return c != 0x7F;
}

/* the zeros of the decimal digit runs (category Nd), which float() reads as 0-9 */
static const unsigned DIGIT_ZEROS[] = {
    0x30, 0x660, 0x6f0, 0x7c0, 0x966, 0x9e6, 0xa66, 0xae6, 0xb66, 0xbe6, 0xc66, 0xce6, 0xd66, 0xde6, 0xe50,
    0xed0, 0xf20, 0x1040, 0x1090, 0x17e0, 0x1810, 0x1946, 0x19d0, 0x1a80, 0x1a90, 0x1b50, 0x1bb0, 0x1c40,
    0x1c50, 0xa620, 0xa8d0, 0xa900, 0xa9d0, 0xa9f0, 0xaa50, 0xabf0, 0xff10, 0x104a0, 0x10d30, 0x11066,
    0x110f0, 0x11136, 0x111d0, 0x112f0, 0x11450, 0x114d0, 0x11650, 0x116c0, 0x11730, 0x118e0, 0x11950,
    0x11c50, 0x11d50, 0x11da0, 0x16a60, 0x16ac0, 0x16b50, 0x1d7ce, 0x1d7d8, 0x1d7e2, 0x1d7ec, 0x1d7f6,
    0x1e140, 0x1e2f0, 0x1e950, 0x1fbf0};

static int decimal_digit(unsigned c) {
    for (size_t k = 0; k < sizeof DIGIT_ZEROS / sizeof DIGIT_ZEROS[0]; k++)
        if (c >= DIGIT_ZEROS[k] && c < DIGIT_ZEROS[k] + 10) return (int)(c - DIGIT_ZEROS[k]);
    return -1;
}

/* -- strip and repr ------------------------------------------------------------------------------ */

void ql_strip(const char *s, size_t *at, size_t *n) {
    size_t end = *at + *n, first = end, last = *at;
    unsigned c;
    for (size_t i = *at; i < end;) {
        int len = next_char(s, i, end, &c);
        if (!ql_is_space(c)) {
            if (first == end) first = i;
            last = i + (size_t)len;
        }
        i += (size_t)len;
    }
    *at = first;
    *n = first == end ? 0 : last - first;
}

typedef struct { char *buf; size_t size, at; int cut; } Out;

static void put(Out *o, const char *text, size_t len) {
    if (o->cut) return;
    if (o->at + len + 4 > o->size) {       /* keep room for "..." and the terminator */
        o->cut = 1;
        return;
    }
    memcpy(o->buf + o->at, text, len);
    o->at += len;
}

static void put_char(Out *o, const char *s, size_t len, unsigned c, unsigned quote) {
    char esc[16];
    if (c == quote || c == '\\') {
        esc[0] = '\\';
        esc[1] = (char)c;
        put(o, esc, 2);
    } else if (c == '\t' || c == '\n' || c == '\r') {
        put(o, c == '\t' ? "\\t" : c == '\n' ? "\\n" : "\\r", 2);
    } else if (c == 0xFFFFFFFFu) {         /* not UTF-8: the byte */
        put(o, esc, (size_t)snprintf(esc, sizeof esc, "\\x%02x", (unsigned char)s[0]));
    } else if (printable(c)) {
        put(o, s, len);
    } else {
        const char *form = c <= 0xFF ? "\\x%02x" : c <= 0xFFFF ? "\\u%04x" : "\\U%08x";
        put(o, esc, (size_t)snprintf(esc, sizeof esc, form, c));
    }
}

const char *ql_repr_str(const char *s, size_t n, char *buf, size_t size) {
    Out o = {buf, size, 0, 0};
    int single = memchr(s, '\'', n) != NULL, dbl = memchr(s, '"', n) != NULL;
    unsigned quote = single && !dbl ? '"' : '\'';
    char q = (char)quote;
    put(&o, &q, 1);
    unsigned c;
    for (size_t i = 0; i < n;) {
        int len = next_char(s, i, n, &c);
        put_char(&o, s + i, (size_t)len, c, quote);
        i += (size_t)len;
    }
    put(&o, &q, 1);
    if (o.cut) {
        memcpy(buf + o.at, "...", 3);
        o.at += 3;
    }
    buf[o.at] = '\0';
    return buf;
}

/* -- float() ------------------------------------------------------------------------------------- */

/* float()'s first pass (PyFloat_FromString): ASCII stays, other whitespace becomes ' ', other
   decimal digits their ASCII digit; any other character makes the text no number (0) */
static int to_ascii(const char *s, size_t n, char *out, size_t *len) {
    size_t k = 0;
    unsigned c;
    for (size_t i = 0; i < n;) {
        int l = next_char(s, i, n, &c);
        int d = c < 0x7F ? -2 : decimal_digit(c);
        if (c >= 0x7F && !ql_is_space(c) && d < 0) return 0;
        out[k++] = c < 0x7F ? (char)c : ql_is_space(c) ? ' ' : (char)('0' + d);
        i += (size_t)l;
    }
    *len = k;
    return 1;
}

static int is_digit(char c) { return c >= '0' && c <= '9'; }

static int is_ascii_space(char c) { return c == ' ' || (c >= '\t' && c <= '\r'); }

/* an underscore only between two digits; removed in place */
static int drop_underscores(char *s, size_t *n) {
    size_t k = 0;
    for (size_t i = 0; i < *n; i++) {
        if (s[i] != '_') {
            s[k++] = s[i];
            continue;
        }
        if (i == 0 || !is_digit(s[i - 1]) || i + 1 == *n || !is_digit(s[i + 1])) return 0;
    }
    *n = k;
    return 1;
}

static int word_at(const char *s, size_t n, const char *word) {
    size_t len = strlen(word);
    if (n != len) return 0;
    for (size_t i = 0; i < len; i++)
        if ((s[i] | 0x20) != word[i]) return 0;
    return 1;
}

static size_t digits(const char *s, size_t n, size_t at) {
    while (at < n && is_digit(s[at])) at++;
    return at;
}

/* [sign] (inf | infinity | nan | digits [. [digits]] | . digits) [(e|E) [sign] digits], the whole text */
static int float_syntax(const char *s, size_t n) {
    size_t at = n && (s[0] == '+' || s[0] == '-');
    if (word_at(s + at, n - at, "inf") || word_at(s + at, n - at, "infinity") || word_at(s + at, n - at, "nan"))
        return 1;
    size_t int_end = digits(s, n, at), frac_end = int_end;
    if (int_end < n && s[int_end] == '.') frac_end = digits(s, n, int_end + 1);
    if (int_end == at && frac_end <= int_end + 1) return 0;       /* no digit at all */
    at = frac_end;
    if (at < n && (s[at] == 'e' || s[at] == 'E')) {
        size_t e = at + 1 + (at + 1 < n && (s[at + 1] == '+' || s[at + 1] == '-'));
        size_t e_end = digits(s, n, e);
        if (e_end == e) return 0;
        at = e_end;
    }
    return at == n;
}

/* strtod reads the C locale's decimal point: the text gets that one for its '.' */
static double locale_strtod(char *s) {
    const char *point = localeconv()->decimal_point;
    char *dot = strchr(s, '.');
    if (!dot || strcmp(point, ".") == 0) return strtod(s, NULL);
    size_t n = strlen(s), p = strlen(point);
    char *copy = malloc(n + p);
    if (!copy) return strtod(s, NULL);
    size_t head = (size_t)(dot - s);
    memcpy(copy, s, head);
    memcpy(copy + head, point, p);
    memcpy(copy + head + p, dot + 1, n - head);      /* the rest with its terminator */
    double x = strtod(copy, NULL);
    free(copy);
    return x;
}

int ql_parse_float(const char *s, size_t n, double *x) {
    char *t = malloc(n + 1);
    size_t len = 0, at = 0;
    int ok = t && to_ascii(s, n, t, &len);
    while (ok && at < len && is_ascii_space(t[at])) at++;
    while (ok && len > at && is_ascii_space(t[len - 1])) len--;
    if (ok) {
        len -= at;
        memmove(t, t + at, len);
        ok = drop_underscores(t, &len) && float_syntax(t, len);
    }
    if (ok) {
        t[len] = '\0';
        *x = locale_strtod(t);
    }
    free(t);
    return ok;
}

/* -- the kernel parameter ------------------------------------------------------------------------ */

int ql_check_kernel(QlProblemFn problem, void *ctx, const char *value) {
    if (strcmp(value, "native") == 0) return 0;
    char text[QL_MESSAGE_MAX], repr[QL_MESSAGE_MAX - 64];
    if (strcmp(value, "numpy") == 0)
        snprintf(text, sizeof text, "a native FMU computes with its compiled C model only; for kernel = \"numpy\" "
                 "build the python flavour (python -m fmus.build --flavour python)");
    else
        snprintf(text, sizeof text, "%s is not one of native, numpy", ql_repr_str(value, strlen(value), repr, sizeof repr));
    problem(ctx, "kernel", text);
    return 1;
}
