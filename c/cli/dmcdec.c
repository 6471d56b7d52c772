/*
 * dmcdec - decodes a .dmc file into PC2, MDD or an OBJ sequence.
 */
#include "cliutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *to)
{
    fputs("usage: dmcdec IN.dmc -o OUT [--frames A:B] [-q]\n"
          "\n"
          "Decodes a .dmc file (IN may be - for standard input). OUT is a .pc2, an .mdd,\n"
          "an .obj (the first decoded frame) or a pattern such as out_%04d.obj (one OBJ\n"
          "per frame, numbered from 0). Vertices come out in the input's order when the\n"
          "file was encoded with --keep-order, else in the decoder's order.\n"
          "\n"
          "  --frames A:B   only frames A to B-1 (either end may be left out: 10:, :50)\n"
          "  -q, --quiet    print nothing but errors\n"
          "\n"
          "Exit codes: 0 ok, 1 bad data, 2 bad usage.\n",
          to);
}

static int bad_usage(const char *what, const char *arg)
{
    fprintf(stderr, "dmcdec: %s%s%s\n", what, arg ? ": " : "", arg ? arg : "");
    usage(stderr);
    return EXIT_USAGE;
}

static int parse_range(const char *s, uint32_t *a, uint32_t *b)
{
    const char *colon = s ? strchr(s, ':') : NULL;
    char left[32];
    size_t n;
    if (!colon || (n = (size_t)(colon - s)) >= sizeof left)
        return 0;
    memcpy(left, s, n);
    left[n] = 0;
    *a = 0;
    *b = UINT32_MAX;
    if (n && !cli_parse_u32(left, 0, UINT32_MAX - 1, a))
        return 0;
    if (colon[1] && !cli_parse_u32(colon + 1, 1, UINT32_MAX, b))
        return 0;
    return *a < *b;
}

static uint8_t *read_all(const char *path, size_t *size)
{
    FILE *f = strcmp(path, "-") ? fopen(path, "rb") : stdin;
    size_t cap = 1 << 16, n;
    uint8_t *data;
    *size = 0;
    if (!f) {
        perror(path);
        return NULL;
    }
    data = malloc(cap);
    while (data && (n = fread(data + *size, 1, cap - *size, f)) > 0) {
        *size += n;
        if (*size == cap) {
            uint8_t *grown = realloc(data, cap * 2);
            if (!grown) {
                free(data);
                data = NULL;
                break;
            }
            data = grown;
            cap *= 2;
        }
    }
    if (f != stdin)
        fclose(f);
    if (!data)
        fprintf(stderr, "dmcdec: %s: out of memory\n", path);
    return data;
}

int main(int argc, char **argv)
{
    const char *in = NULL, *out = NULL;
    uint32_t first = 0, last = UINT32_MAX;
    int quiet = 0, i, rc = EXIT_BAD_DATA;
    uint8_t *data = NULL;
    size_t size = 0;
    dmc_animation *anim = NULL, *part = NULL;
    dmc_error err = {0};

    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return EXIT_OK;
        } else if (!strcmp(a, "-o")) {
            if (!v) return bad_usage("-o needs a file", NULL);
            out = v; i++;
        } else if (!strcmp(a, "--frames")) {
            if (!parse_range(v, &first, &last)) return bad_usage("--frames needs A:B with A < B", v);
            i++;
        } else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
            quiet = 1;
        } else if (a[0] == '-' && a[1]) {
            return bad_usage("unknown option", a);
        } else if (!in) {
            in = a;
        } else {
            return bad_usage("more than one input", a);
        }
    }
    if (!in)
        return bad_usage("no input", NULL);
    if (!out)
        return bad_usage("no output: give -o OUT.pc2, OUT.mdd or OUT_%04d.obj", NULL);
    if (dmc_guess_format(out) == DMC_FORMAT_UNKNOWN)
        return bad_usage("cannot tell the output format from the name (.pc2, .mdd, .obj, %04d)", out);
    data = read_all(in, &size);
    if (!data)
        goto done;
    if (dmc_decode(data, size, NULL, &anim, &err) != DMC_OK) {
        fprintf(stderr, "dmcdec: %s: %s\n", in, err.message);
        goto done;
    }
    {
        uint32_t F = dmc_animation_frame_count(anim), V = dmc_animation_vertex_count(anim);
        if (last > F)
            last = F;
        if (first >= last) {
            fprintf(stderr, "dmcdec: --frames %u:%u selects nothing of %u frames\n", first, last, F);
            rc = EXIT_USAGE;
            goto done;
        }
        if (first > 0 || last < F) {
            dmc_timing t = dmc_animation_timing(anim);
            if (dmc_animation_create(V, last - first, NULL, &part, &err) != DMC_OK ||
                dmc_animation_set_triangles(part, dmc_animation_triangles(anim),
                                            dmc_animation_triangle_count(anim), &err) != DMC_OK) {
                fprintf(stderr, "dmcdec: %s\n", err.message);
                goto done;
            }
            memcpy(dmc_animation_positions(part), dmc_animation_positions_const(anim) + (size_t)first * V * 3,
                   (size_t)(last - first) * V * 3 * sizeof(float));
            t.start_frame += first * t.sampling;
            dmc_animation_set_timing(part, t, NULL);
        }
    }
    if (dmc_write_animation(out, DMC_FORMAT_UNKNOWN, part ? part : anim, &err) != DMC_OK) {
        fprintf(stderr, "dmcdec: %s\n", err.message);
        goto done;
    }
    if (!quiet)
        printf("%s: %u vertices x %u frames, %u triangles\n", out,
               dmc_animation_vertex_count(part ? part : anim), dmc_animation_frame_count(part ? part : anim),
               dmc_animation_triangle_count(anim));
    rc = EXIT_OK;
done:
    free(data);
    dmc_animation_destroy(anim);
    dmc_animation_destroy(part);
    return rc;
}
