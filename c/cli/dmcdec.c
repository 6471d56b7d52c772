/*
 * dmcdec - decodes a .dmc file into PC2, MDD, an OBJ sequence or glTF.
 */
#include "cliutil.h"
#include "dmc_io.h"

#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static void usage(FILE *to)
{
    fputs("usage: dmcdec IN.dmc -o OUT [--frames A:B] [--welded] [--plain] [--max-memory MB] [-q]\n"
          "       dmcdec SCENE.dmc.glb -o OUT.glb [--plain] [-q]\n"
          "\n"
          "Decodes a .dmc file (IN may be - for standard input). OUT is a .pc2, an .mdd,\n"
          "an .obj (the first decoded frame), a pattern such as out_%04d.obj (one OBJ\n"
          "per frame, numbered from 0), or a .glb / .gltf (the first frame as the mesh,\n"
          "every frame a morph target; three.js and other glTF players play it). A .glb\n"
          "is compressed: positions and per-frame normals as quantised morph targets,\n"
          "meshopt compressed, LINEAR weights (it requires KHR_mesh_quantization and\n"
          "EXT_meshopt_compression; 0.15-0.5 of the plain GLB). A .gltf, or a .glb with\n"
          "--plain, has float32 targets played by STEP weights (exact, larger).\n"
          "Vertices come out in the input's order when the file was encoded with\n"
          "--keep-order, else in the decoder's order. Files made from glTF carry a\n"
          "vertex map: the output then has the glTF vertex layout\n"
          "(split at UV seams, with TEXCOORD_0 in a glTF output; in glTF order when\n"
          "encoded with --gltf-order). Frames are written as their segment arrives, so\n"
          "memory does not grow with the length (except for glTF output).\n"
          "\n"
          "A .glb or .gltf IN with DMC_vertex_animation streams (dmcenc model.glb -o\n"
          "model.dmc.glb) gives the whole scene back as OUT.glb, without the extension:\n"
          "each stream becomes morph targets of the primitives it drives, played by\n"
          "LINEAR weights in its clip, with the scene's materials, skins and other\n"
          "clips (quantised, meshopt-compressed targets; --plain: float32).\n"
          "\n"
          "  --frames A:B   only frames A to B-1 (either end may be left out: 10:, :50)\n"
          "  --welded       ignore the vertex map: output the coded (welded) vertices\n"
          "  --plain        .glb: float32 morph targets and STEP weights, no extension\n"
          "                 required (exact, but several times larger)\n"
          "  --compress     .glb: the default compressed GLB (accepted for older scripts)\n"
          "  --max-memory MB  refuse a file whose decoding needs more than MB megabytes\n"
          "                 (the decoder's own memory; default: no limit)\n"
          "  -q, --quiet    print nothing but errors\n"
          "  -h, --help     this help; --version: the version\n"
          "\n"
          "The report says what was written and in which vertex order. OUT may not\n"
          "be IN.\n"
          "\n"
          "Exit codes: 0 ok, 1 bad data, 2 bad usage.\n",
          to);
}

static int bad_usage(const char *what, const char *arg)
{
    return cli_usage_error("dmcdec", "%s%s%s", what, arg ? ": " : "", arg ? arg : "");
}

/* One end of --frames A:B (n characters at s): 1 if it is a frame number
 * up to max, 0 if it is not a number, -1 if it is one out of range (told
 * apart: "needs A < B" would mislead for 0:99999999999). */
static int parse_end(const char *s, size_t n, uint32_t max, uint32_t *out)
{
    char text[32];
    if (n == 0 || strspn(s, "0123456789") < n)
        return 0;
    if (n >= sizeof text)
        return -1; /* digits only, and far too many */
    memcpy(text, s, n);
    text[n] = 0;
    return cli_parse_u32(text, 0, max, out) ? 1 : -1;
}

/* --frames A:B (either end may be left out). Returns EXIT_OK, or prints
 * what is wrong and returns EXIT_USAGE. */
static int parse_range(const char *s, uint32_t *a, uint32_t *b)
{
    const char *colon = s ? strchr(s, ':') : NULL;
    size_t n;
    int ra = 1, rb = 1;
    if (!colon)
        return bad_usage("--frames needs A:B, frames A to B-1 (either end may be left out: 10:, :50)", s);
    n = (size_t)(colon - s);
    *a = 0;
    *b = UINT32_MAX;
    if (n)
        ra = parse_end(s, n, UINT32_MAX - 1, a);
    if (colon[1])
        rb = parse_end(colon + 1, strlen(colon + 1), UINT32_MAX, b);
    if (ra == -1)
        return cli_usage_error("dmcdec", "--frames %s: %.*s is out of range (A is at most %u)", s, (int)n, s,
                               UINT32_MAX - 1);
    if (rb == -1)
        return cli_usage_error("dmcdec", "--frames %s: %s is out of range (B is at most %u)", s, colon + 1,
                               UINT32_MAX);
    if (!ra || !rb)
        return bad_usage("--frames needs A:B with whole numbers (either end may be left out: 10:, :50)", s);
    if (*a >= *b)
        return cli_usage_error("dmcdec", "--frames %s: needs A < B (frames A to B-1)", s);
    return EXIT_OK;
}

/* The vertex order written: say it, so that coder order is not taken for
 * the input's. */
static const char *order_written(int gathered, int gltf_order, int input_order)
{
    if (gathered)
        return gltf_order ? "glTF vertex order"
                          : "glTF vertices (the file has no stored glTF order: dmcenc --gltf-order)";
    return input_order ? "input order" : "coder order (the file stores no vertex order: dmcenc --reorder or glTF input)";
}

/* The report: what was written. An .obj holds one frame of the range. */
static void report(const char *out, uint32_t vertices, uint32_t first, uint32_t frames, uint32_t file_frames,
                   int one_frame_of_many, uint32_t triangles, const char *order)
{
    if (one_frame_of_many)
        printf("%s: frame %u of %u (an .obj holds one frame; use %.*s_%%04d.obj for all), %u vertices, "
               "%u triangles, %s\n", out, first, file_frames, (int)(strlen(out) - 4), out, vertices, triangles,
               order);
    else
        printf("%s: %u vertices x %u frames, %u triangles, %s\n", out, vertices, frames, triangles, order);
}

/* Decodes IN into OUT as the bytes arrive: memory holds one segment and
 * one frame, whatever the length of the animation. Returns the exit code. */
static int decode_stream(const char *in, const char *out, uint32_t first, uint32_t last, int quiet, int welded,
                         uint64_t max_memory, int compress)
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
    int rc = EXIT_BAD_DATA, done = 0, one_frame_of_many = 0;

    if (!f) {
        fprintf(stderr, "dmcdec: %s: cannot open: %s\n", in, strerror(errno));
        return EXIT_BAD_DATA;
    }
    if (dmc_decoder_create(NULL, &d, &err) != DMC_OK ||
        dmc_decoder_set_memory_limit(d, max_memory, &err) != DMC_OK)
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
            if (dmc_guess_format(out) == DMC_FORMAT_OBJ && last - first > 1) {
                one_frame_of_many = 1; /* what the writer keeps of the range */
                last = first + 1;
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
            if (dmc_writer_create(out, DMC_FORMAT_UNKNOWN, out_vertices, last - first, t, tris,
                                  info.triangle_count, &w, &err) != DMC_OK)
                goto fail;
            if (gathered && vm.texcoords && dmc_guess_format(out) == DMC_FORMAT_GLTF &&
                dmc_writer_set_texcoords(w, vm.texcoords, &err) != DMC_OK)
                goto fail;
            /* the compressed layout needs triangles (its normals); a point
             * animation gets the plain GLB */
            if (compress && info.triangle_count && dmc_writer_set_gltf_compression(w, 1, &err) != DMC_OK)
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
        } else if (ev.type == DMC_EVENT_END) {
            done = 1;
        } /* DMC_EVENT_PREVIEW: a file is written from whole segments */
    }
    if (dmc_writer_finish(w, &err) != DMC_OK)
        goto fail;
    if (!quiet)
        report(out, out_vertices, first, last - first, info.frame_count, one_frame_of_many, info.triangle_count,
               order_written(gathered != NULL, gathered && vm.original_order,
                             dmc_decoder_original_index(d) != NULL));
    rc = EXIT_OK;
    goto out;
fail:
    fprintf(stderr, "dmcdec: %s: %s\n", in, err.message);
out:
    dmc_writer_destroy(w);
    dmc_decoder_destroy(d);
    free(gathered);
    free(frame);
    free(tris);
    if (f != stdin)
        fclose(f);
    return rc;
}

/* A scene with DMC_vertex_animation streams back to a GLB any player plays
 * (dmc_gltf_unstream_scene). Returns the exit code. */
static int decode_scene(const char *in, const char *out, int plain, int quiet, int stream_options)
{
    dmc_error err = {0};
    if (stream_options)
        return bad_usage("--frames, --welded and --max-memory are for .dmc input, not a scene", in);
    if (!cli_has_extension(out, ".glb"))
        return bad_usage("a scene input (.glb, .gltf) needs a .glb output", out);
    if (dmc_gltf_unstream_scene(in, out, plain, &err) != DMC_OK) {
        fprintf(stderr, "dmcdec: %s\n", err.message);
        return err.status == DMC_ERROR_INVALID_ARGUMENT ? EXIT_USAGE : EXIT_BAD_DATA;
    }
    if (!quiet)
        printf("%s: the scene of %s, its streams as morph targets%s\n", out, in,
               plain ? "" : " (meshopt compressed)");
    return EXIT_OK;
}

int main(int argc, char **argv)
{
    const char *in = NULL, *out = NULL;
    uint32_t first = 0, last = UINT32_MAX, megabytes = 0;
    /* asked: --compress, kept as a no-op alias of the default GLB */
    int quiet = 0, welded = 0, compress, plain = 0, asked = 0, i, rc;

    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return EXIT_OK;
        } else if (!strcmp(a, "--version")) {
            return cli_version("dmcdec");
        } else if (!strcmp(a, "-o")) {
            if (!v) return bad_usage("-o needs a file", NULL);
            out = v; i++;
        } else if (!strcmp(a, "--frames")) {
            rc = parse_range(v, &first, &last);
            if (rc != EXIT_OK)
                return rc;
            i++;
        } else if (!strcmp(a, "--welded")) {
            welded = 1;
        } else if (!strcmp(a, "--compress")) {
            asked = 1;
        } else if (!strcmp(a, "--plain")) {
            plain = 1;
        } else if (!strcmp(a, "--max-memory")) {
            if (!cli_parse_u32(v, 1, 1u << 20, &megabytes))
                return bad_usage("--max-memory needs megabytes, 1..1048576", v);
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
        return bad_usage("no output: give -o OUT.pc2, OUT.mdd, OUT_%04d.obj or OUT.glb", NULL);
    /* before the format: dmcdec x -o x would replace the input */
    rc = cli_refuse_same_file("dmcdec", "-o", out, "input", in);
    if (rc != EXIT_OK)
        return rc;
    if (dmc_guess_format(out) == DMC_FORMAT_UNKNOWN)
        return bad_usage("cannot tell the output format from the name (.pc2, .mdd, .obj, %04d, .glb, .gltf)", out);
    rc = cli_check_output_dir("dmcdec", "-o", out);
    if (rc != EXIT_OK)
        return rc;
    if (asked && plain)
        return bad_usage("--plain and --compress contradict each other", NULL);
    if ((asked || plain) && !cli_has_extension(out, ".glb"))
        return bad_usage(asked ? "--compress needs a .glb output" : "--plain needs a .glb output (a .gltf is always plain)",
                         out);
    /* the compressed layout exists for GLB only (its meshopt views go in the BIN chunk) */
    compress = !plain && cli_has_extension(out, ".glb");
    if (cli_has_extension(in, ".glb") || cli_has_extension(in, ".gltf"))
        return decode_scene(in, out, plain, quiet, first != 0 || last != UINT32_MAX || welded || megabytes);
    return decode_stream(in, out, first, last, quiet, welded, (uint64_t)megabytes << 20, compress);
}
