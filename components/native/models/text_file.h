/* Reading a file a model or its host is given (a table, the start values, an exported copy's
   GUID), as untrusted input: only a regular file is opened (a FIFO, a device or a folder is
   refused from its metadata, so nothing blocks), and only up to a size cap (so nothing endless
   fills the memory). The reasons given quote nothing of the file's content. */
#ifndef QL_TEXT_FILE_H
#define QL_TEXT_FILE_H

#include <stddef.h>

typedef enum { QL_FILE_READ, QL_FILE_ABSENT, QL_FILE_REFUSED } QlFileStatus;

/* The whole file at `path`, at most `cap` bytes (the limit `cap_name` sets), NUL-terminated (the
   caller frees it), its length in *size. Else NULL: QL_FILE_ABSENT when no file has that name,
   QL_FILE_REFUSED otherwise, with the reason in `why` ("not a regular file: a FIFO", "70000000
   bytes, more than <cap_name> = 67108864", or the system's text for an error opening or reading
   it), as components/text_file.py words it. */
char *ql_read_file(const char *path, size_t cap, const char *cap_name, size_t *size, QlFileStatus *status, char *why,
                   size_t why_size);

#endif
