#include "cliutil.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>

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
