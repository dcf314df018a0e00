/* Reads the file argv[2] in the folder the resource URI argv[1] names, as the FMUs read their
   resources (ql_resource_path, then ql_read_file), and prints "read <text>", "absent <why>" or
   "refused <why>". Built for Windows, it shows a non-ASCII folder name reaching the wide-character
   calls: the URI's escapes carry it, untouched by the ANSI code page of argv. */
#include <stdio.h>
#include <stdlib.h>

#include "resource_uri.h"
#include "text_file.h"

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: resource_read URI FILE\n");
        return 2;
    }
    char why[512], path[4096];
    char *folder = ql_resource_path(argv[1], why, sizeof why);
    if (!folder) {
        printf("refused %s\n", why);
        return 1;
    }
    snprintf(path, sizeof path, "%s/%s", folder, argv[2]);
    free(folder);
    size_t size;
    QlFileStatus status;
    char *text = ql_read_file(path, 1u << 20, "the test's limit", &size, &status, why, sizeof why);
    printf("%s %s\n", status == QL_FILE_READ ? "read" : status == QL_FILE_ABSENT ? "absent" : "refused",
           text ? text : why);
    free(text);
    return 0;
}
