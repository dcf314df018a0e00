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

#ifdef _WIN32
/* Our paths are UTF-8; Windows' narrow-character calls would read them in the ANSI code page, which
   mangles a non-ASCII name, so the name is converted to UTF-16 for the wide-character calls. */
#define WIN32_LEAN_AND_MEAN
#include <io.h>
#include <windows.h>

typedef struct _stat64 FileInfo;
#ifndef S_ISREG                    /* MSVC has the mode bits but not the POSIX tests */
#define S_ISREG(m) (((m) & _S_IFMT) == _S_IFREG)
#define S_ISDIR(m) (((m) & _S_IFMT) == _S_IFDIR)
#define S_ISCHR(m) (((m) & _S_IFMT) == _S_IFCHR)
#endif

/* path in UTF-16 (the caller frees it); NULL with errno set when it is not UTF-8 or memory runs out */
static wchar_t *wide(const char *path) {
    int n = MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, path, -1, NULL, 0);
    if (n <= 0) {
        errno = EILSEQ;
        return NULL;
    }
    wchar_t *out = malloc((size_t)n * sizeof *out);
    if (!out) errno = ENOMEM;
    else MultiByteToWideChar(CP_UTF8, MB_ERR_INVALID_CHARS, path, -1, out, n);
    return out;
}

static int info_of(const char *path, FileInfo *st) {
    wchar_t *name = wide(path);
    int r = name ? _wstat64(name, st) : -1;
    free(name);
    return r;
}

static int open_to_read(const char *path) {
    wchar_t *name = wide(path);
    int fd = name ? _wopen(name, _O_RDONLY | _O_BINARY) : -1;
    free(name);
    return fd;
}

#define info_of_open _fstat64
#define close_open _close
#define stream_of _fdopen
#else
#include <unistd.h>

typedef struct stat FileInfo;

static int info_of(const char *path, FileInfo *st) { return stat(path, st); }

/* opened without blocking: a FIFO's open would wait for a writer */
static int open_to_read(const char *path) { return open(path, O_RDONLY | O_NONBLOCK); }

#define info_of_open fstat
#define close_open close
#define stream_of fdopen
#endif

static const char *kind(const FileInfo *st) {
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
static int acceptable(const FileInfo *st, size_t cap, const char *cap_name, QlFileStatus *status, char *why,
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

char *ql_read_file(const char *path, size_t cap, const char *cap_name, size_t *size, QlFileStatus *status, char *why,
                   size_t why_size) {
    FileInfo st;
    if (info_of(path, &st) != 0)
        return refuse(status, errno == ENOENT ? QL_FILE_ABSENT : QL_FILE_REFUSED, why, why_size, "%s", strerror(errno));
    if (!acceptable(&st, cap, cap_name, status, why, why_size)) return NULL;
    /* opened, then looked at again: the name may have been given to another file */
    int fd = open_to_read(path);
    if (fd < 0) return refuse(status, QL_FILE_REFUSED, why, why_size, "%s", strerror(errno));
    if (info_of_open(fd, &st) != 0) {
        int err = errno;
        close_open(fd);
        return refuse(status, QL_FILE_REFUSED, why, why_size, "%s", strerror(err));
    }
    if (!acceptable(&st, cap, cap_name, status, why, why_size)) {
        close_open(fd);
        return NULL;
    }
    FILE *fh = stream_of(fd, "rb");
    if (!fh) {
        int err = errno;
        close_open(fd);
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
