/* ql_read_file (text_file.h): the metadata first, then a bounded read of what was opened. */
#define _POSIX_C_SOURCE 200809L    /* stat, fstat, open with O_NONBLOCK, fdopen: POSIX beyond C99 */

#include "text_file.h"
#include "portable.h"

#include <errno.h>
#include <fcntl.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <sys/types.h>
#include <unistd.h>

#ifndef O_NONBLOCK
#define O_NONBLOCK 0               /* where the flag is unknown (Windows) there are no FIFOs to block on */
#endif

static const char *kind(const struct stat *st) {
    if (S_ISDIR(st->st_mode)) return "a folder";
#ifdef S_ISFIFO
    if (S_ISFIFO(st->st_mode)) return "a FIFO";
#endif
    if (S_ISCHR(st->st_mode)) return "a character device";
#ifdef S_ISBLK
    if (S_ISBLK(st->st_mode)) return "a block device";
#endif
#ifdef S_ISSOCK
    if (S_ISSOCK(st->st_mode)) return "a socket";
#endif
    return "neither a file nor a folder";
}

static void *refuse(QlFileStatus *status, QlFileStatus s, char *why, size_t why_size, const char *fmt, ...)
    QL_PRINTF_LIKE(5, 6);
static void *refuse(QlFileStatus *status, QlFileStatus s, char *why, size_t why_size, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(why, why_size, fmt, ap);
    va_end(ap);
    *status = s;
    return NULL;
}

/* whether st is a regular file within cap; else the reason */
static int acceptable(const struct stat *st, size_t cap, const char *cap_name, QlFileStatus *status, char *why,
                      size_t why_size) {
    if (!S_ISREG(st->st_mode))
        return refuse(status, QL_FILE_REFUSED, why, why_size, "not a regular file: %s", kind(st)) != NULL;
    if ((unsigned long long)st->st_size > (unsigned long long)cap)
        return refuse(status, QL_FILE_REFUSED, why, why_size, "%llu bytes, more than %s = %llu",
                      (unsigned long long)st->st_size, cap_name, (unsigned long long)cap) != NULL;
    return 1;
}

/* At most cap + 1 bytes of fh (one more than allowed shows a file that grew after its stat),
   NUL-terminated; NULL when memory runs out. */
static char *bounded_read(FILE *fh, size_t cap, size_t expected, size_t *size) {
    size_t room = (expected < cap ? expected : cap) + 1, n = 0;
    char *buf = malloc(room + 1);
    while (buf) {
        n += fread(buf + n, 1, room - n, fh);
        if (n < room || n > cap) break;
        size_t more = room > cap / 2 ? cap + 1 : room * 2;
        char *bigger = realloc(buf, more + 1);
        if (!bigger) free(buf);
        buf = bigger;
        room = more;
    }
    if (buf) buf[n] = '\0';
    *size = n;
    return buf;
}

char *ql_read_file(const char *path, size_t cap, const char *cap_name, size_t *size, QlFileStatus *status, char *why, size_t why_size) {
    struct stat st;
    if (stat(path, &st) != 0)
        return refuse(status, errno == ENOENT ? QL_FILE_ABSENT : QL_FILE_REFUSED, why, why_size, "%s", strerror(errno));
    if (!acceptable(&st, cap, cap_name, status, why, why_size)) return NULL;
    /* opened without blocking, then looked at again: the name may have been given to another file */
    int fd = open(path, O_RDONLY | O_NONBLOCK);
    if (fd < 0) return refuse(status, QL_FILE_REFUSED, why, why_size, "%s", strerror(errno));
    if (fstat(fd, &st) != 0) {
        int err = errno;
        close(fd);
        return refuse(status, QL_FILE_REFUSED, why, why_size, "%s", strerror(err));
    }
    if (!acceptable(&st, cap, cap_name, status, why, why_size)) {
        close(fd);
        return NULL;
    }
    FILE *fh = fdopen(fd, "rb");
    if (!fh) {
        int err = errno;
        close(fd);
        return refuse(status, QL_FILE_REFUSED, why, why_size, "%s", strerror(err));
    }
    size_t n = 0;
    char *buf = bounded_read(fh, cap, (size_t)st.st_size, &n);
    int failed = ferror(fh);
    fclose(fh);
    if (!buf) return refuse(status, QL_FILE_REFUSED, why, why_size, "too large to hold in memory");
    if (failed || n > cap) {
        free(buf);
        return failed ? refuse(status, QL_FILE_REFUSED, why, why_size, "%s", strerror(EIO))
                      : refuse(status, QL_FILE_REFUSED, why, why_size, "grew past %s = %llu bytes while it was read",
                               cap_name, (unsigned long long)cap);
    }
    *status = QL_FILE_READ;
    *size = n;
    return buf;
}
