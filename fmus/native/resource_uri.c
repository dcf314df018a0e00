/* ql_resource_path (resource_uri.h): split off the scheme and the host, decode, then read the
   decoded path's form (a drive letter may itself arrive escaped, as C%3A). */
#include "resource_uri.h"

#include <ctype.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* whether p begins with the lower-case `word` in any case: a URI's scheme and host ignore case */
static int begins_with(const char *p, const char *word) {
    for (; *word; p++, word++)
        if (tolower((unsigned char)*p) != *word) return 0;
    return 1;
}

static int is_letter(char c) { return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z'); }

/* "C:" or "C:/...": a Windows drive's path */
static int is_drive_path(const char *p) { return is_letter(p[0]) && p[1] == ':' && (p[2] == '/' || p[2] == '\0'); }

static int hex_digit(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    if (c >= 'A' && c <= 'F') return c - 'A' + 10;
    return -1;
}

/* the percent escapes of `text` decoded in place; 0 and the reason for one that is not a byte a
   path can hold */
static int decode(char *text, char *why, size_t why_size) {
    char *out = text;
    for (const char *in = text; *in; in++) {
        if (*in != '%') {
            *out++ = *in;
            continue;
        }
        int high = hex_digit(in[1]), low = high < 0 ? -1 : hex_digit(in[2]);
        if (low < 0) {
            snprintf(why, why_size, "'%.3s' is not a percent escape (a '%%' and two hexadecimal digits)", in);
            return 0;
        }
        if (high == 0 && low == 0) {
            snprintf(why, why_size, "'%.3s' is a NUL byte, which no path holds", in);
            return 0;
        }
        *out++ = (char)(high * 16 + low);
        in += 2;
    }
    *out = '\0';
    return 1;
}

static char *refuse(char *why, size_t why_size, const char *text) {
    snprintf(why, why_size, "%s", text);
    return NULL;
}

char *ql_resource_path(const char *uri, char *why, size_t why_size) {
    if (!uri || !uri[0]) {
        char *none = malloc(1);
        if (none) none[0] = '\0';
        return none ? none : refuse(why, why_size, "no memory to hold its path");
    }
    if (!begins_with(uri, "file:"))
        return refuse(why, why_size, "not a file: URI (file:///path, file:/path or file://localhost/path)");
    const char *path = uri + 5, *host = "";
    size_t host_size = 0;
    if (path[0] == '/' && path[1] == '/') {
        host = path + 2;
        host_size = strcspn(host, "/");
        path = host + host_size;
        if (host_size == 9 && begins_with(host, "localhost")) host_size = 0;
    }
    if (host_size && !QL_UNC_PATHS) {
        snprintf(why, why_size, "names the host '%.*s': a folder on another host is reachable on Windows only "
                 "(as a UNC path)", (int)(host_size < 200 ? host_size : 200), host);
        return NULL;
    }
    /* "//" host, the path, and room for the '/' a bare drive gets */
    char *out = malloc(2 + host_size + strlen(path) + 2);
    if (!out) return refuse(why, why_size, "no memory to hold its path");
    sprintf(out, "%s%.*s%s", host_size ? "//" : "", (int)host_size, host, path);
    if (!decode(out, why, why_size)) {
        free(out);
        return NULL;
    }
    if (out[0] == '/' && is_drive_path(out + 1)) memmove(out, out + 1, strlen(out));
    int drive = is_drive_path(out);
    if (drive && !out[2]) strcat(out, "/");
    if (out[0] != '/' && !drive) {
        free(out);
        return refuse(why, why_size, "names no absolute path (file:///path, file:/path or file://localhost/path)");
    }
    size_t n = strlen(out), root = drive ? 3 : 1;
    while (n > root && out[n - 1] == '/') n--;
    out[n] = '\0';
    return out;
}
