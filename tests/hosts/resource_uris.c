/* Prints what ql_resource_path (fmus/native/resource_uri.h) makes of each argument, one line each:
   "path <path>" or "refused <why>". The argument "--null" stands for a null pointer. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "resource_uri.h"

int main(int argc, char **argv) {
    for (int i = 1; i < argc; i++) {
        char why[512];
        char *path = ql_resource_path(strcmp(argv[i], "--null") ? argv[i] : NULL, why, sizeof why);
        if (path) printf("path %s\n", path);
        else printf("refused %s\n", why);
        free(path);
    }
    return 0;
}
