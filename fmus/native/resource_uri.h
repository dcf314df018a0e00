/* The folder a host's resource URI names, as a path the C library opens. No FMI type appears
   here: FMI 2 gives the resources folder as a file URI, and any binding that is given one uses
   this as it is. */
#ifndef QL_RESOURCE_URI_H
#define QL_RESOURCE_URI_H

#include <stddef.h>

/* A folder on another host (file://server/share/x) is reachable as a UNC path on Windows only;
   elsewhere "//server/share/x" would silently be "/server/share/x", so it is refused there. */
#ifndef QL_UNC_PATHS
#ifdef _WIN32
#define QL_UNC_PATHS 1
#else
#define QL_UNC_PATHS 0
#endif
#endif

/* The path of the folder `uri` names (the caller frees it), percent escapes decoded, without a
   trailing '/' (but for a root: "/", "C:/"):
     file:///a/b, file:/a/b, file://localhost/a/b   -> /a/b
     file:///C:/a, file:/C:/a, file://localhost/C:/a, file:C:/a, file:///c%3A/a -> C:/a (c:/a)
     file://server/share/a                          -> //server/share/a (where QL_UNC_PATHS)
   A drive letter is recognised by its form, on every platform. NULL or "" is no folder: "".
   Else NULL with the reason in `why` (a URI that is not a file: one, names no absolute path,
   names another host where that is unreachable, or has a '%' not followed by two hexadecimal
   digits, or one that decodes to a NUL byte). */
char *ql_resource_path(const char *uri, char *why, size_t why_size);

#endif
