#include "cliutil.h"
#include "dmc_io.h"

#include <ctype.h>
#include <errno.h>
#include <math.h>
#include <stdarg.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>
#include <unistd.h>

int cli_parse_u32(const char *s, uint32_t min, uint32_t max, uint32_t *out)
{
    char *end;
    unsigned long long v;
    if (!s || !*s || *s == '-' || *s == '+')
        return 0;
    errno = 0;
    v = strtoull(s, &end, 10);
    if (errno || *end || v < min || v > max)
        return 0;
    *out = (uint32_t)v;
    return 1;
}

int cli_parse_double(const char *s, double *out)
{
    char *end;
    double v;
    if (!s || !*s)
        return 0;
    errno = 0;
    v = strtod(s, &end);
    if (errno || *end || !isfinite(v))
        return 0;
    *out = v;
    return 1;
}

dmc_status cli_load(const char *tool, const char *path, const char *mesh_path, dmc_animation **out)
{
    dmc_error err = {0};
    dmc_animation *anim = NULL, *mesh = NULL;
    dmc_status st = dmc_read_animation(path, DMC_FORMAT_UNKNOWN, NULL, &anim, &err);
    *out = NULL;
    if (st != DMC_OK) {
        fprintf(stderr, "%s: %s\n", tool, err.message);
        return st;
    }
    if (mesh_path) {
        st = dmc_read_animation(mesh_path, DMC_FORMAT_OBJ, NULL, &mesh, &err);
        if (st != DMC_OK) {
            fprintf(stderr, "%s: %s\n", tool, err.message);
        } else {
            st = dmc_animation_take_connectivity(anim, mesh, &err);
            if (st != DMC_OK) /* say which files disagree */
                fprintf(stderr, "%s: %s with %s: %s\n", tool, mesh_path, path, err.message);
        }
        dmc_animation_destroy(mesh);
    }
    if (st != DMC_OK) {
        dmc_animation_destroy(anim);
        return st;
    }
    *out = anim;
    return DMC_OK;
}

int cli_usage_error(const char *tool, const char *fmt, ...)
{
    va_list ap;
    fprintf(stderr, "%s: ", tool);
    va_start(ap, fmt);
    vfprintf(stderr, fmt, ap);
    va_end(ap);
    fprintf(stderr, "\nTry '%s --help'.\n", tool);
    return EXIT_USAGE;
}

int cli_version(const char *tool)
{
    printf("%s %s (dmc format %d.%d)\n", tool, dmc_version_string(), DMC_FORMAT_VERSION_MAJOR,
           DMC_FORMAT_VERSION_MINOR);
    return EXIT_OK;
}

int cli_has_extension(const char *path, const char *ext)
{
    size_t n = strlen(path), k = strlen(ext), i;
    if (n <= k)
        return 0;
    for (i = 0; i < k; i++)
        if (tolower((unsigned char)path[n - k + i]) != tolower((unsigned char)ext[i]))
            return 0;
    return 1;
}

int cli_refuse_same_file(const char *tool, const char *option, const char *out, const char *what,
                         const char *other)
{
    struct stat a, b;
    if (!out || !other || !strcmp(out, "-") || !strcmp(other, "-"))
        return EXIT_OK;
    if (strcmp(out, other) != 0 &&
        !(stat(out, &a) == 0 && stat(other, &b) == 0 && a.st_dev == b.st_dev && a.st_ino == b.st_ino))
        return EXIT_OK;
    return cli_usage_error(tool, "%s %s is the same file as the %s %s (it would be overwritten)", option, out,
                           what, other);
}

/* The directory part of path ("." for a bare name, "/" for /x); NULL when
 * out of memory. */
static char *directory_of(const char *path)
{
    const char *slash = strrchr(path, '/');
    size_t n = !slash ? 1 : slash == path ? 1 : (size_t)(slash - path);
    char *dir = malloc(n + 1);
    if (dir) {
        memcpy(dir, !slash ? "." : slash == path ? "/" : path, n);
        dir[n] = 0;
    }
    return dir;
}

int cli_check_output_dir(const char *tool, const char *option, const char *path)
{
    struct stat st;
    char *dir;
    int rc = EXIT_BAD_DATA;
    if (!path || !strcmp(path, "-"))
        return EXIT_OK;
    dir = directory_of(path);
    if (!dir) {
        fprintf(stderr, "%s: out of memory\n", tool);
        return EXIT_BAD_DATA;
    }
    if (strchr(dir, '%')) /* an OBJ pattern numbering directories: known only frame by frame */
        rc = EXIT_OK;
    else if (stat(dir, &st) != 0)
        fprintf(stderr, "%s: %s %s: the directory %s %s\n", tool, option, path, dir,
                errno == ENOENT || errno == ENOTDIR ? "does not exist" : strerror(errno));
    else if (!S_ISDIR(st.st_mode))
        fprintf(stderr, "%s: %s %s: %s is not a directory\n", tool, option, path, dir);
    else if (access(dir, W_OK | X_OK) != 0)
        fprintf(stderr, "%s: %s %s: cannot write in the directory %s: %s\n", tool, option, path, dir,
                strerror(errno));
    else
        rc = EXIT_OK;
    free(dir);
    return rc;
}
