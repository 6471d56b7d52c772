/*
 * dmcdec - decodes a .dmc file into PC2, MDD, an OBJ sequence or glTF.
 */
#include "cliutil.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *to)
{
    fputs("usage: dmcdec IN.dmc -o OUT [--frames A:B] [--welded] [-q]\n"
          "\n"
          "Decodes a .dmc file (IN may be - for standard input). OUT is a .pc2, an .mdd,\n"
          "an .obj (the first decoded frame), a pattern such as out_%04d.obj (one OBJ\n"
          "per frame, numbered from 0), or a .glb / .gltf (the first frame as the mesh,\n"
          "every frame a morph target played by a STEP animation; three.js and other\n"
          "glTF players play it). Vertices come out in the input's order when the\n"
          "file was encoded with --keep-order, else in the decoder's order. Files made\n"
          "from glTF carry a vertex map: the output then has the glTF vertex layout\n"
          "(split at UV seams, with TEXCOORD_0 in a glTF output; in glTF order when\n"
          "encoded with --gltf-order). Frames are written as their segment arrives, so\n"
          "memory does not grow with the length (except for glTF output).\n"
          "\n"
          "  --frames A:B   only frames A to B-1 (either end may be left out: 10:, :50)\n"
          "  --welded       ignore the vertex map: output the coded (welded) vertices\n"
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

/* Decodes IN into OUT as the bytes arrive: memory holds one segment and
 * one frame, whatever the length of the animation. Returns the exit code. */
static int decode_stream(const char *in, const char *out, uint32_t first, uint32_t last, int quiet, int welded)
{
    dmc_vertex_map vm = {0, 0, NULL, NULL, NULL};
    float *gathered = NULL;
    uint32_t out_vertices = 0;
    FILE *f = strcmp(in, "-") ? fopen(in, "rb") : stdin;
    dmc_decoder *d = NULL;
    dmc_writer *w = NULL;
    dmc_error err = {0};
    dmc_stream_info info;
    uint8_t chunk[1 << 16];
    float *frame = NULL;
    uint32_t *tris = NULL;
    int rc = EXIT_BAD_DATA, done = 0;

    if (!f) {
        perror(in);
        return EXIT_BAD_DATA;
    }
    if (dmc_decoder_create(NULL, &d, &err) != DMC_OK)
        goto fail;
    while (!done) {
        dmc_event ev;
        if (dmc_decoder_next(d, &ev, &err) != DMC_OK)
            goto fail;
        if (ev.type == DMC_EVENT_NEED_DATA) {
            size_t n = fread(chunk, 1, sizeof chunk, f);
            if (n == 0) {
                if (ferror(f)) {
                    fprintf(stderr, "dmcdec: %s: read error\n", in);
                    goto out;
                }
                dmc_decoder_finish(d);
            } else if (dmc_decoder_push(d, chunk, n, &err) != DMC_OK) {
                goto fail;
            }
        } else if (ev.type == DMC_EVENT_HEADER) {
            const uint32_t *orig;
            dmc_timing t;
            size_t i, n;
            dmc_decoder_info(d, &info);
            if (last > info.frame_count)
                last = info.frame_count;
            if (first >= last) {
                fprintf(stderr, "dmcdec: --frames selects nothing of %u frames\n", info.frame_count);
                rc = EXIT_USAGE;
                goto out;
            }
            /* triangles in the order the positions are written */
            n = (size_t)info.triangle_count * 3;
            orig = dmc_decoder_original_index(d);
            tris = malloc((n + 1) * sizeof *tris);
            frame = malloc((size_t)info.vertex_count * 3 * sizeof *frame);
            if (!tris || !frame) {
                fprintf(stderr, "dmcdec: out of memory\n");
                goto out;
            }
            for (i = 0; i < n; i++)
                tris[i] = orig ? orig[dmc_decoder_triangles(d)[i]] : dmc_decoder_triangles(d)[i];
            out_vertices = info.vertex_count;
            /* a vertex map gives the original (glTF) vertices back */
            if (!welded && dmc_decoder_vertex_map(d, &vm) == DMC_OK) {
                out_vertices = vm.vertex_count;
                memcpy(tris, vm.triangles, n * sizeof *tris);
                gathered = malloc((size_t)out_vertices * 3 * sizeof *gathered);
                if (!gathered) {
                    fprintf(stderr, "dmcdec: out of memory\n");
                    goto out;
                }
            }
            t.fps = info.fps;
            t.sampling = info.sampling;
            t.start_frame = info.start_frame + first * info.sampling;
            if (dmc_writer_open(out, DMC_FORMAT_UNKNOWN, out_vertices, last - first, t, tris,
                                info.triangle_count, &w, &err) != DMC_OK)
                goto fail;
            if (gathered && vm.texcoords && dmc_guess_format(out) == DMC_FORMAT_GLTF &&
                dmc_writer_set_texcoords(w, vm.texcoords, &err) != DMC_OK)
                goto fail;
        } else if (ev.type == DMC_EVENT_SEGMENT) {
            dmc_segment_view view;
            uint32_t k;
            dmc_decoder_segment(d, ev.segment, &view);
            for (k = view.first_frame; k < view.first_frame + view.frame_count; k++) {
                if (k < first || k >= last)
                    continue;
                if (dmc_decoder_frame_positions(d, k, !gathered, frame, &err) != DMC_OK)
                    goto fail;
                if (gathered) {
                    uint32_t g;
                    for (g = 0; g < out_vertices; g++)
                        memcpy(gathered + 3 * (size_t)g, frame + 3 * (size_t)vm.source[g], 3 * sizeof *frame);
                }
                if (dmc_writer_frame(w, gathered ? gathered : frame, &err) != DMC_OK)
                    goto fail;
            }
            dmc_decoder_release_segment(d, ev.segment);
        } else {
            done = 1;
        }
    }
    {
        dmc_writer *closing = w;
        w = NULL;
        if (dmc_writer_close(closing, &err) != DMC_OK)
            goto fail;
    }
    if (!quiet)
        printf("%s: %u vertices x %u frames, %u triangles%s\n", out, out_vertices, last - first,
               info.triangle_count, gathered ? (vm.original_order ? " (glTF vertex order)" : " (glTF vertices)") : "");
    rc = EXIT_OK;
    goto out;
fail:
    fprintf(stderr, "dmcdec: %s: %s\n", in, err.message);
out:
    dmc_writer_abort(w);
    dmc_decoder_destroy(d);
    free(gathered);
    free(frame);
    free(tris);
    if (f != stdin)
        fclose(f);
    return rc;
}

int main(int argc, char **argv)
{
    const char *in = NULL, *out = NULL;
    uint32_t first = 0, last = UINT32_MAX;
    int quiet = 0, welded = 0, i;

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
        } else if (!strcmp(a, "--welded")) {
            welded = 1;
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
        return bad_usage("no output: give -o OUT.pc2, OUT.mdd, OUT_%04d.obj or OUT.glb", NULL);
    if (dmc_guess_format(out) == DMC_FORMAT_UNKNOWN)
        return bad_usage("cannot tell the output format from the name (.pc2, .mdd, .obj, %04d, .glb, .gltf)", out);
    return decode_stream(in, out, first, last, quiet, welded);
}
