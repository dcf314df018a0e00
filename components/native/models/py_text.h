/* Python's rules for text, where a C model must word or read text exactly as the Python block
   does: repr() of a str, str.strip() and its whitespace, float() of a str, and the check of the
   `kernel` parameter in a native FMU. Text is UTF-8 bytes with a length (a NUL is a character). */
#ifndef QL_PY_TEXT_H
#define QL_PY_TEXT_H

#include <stddef.h>

#include "model.h"

/* The code point of the UTF-8 sequence at s (n bytes left) in *cp and its length in bytes, or 0
   if no valid sequence starts there (what Python's decoder refuses: overlong forms, surrogates,
   beyond U+10FFFF, a cut sequence). */
int ql_utf8_decode(const char *s, size_t n, unsigned *cp);

/* str.isspace() of one code point */
int ql_is_space(unsigned cp);

/* str.strip(): s[*at, *at + *n) shrunk to its part without leading and trailing whitespace */
void ql_strip(const char *s, size_t *at, size_t *n);

/* Python's repr() of the str s[0, n) into buf (size bytes; cut with "..." if longer). */
const char *ql_repr_str(const char *s, size_t n, char *buf, size_t size);

/* Python's float() of a str: 1 with the value in *x, or 0 (ValueError). Independent of the C
   locale's decimal point. */
int ql_parse_float(const char *s, size_t n, double *x);

/* The `kernel` parameter of a block with a native and a numpy kernel, in a native FMU: "native"
   passes, "numpy" is refused with the way to get it, anything else worded as
   components/native/__init__.py check_kernel words it. Returns the number of problems (0, 1). */
int ql_check_kernel(QlProblemFn problem, void *ctx, const char *value);

#endif
