/*
 * replay - runs a fuzz target over every file of its corpus directory, as an
 * ordinary test (built without libFuzzer, with the same sanitizers as the
 * rest of `make test`). Prints one TAP line.
 *
 *   replay_TARGET CORPUS_DIR
 */
#define _POSIX_C_SOURCE 200809L
#include "fuzz.h"

#include <dirent.h>
#include <string.h>

int main(int argc, char **argv)
{
    DIR *dir;
    struct dirent *e;
    size_t files = 0;
    if (argc != 2) {
        fprintf(stderr, "usage: replay CORPUS_DIR\n");
        return 2;
    }
    dir = opendir(argv[1]);
    if (!dir) {
        printf("1..1\nnot ok 1 - %s: cannot open the corpus\n", argv[1]);
        return 1;
    }
    while ((e = readdir(dir)) != NULL) {
        char path[4096];
        FILE *f;
        uint8_t *data;
        long n;
        if (e->d_name[0] == '.')
            continue;
        snprintf(path, sizeof path, "%s/%s", argv[1], e->d_name);
        f = fopen(path, "rb");
        if (!f)
            continue;
        fseek(f, 0, SEEK_END);
        n = ftell(f);
        fseek(f, 0, SEEK_SET);
        data = malloc((size_t)n + 1);
        if (data && fread(data, 1, (size_t)n, f) == (size_t)n)
            LLVMFuzzerTestOneInput(data, (size_t)n); /* aborts on a broken requirement */
        free(data);
        fclose(f);
        files++;
    }
    closedir(dir);
    printf("1..1\n%s 1 - %s: %zu corpus files replayed\n", files ? "ok" : "not ok", argv[1], files);
    return files ? 0 : 1;
}
