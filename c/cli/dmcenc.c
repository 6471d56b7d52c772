/*
 * dmcenc - encodes an animation (PC2, MDD, OBJ sequence, glTF) into a .dmc file.
 */
#include "cliutil.h"
#include "dmc_io.h"
#include "dmc_metric.h"

#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

static const char *mode_name(dmc_mode m)
{
    return m == DMC_MODE_FAMC ? "famc" : m == DMC_MODE_CODDYC ? "coddyc" : "laplacian";
}

/* The DMC_RD_FIX_* bit of a --fix name (n characters), or 0. */
static uint32_t fix_bit(const char *t, size_t n)
{
    static const struct { const char *name; uint32_t bit; } names[] = {
        {"b", DMC_RD_FIX_BASIS}, {"k", DMC_RD_FIX_K}, {"qb", DMC_RD_FIX_QB},
        {"first", DMC_RD_FIX_FAMC_FIRST}, {"translation", DMC_RD_FIX_FAMC_TRANSLATION},
        {"transform", DMC_RD_FIX_FAMC_TRANSFORM}, {"weight", DMC_RD_FIX_FAMC_WEIGHT},
        {"residual", DMC_RD_FIX_FAMC_RESIDUAL}};
    size_t i;
    for (i = 0; i < sizeof names / sizeof *names; i++)
        if (strlen(names[i].name) == n && !strncmp(t, names[i].name, n))
            return names[i].bit;
    return 0;
}

/* The FAMC parameter an option sets, or NULL. */
static double *famc_option(const char *a, dmc_encoder_params *p)
{
    if (!strcmp(a, "--famc-first"))
        return &p->famc_first;
    if (!strcmp(a, "--famc-translation"))
        return &p->famc_translation;
    if (!strcmp(a, "--famc-transform"))
        return &p->famc_transform;
    if (!strcmp(a, "--famc-weight"))
        return &p->famc_weight;
    if (!strcmp(a, "--famc-residual"))
        return &p->famc_residual;
    if (!strcmp(a, "--famc-threshold"))
        return &p->famc_threshold;
    return NULL;
}

static void usage(FILE *to)
{
    fputs("usage: dmcenc IN [--mesh M.obj] -o OUT.dmc [options]\n"
          "\n"
          "Encodes an animated mesh of fixed connectivity. IN is a .pc2, .mdd, .obj, a\n"
          "directory of OBJ frames, a pattern such as frame_%04d.obj, a .gltf or .glb,\n"
          "or - (standard input: PC2, MDD or OBJ, told apart by content). OUT is a .dmc\n"
          "file or - (standard output); it may not be IN or M.obj.\n"
          "\n"
          "glTF input: the clip is baked (skinning, morph targets, node animation) into\n"
          "world-space frames from its start to its end pose, vertices together in every\n"
          "frame are welded, and the file keeps the map back to the glTF vertices (with\n"
          "TEXCOORD_0) for dmcdec and players. Points and lines are skipped (a warning).\n"
          "  --list-clips      print the clips (index, name, start, end, duration) and\n"
          "                    exit; works on files whose meshes dmc cannot read\n"
          "  --clip C          the clip named C, else the clip of index C (default 0,\n"
          "                    the first); a warning when C names one clip and indexes\n"
          "                    another\n"
          "  --fps N|keys      bake N frames per second (default 30), or one frame at\n"
          "                    every key time\n"
          "  --weld-tolerance X  weld vertices no farther apart in any frame than X\n"
          "                    times the diagonal of the box holding every frame\n"
          "                    (0..0.01, default 1e-5; 0: only those equal bit for bit)\n"
          "  --convert         write the baked frames (not welded, glTF vertex order)\n"
          "                    to OUT (.pc2, .mdd, .obj pattern, .glb) instead of encoding\n"
          "  --weld            with --convert: the welded vertices the codec codes\n"
          "  --uv-bits N       quantise TEXCOORD_0 to N bits (1..24, default 12); 0 drops them\n"
          "  --gltf-order      also keep the glTF vertex order (dmcdec then writes the\n"
          "                    vertices as --convert does; costs about log2 of the glTF\n"
          "                    vertex count bits per vertex)\n"
          "  -o OUT.dmc.glb    (or .dmc.gltf) write the source glTF with everything it\n"
          "                    has, the clip's vertex animation replaced by its .dmc\n"
          "                    stream (--gltf-order implied) in the DMC_vertex_animation\n"
          "                    extension, and the channels only it needed removed; a\n"
          "                    clip whose stream is not smaller than what it replaces\n"
          "                    keeps its animation (a warning says so)\n"
          "  --clip all        with OUT.dmc.glb: every clip, one stream each\n"
          "\n",
          to);
    fputs("  --mesh M.obj      triangles for point caches (same vertex count)\n"
          "  -b, --basis B     PCA basis vectors per segment (default 48)\n"
          "  -k, --qr K        feature quantisation: step = average edge length / 2^K\n"
          "                    (default 4; may be negative or fractional)\n"
          "  --qb QB           basis quantisation: step = 2^-QB (default 12)\n"
          "  --anchors N       Laplacian anchors (default: one per connected component\n"
          "                    and 1.25% of the vertices more, at the farthest points)\n"
          "  --segment F       frames per segment (default: at most 400)\n"
          "  --patch-vertices P  Laplacian mode: cut the mesh into patches of about P\n"
          "                    vertices (256 or more), solved one by one: decoding and\n"
          "                    encoding grow linearly with the mesh; `none` cuts nothing\n"
          "                    (default: patches of 16384 on meshes of 32768 or more)\n"
          "  --seed S          anchor placement seed: each component's first anchor\n"
          "                    (default 1)\n"
          "  --anchor-trials N seeds tried from S; the best placement is kept (default 4)\n"
          "  --threads N       threads for the encoder's independent work (1..64; the\n"
          "                    same bytes for any N; default 1) and the optimiser's\n"
          "                    metric (default 2)\n"
          "  --mode M          laplacian (default), coddyc (parallelogram prediction) or\n"
          "                    famc (clusters of affine motion, skinning weights and a\n"
          "                    DCT along time: the paper's third method)\n"
          "  --famc-first Q, --famc-translation Q, --famc-transform Q, --famc-weight Q,\n"
          "  --famc-residual Q FAMC mode's five steps, each l / 2^Q (the weights' 2^-Q),\n"
          "                    in 256ths (defaults 4, 8, 5, 5, 4)\n"
          "  --famc-threshold X  FAMC mode: clusters merge while the fit error of the\n"
          "                    cheapest merge is at most X F l^2 (default 3; higher:\n"
          "                    fewer clusters)\n",
          to);
    fputs("  --step-adapt G    scale each vertex's feature step by (its edge length /\n"
          "                    the average)^G, as STED weighs errors (default 1, and 0\n"
          "                    when optimising for KG; 0 off)\n"
          "  --basis-adapt B   scale basis vector j's step by (W_max/W_j)^(B/2), W_j\n"
          "                    what the metric sees of its error: the features' squared\n"
          "                    edge differences relative to the edge lengths (STED),\n"
          "                    sqrt of the PCA eigenvalue with --step-adapt 0 (KG)\n"
          "                    (default 1; 0: one step)\n"
          "  --noise-shaping S Laplacian mode: pass the fraction S of each coordinate's\n"
          "                    rounding error on to its neighbours coded after it\n"
          "                    (about 12% lower STED and KG for 3-4% more rate;\n"
          "                    default 0.5; 0 off)\n"
          "  --geometry-columns C  Laplacian mode: the first C basis vectors use Tutte\n"
          "                    weights; the rest use weights of linear precision on\n"
          "                    the first frame the decoder rebuilds from those\n"
          "                    (default auto: 3 or 4 per segment, the better trade\n"
          "                    of bits against error; 0: Tutte for all)\n"
          "  --part-values N   progressive streaming: a decoder shows each segment after\n"
          "                    its first basis vector and refines it as PART chunks of\n"
          "                    at least N coded values arrive (default 16384, about 4 KB:\n"
          "                    0.2-0.35% more rate; none: one chunk per segment)\n"
          "  --reorder         deliver in the coder's vertex order: no stored order\n"
          "                    (2.2-5.2 bits a vertex less: 2-8% of a default file on\n"
          "                    the shared sequences); dmcdec then writes the coder's\n"
          "                    order, which the input's other files (a mesh, a\n"
          "                    Blender modifier) do not share. Default for glTF input,\n"
          "                    whose vertex map restores the glTF layout\n"
          "  --keep-order      store the input's vertex order, so that dmcdec writes\n"
          "                    it (the default for PC2, MDD and OBJ input)\n"
          "  --sted X | --kg X | --bpfv X\n"
          "                    choose k, QB and B for this target by the principle of\n"
          "                    equal slopes (starting from -k, --qb, -b; FAMC mode: its\n"
          "                    five exponents, from --famc-*), then encode;\n"
          "                    progress on standard error when it is a terminal\n"
          "  --slope S         choose them for the slope |dD/dR| = S (metric: --metric)\n"
          "  --fix P[,P]       hold b, k or qb (FAMC: first, translation, transform,\n"
          "                    weight, residual) at its given value while optimising; with\n"
          "                    no target, one fixed P sets the slope (the paper's fourth\n"
          "                    constraint): the others move to equal slopes with it\n"
          "  --exhaustive      with a target: search a grid (216 encodes) instead\n"
          "  --no-progress     no progress display\n"
          "  --rd-curve A:B:S  instead of one file, optimised rate-distortion points at\n"
          "                    A, A+S, ..., B bpfv, written as CSV to --csv FILE (or\n"
          "                    standard output); --metric sted|kg (default sted) and\n"
          "                    --modes laplacian,coddyc,famc choose what is optimised\n"
          "                    (FAMC rows: basis 0, k and qb its residual and transform\n"
          "                    exponents)\n"
          "  -v, --verbose     also decode and print STED and KG against the input\n"
          "  -q, --quiet       print nothing but errors\n"
          "  --json            print the report as one JSON object\n"
          "  -h, --help        this help; --version: the version\n"
          "\n"
          "Exit codes: 0 ok, 1 bad data, 2 bad usage.\n",
          to);
}

static int bad_usage(const char *what, const char *arg)
{
    return cli_usage_error("dmcenc", "%s%s%s", what, arg ? ": " : "", arg ? arg : "");
}

static double seconds(void)
{
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + ts.tv_nsec * 1e-9;
}

static void show_progress(void *opaque, uint32_t it, double rate, double distortion, double k, double qb,
                          uint32_t basis)
{
    const dmc_encoder_params *p = opaque;
    if (p->mode == DMC_MODE_FAMC) /* k and qb are then the residuals' and the transforms' exponents */
        fprintf(stderr, "\r  iteration %u: %.4f bpfv, distortion %.5f at --famc-residual %.2f --famc-transform %.2f   ",
                it, rate, distortion, k, qb);
    else
        fprintf(stderr, "\r  iteration %u: %.4f bpfv, distortion %.5f at -b %u -k %.2f --qb %.2f   ", it, rate,
                distortion, basis, k, qb);
    fflush(stderr);
}

/* The optimiser's answer, one line: the parameters it chose and what they give. */
static void print_optimised(FILE *to, const dmc_rd_target *rd, const dmc_encoder_params *p, const dmc_rd_result *r,
                            double seconds)
{
    const double famc[5] = {p->famc_first, p->famc_translation, p->famc_transform, p->famc_weight, p->famc_residual};
    double fixed_value = rd->fixed == DMC_RD_FIX_BASIS ? p->basis_count : rd->fixed == DMC_RD_FIX_K ? p->k : p->qb;
    int i;
    for (i = 0; i < 5; i++)
        if (rd->fixed == DMC_RD_FIX_FAMC_FIRST << i)
            fixed_value = famc[i];
    fprintf(to, "optimised for %s %s %g: ", rd->metric == DMC_RD_KG ? "KG" : "STED",
            rd->constraint == DMC_RD_RATE ? "at bpfv" : rd->constraint == DMC_RD_SLOPE ? "at slope"
            : rd->constraint == DMC_RD_PARAMETER ? "at the slope of fixed" : "=",
            rd->constraint == DMC_RD_PARAMETER ? fixed_value : rd->value);
    if (p->mode == DMC_MODE_FAMC)
        fprintf(to, "--famc-first %g --famc-translation %g --famc-transform %g --famc-weight %g --famc-residual %g",
                famc[0], famc[1], famc[2], famc[3], famc[4]);
    else
        fprintf(to, "-b %u -k %.3f --qb %.3f", p->basis_count, p->k, p->qb);
    fprintf(to, " -> %.4f bpfv, %s %.5f (%u invocations, %.1f s)%s\n", r->rate, rd->metric == DMC_RD_KG ? "KG" : "STED",
            r->distortion, r->invocations, seconds, r->met ? "" : " (target not met)");
}

/* --rd-curve: one optimised point per target rate and mode, as CSV. */
static int write_rd_curve(const dmc_animation *anim, const dmc_encoder_params *start, dmc_rd_target *rd,
                          const double *curve, int modes, const char *csv_path, int silent)
{
    FILE *csv = csv_path ? fopen(csv_path, "w") : stdout;
    int m, k, steps = (int)floor((curve[1] - curve[0]) / curve[2] + 1e-9);
    if (!csv) {
        fprintf(stderr, "dmcenc: %s: cannot create: %s\n", csv_path, strerror(errno));
        return EXIT_BAD_DATA;
    }
    fprintf(csv, "mode,metric,target_bpfv,bpfv,distortion,basis,k,qb,invocations,met,sted,kg\n");
    for (m = 0; m < 3; m++) {
        dmc_encoder_params next = *start;
        if (!(modes & (1 << m)))
            continue;
        for (k = 0; k <= steps; k++) {
            /* each point starts from the one before: fewer invocations, and
             * the anchor seed is chosen once */
            dmc_encoder_params p = next;
            dmc_rd_result r;
            dmc_error err = {0};
            p.mode = m == 2 ? DMC_MODE_FAMC : m ? DMC_MODE_CODDYC : DMC_MODE_LAPLACIAN;
            rd->constraint = DMC_RD_RATE;
            rd->value = curve[0] + k * curve[2];
            rd->progress = NULL;
            if (dmc_optimise(anim, rd, &p, &r, &err) != DMC_OK) {
                fprintf(stderr, "dmcenc: %s\n", err.message);
                if (csv != stdout)
                    fclose(csv);
                return EXIT_BAD_DATA;
            }
            /* FAMC rows: basis 0, k and qb the residuals' and transforms' exponents */
            fprintf(csv, "%s,%s,%g,%.6f,%.8g,%u,%.4f,%.4f,%u,%d,%.8g,%.8g\n", mode_name(p.mode),
                    rd->metric == DMC_RD_KG ? "kg" : "sted", rd->value, r.rate, r.distortion,
                    m == 2 ? 0u : p.basis_count, m == 2 ? p.famc_residual : p.k, m == 2 ? p.famc_transform : p.qb,
                    r.invocations, r.met, r.sted, r.kg);
            fflush(csv);
            next = p;
            if (!silent && isatty(2))
                fprintf(stderr, "\r  %s %g bpfv: %.5f   ", mode_name(p.mode), rd->value, r.distortion);
        }
    }
    if (!silent && isatty(2))
        fputc('\n', stderr);
    if (csv != stdout && fclose(csv) != 0) {
        fprintf(stderr, "dmcenc: %s: write failed: %s\n", csv_path, strerror(errno));
        return EXIT_BAD_DATA;
    }
    return EXIT_OK;
}

static dmc_status load_stdin(const char *mesh, dmc_animation **out)
{
    dmc_error err = {0};
    size_t size = 0, cap = 1 << 16, n;
    uint8_t *data = malloc(cap);
    dmc_status st;
    *out = NULL;
    if (!data)
        return DMC_ERROR_OUT_OF_MEMORY;
    while ((n = fread(data + size, 1, cap - size, stdin)) > 0) {
        size += n;
        if (size == cap) {
            uint8_t *grown = realloc(data, cap * 2);
            if (!grown) {
                free(data);
                fprintf(stderr, "dmcenc: out of memory reading standard input\n");
                return DMC_ERROR_OUT_OF_MEMORY;
            }
            data = grown;
            cap *= 2;
        }
    }
    if (size >= 12 && !memcmp(data, "POINTCACHE2", 12))
        st = dmc_read_pc2_memory(data, size, "<stdin>", NULL, out, &err);
    else if (size > 0 && (data[0] == 'v' || data[0] == '#' || data[0] == 'o' || data[0] == 'g' || data[0] == 'm'))
        st = dmc_read_obj_memory(data, size, "<stdin>", NULL, out, &err);
    else
        st = dmc_read_mdd_memory(data, size, "<stdin>", NULL, out, &err);
    free(data);
    if (st != DMC_OK) {
        fprintf(stderr, "dmcenc: %s\n", err.message);
        return st;
    }
    if (mesh) {
        dmc_animation *m = NULL;
        st = dmc_read_animation(mesh, DMC_FORMAT_OBJ, NULL, &m, &err);
        if (st == DMC_OK)
            st = dmc_animation_take_connectivity(*out, m, &err);
        dmc_animation_destroy(m);
        if (st != DMC_OK) {
            fprintf(stderr, "dmcenc: %s: %s\n", mesh, err.message);
            dmc_animation_destroy(*out);
            *out = NULL;
        }
    }
    return st;
}

/* A glTF input: the baked clip (glTF vertex order) and its welding. */
typedef struct gltf_input {
    dmc_gltf *gltf;
    dmc_animation *baked;
    uint32_t *map;
    double bake_seconds;
} gltf_input;

static void list_clips(const char *in, const dmc_gltf *g, int meshes_read)
{
    uint32_t i, n = dmc_gltf_clip_count(g);
    if (meshes_read)
        printf("%s: %u glTF vertices, %u triangles, %u clip(s)\n", in, dmc_gltf_vertex_count(g),
               dmc_gltf_triangle_count(g), n);
    else
        printf("%s: meshes not read, %u clip(s)\n", in, n);
    for (i = 0; i < n; i++)
        printf("  %u \"%s\": %.4f s to %.4f s (%.4f s)\n", i, dmc_gltf_clip_name(g, i), dmc_gltf_clip_start(g, i),
               dmc_gltf_clip_end(g, i), dmc_gltf_clip_end(g, i) - dmc_gltf_clip_start(g, i));
}

static void print_warnings(const dmc_gltf *g, int quiet)
{
    uint32_t i;
    for (i = 0; !quiet && i < dmc_gltf_warning_count(g); i++)
        fprintf(stderr, "dmcenc: warning: %s\n", dmc_gltf_warning(g, i));
}

/* --clip C: a clip named C first (dmc_gltf_find_clip), with a warning when
 * C is also the index of another clip. */
static int find_clip(const char *in, const dmc_gltf *g, const char *arg, int quiet, uint32_t *clip)
{
    dmc_error err = {0};
    char *end;
    unsigned long idx;
    if (dmc_gltf_find_clip(g, arg, clip, &err) != DMC_OK) {
        fprintf(stderr, "dmcenc: %s: %s\n", in, err.message);
        return EXIT_USAGE;
    }
    idx = strtoul(arg, &end, 10);
    if (!quiet && *arg >= '0' && *arg <= '9' && !*end && idx < dmc_gltf_clip_count(g) && idx != *clip)
        fprintf(stderr, "dmcenc: warning: --clip %s: a clip is named \"%s\"; using it (index %lu is \"%s\")\n", arg,
                arg, idx, dmc_gltf_clip_name(g, (uint32_t)idx));
    return EXIT_OK;
}

/* --list-clips: the clips of any glTF, also one whose meshes dmc cannot
 * read (then from the JSON only, with a warning saying why). */
static int list_gltf(const char *in, int quiet, gltf_input *gi)
{
    dmc_error err = {0}, err2 = {0};
    int meshes_read = 1;
    if (dmc_gltf_create(in, NULL, &gi->gltf, &err) != DMC_OK) {
        if (dmc_gltf_create_with_flags(in, DMC_GLTF_CLIPS_ONLY, NULL, &gi->gltf, &err2) != DMC_OK) {
            fprintf(stderr, "dmcenc: %s\n", err.message);
            return EXIT_BAD_DATA;
        }
        if (!quiet)
            fprintf(stderr, "dmcenc: warning: %s (the clips are listed from the JSON; the meshes are not read)\n",
                    err.message);
        meshes_read = 0;
    }
    print_warnings(gi->gltf, quiet);
    list_clips(in, gi->gltf, meshes_read);
    return EXIT_OK;
}

/* Opens the glTF and prints its warnings; a file without clips is refused. */
static int open_animated_gltf(const char *in, int quiet, gltf_input *gi)
{
    dmc_error err = {0};
    if (dmc_gltf_create(in, NULL, &gi->gltf, &err) != DMC_OK) {
        fprintf(stderr, "dmcenc: %s\n", err.message);
        return EXIT_BAD_DATA;
    }
    print_warnings(gi->gltf, quiet);
    if (dmc_gltf_clip_count(gi->gltf) == 0) {
        fprintf(stderr, "dmcenc: %s: the file has no animation to bake\n", in);
        return EXIT_BAD_DATA;
    }
    return EXIT_OK;
}

/* Opens, bakes and welds (tolerance: dmc_weld's). *welded gets the
 * animation to encode (NULL with convert). */
static int load_gltf(const char *in, const char *clip_arg, double fps, double tolerance, int convert, int quiet,
                     gltf_input *gi, dmc_animation **welded)
{
    dmc_error err = {0};
    uint32_t clip = 0;
    double t0;
    int rc;
    *welded = NULL;
    rc = open_animated_gltf(in, quiet, gi);
    if (rc != EXIT_OK)
        return rc;
    if (clip_arg && (rc = find_clip(in, gi->gltf, clip_arg, quiet, &clip)) != EXIT_OK)
        return rc;
    t0 = seconds();
    if (dmc_gltf_bake(gi->gltf, clip, fps, NULL, &gi->baked, &err) != DMC_OK) {
        fprintf(stderr, "dmcenc: %s: %s\n", in, err.message);
        return EXIT_BAD_DATA;
    }
    gi->bake_seconds = seconds() - t0;
    if (convert == 1)
        return EXIT_OK; /* 2: --convert --weld */
    gi->map = malloc((size_t)dmc_animation_vertex_count(gi->baked) * sizeof *gi->map);
    if (!gi->map || dmc_weld(gi->baked, tolerance, NULL, welded, gi->map, &err) != DMC_OK) {
        fprintf(stderr, "dmcenc: %s: %s\n", in, gi->map ? err.message : "out of memory");
        return EXIT_BAD_DATA;
    }
    return EXIT_OK;
}

/* Writes the file (dmc_write_bytes: a unique partial name beside the
 * output, renamed into place when complete), or to standard output. */
static int write_output(const char *path, const uint8_t *data, size_t size)
{
    dmc_error err = {0};
    if (!strcmp(path, "-")) {
        if (fwrite(data, 1, size, stdout) == size && fflush(stdout) == 0)
            return 1;
        fprintf(stderr, "dmcenc: standard output: write failed: %s\n", strerror(errno));
        return 0;
    }
    if (dmc_write_bytes(path, data, size, &err) == DMC_OK)
        return 1;
    fprintf(stderr, "dmcenc: %s\n", err.message);
    return 0;
}

/* OUT.dmc.glb or OUT.dmc.gltf: the source glTF with the clips' streams in
 * it (dmc_gltf_write_scene, docs/GLTF_EXTENSION.md). */
static int is_scene_output(const char *out)
{
    return out && (cli_has_extension(out, ".dmc.glb") || cli_has_extension(out, ".dmc.gltf"));
}

/* One clip of a scene output: baked, welded and encoded exactly as
 * `dmcenc IN --clip C --gltf-order -o x.dmc` encodes it (the same bytes). */
static int encode_scene_clip(const char *in, gltf_input *gi, uint32_t clip, double fps, double tolerance,
                             uint32_t uv_bits, dmc_encoder_params p, const dmc_rd_target *target, int exhaustive,
                             dmc_gltf_stream *st, uint8_t **bytes)
{
    dmc_error err = {0};
    dmc_animation *welded = NULL;
    dmc_vertex_map_input vm;
    dmc_encode_stats stats;
    size_t size = 0;
    int rc = EXIT_BAD_DATA;
    if (dmc_gltf_bake(gi->gltf, clip, fps, NULL, &gi->baked, &err) != DMC_OK)
        goto fail;
    gi->map = malloc((size_t)dmc_animation_vertex_count(gi->baked) * sizeof *gi->map);
    if (!gi->map) {
        fprintf(stderr, "dmcenc: out of memory\n");
        goto out;
    }
    if (dmc_weld(gi->baked, tolerance, NULL, &welded, gi->map, &err) != DMC_OK)
        goto fail;
    if (target) {
        dmc_rd_target rd = *target;
        dmc_rd_result rdr;
        rd.progress = NULL;
        if ((exhaustive ? dmc_optimise_exhaustive(welded, &rd, &p, &rdr, &err)
                        : dmc_optimise(welded, &rd, &p, &rdr, &err)) != DMC_OK)
            goto fail;
    }
    vm.vertex_count = dmc_animation_vertex_count(gi->baked);
    vm.map = gi->map;
    vm.triangles = dmc_animation_triangles(gi->baked);
    vm.texcoords = uv_bits ? dmc_gltf_texcoords(gi->gltf) : NULL;
    vm.uv_bits = uv_bits;
    vm.keep_order = 1; /* the extension maps output vertex g to glTF vertex g */
    p.vertex_map = &vm;
    if (dmc_encode(welded, &p, NULL, bytes, &size, &stats, &err) != DMC_OK)
        goto fail;
    st->clip = clip;
    st->data = *bytes;
    st->size = size;
    st->timing = dmc_animation_timing(gi->baked);
    st->frame_count = dmc_animation_frame_count(gi->baked);
    rc = EXIT_OK;
    goto out;
fail:
    fprintf(stderr, "dmcenc: %s: %s\n", in, err.message);
out:
    dmc_animation_destroy(welded);
    dmc_animation_destroy(gi->baked);
    gi->baked = NULL;
    free(gi->map);
    gi->map = NULL;
    return rc;
}

/* A clip name as a JSON string (quotes, backslashes and control bytes escaped). */
static void print_json_string(const char *s)
{
    putchar('"');
    for (; *s; s++) {
        if (*s == '"' || *s == '\\')
            printf("\\%c", *s);
        else if ((unsigned char)*s < 0x20)
            printf("\\u%04x", (unsigned char)*s);
        else
            putchar(*s);
    }
    putchar('"');
}

/* What the scene output holds: a warning for each clip that kept its glTF
 * animation, then the sizes (or one JSON object). */
static void report_scene(const char *out, const gltf_input *gi, const dmc_gltf_stream *st, uint32_t n,
                         const dmc_gltf_scene_report *r, int quiet, int json)
{
    uint32_t i, streamed = 0;
    for (i = 0; i < r->note_count && !quiet; i++)
        fprintf(stderr, "dmcenc: warning: %s\n", r->notes[i]);
    for (i = 0; i < n; i++) {
        streamed += st[i].streamed != 0;
        if (!st[i].streamed && !quiet)
            fprintf(stderr, "dmcenc: warning: clip \"%s\": its dmc stream (%zu bytes) is not smaller than the "
                    "animation data it would replace (%llu bytes); the clip keeps its glTF animation\n",
                    dmc_gltf_clip_name(gi->gltf, st[i].clip), st[i].size, (unsigned long long)st[i].replaced_bytes);
    }
    if (json) {
        printf("{\"bytes\": %llu, \"source_bytes\": %llu, \"streams\": [", (unsigned long long)r->output_bytes,
               (unsigned long long)r->source_bytes);
        for (i = 0; i < n; i++) {
            printf("%s{\"clip\": %u, \"name\": ", i ? ", " : "", st[i].clip);
            print_json_string(dmc_gltf_clip_name(gi->gltf, st[i].clip));
            printf(", \"stream_bytes\": %zu, \"replaced_bytes\": %llu, \"streamed\": %s, \"frames\": %u}",
                   st[i].size, (unsigned long long)st[i].replaced_bytes, st[i].streamed ? "true" : "false",
                   st[i].frame_count);
        }
        printf("]}\n");
    } else if (!quiet) {
        printf("%s: %llu bytes (source %llu bytes), %u of %u clip(s) streamed\n", out,
               (unsigned long long)r->output_bytes, (unsigned long long)r->source_bytes, streamed, n);
        for (i = 0; i < n; i++)
            printf("  clip %u \"%s\": stream %zu bytes, %u frames, replaces %llu bytes of animation: %s\n",
                   st[i].clip, dmc_gltf_clip_name(gi->gltf, st[i].clip), st[i].size, st[i].frame_count,
                   (unsigned long long)st[i].replaced_bytes, st[i].streamed ? "streamed" : "kept as glTF");
    }
}

/* -o OUT.dmc.glb: every chosen clip encoded, then the source written
 * with the streams (dmc_gltf_write_scene). */
static int encode_scene(const char *in, const char *out, const char *clip_arg, double fps, double tolerance,
                        uint32_t uv_bits, const dmc_encoder_params *p, const dmc_rd_target *target, int exhaustive,
                        int quiet, int json, gltf_input *gi)
{
    dmc_error err = {0};
    dmc_gltf_scene_report report;
    dmc_gltf_stream *st = NULL;
    uint8_t **bytes = NULL;
    uint32_t i, n = 1, clip = 0;
    int rc = EXIT_BAD_DATA, all;
    if (fps == 0)
        return cli_usage_error("dmcenc", "-o %s: the DMC_vertex_animation extension needs uniform frames; give "
                               "--fps N, not keys", out);
    rc = open_animated_gltf(in, quiet, gi);
    if (rc != EXIT_OK)
        return rc;
    rc = EXIT_BAD_DATA; /* until the file is written */
    /* a clip named "all" wins, as names win over indices */
    all = clip_arg && !strcmp(clip_arg, "all") && dmc_gltf_find_clip(gi->gltf, "all", &clip, NULL) != DMC_OK;
    if (all)
        n = dmc_gltf_clip_count(gi->gltf);
    else if (clip_arg && (rc = find_clip(in, gi->gltf, clip_arg, quiet, &clip)) != EXIT_OK)
        return rc;
    st = calloc(n, sizeof *st);
    bytes = calloc(n, sizeof *bytes);
    if (!st || !bytes) {
        fprintf(stderr, "dmcenc: out of memory\n");
        goto done;
    }
    for (i = 0; i < n; i++)
        if (encode_scene_clip(in, gi, all ? i : clip, fps, tolerance, uv_bits, *p, target, exhaustive, &st[i],
                              &bytes[i]) != EXIT_OK)
            goto done;
    if (dmc_gltf_write_scene(gi->gltf, in, out, st, n, &report, &err) != DMC_OK) {
        fprintf(stderr, "dmcenc: %s\n", err.message);
        goto done;
    }
    report_scene(out, gi, st, n, &report, quiet, json);
    rc = EXIT_OK;
done:
    for (i = 0; bytes && i < n; i++)
        dmc_buffer_free(NULL, bytes[i]);
    free(bytes);
    free(st);
    return rc;
}

/* Refuses, before anything is read (an encode with a target takes
 * minutes), an output that would overwrite an input, one whose name says
 * another format than what is written, and one whose directory cannot
 * take it. */
static int check_outputs(const char *in, const char *mesh, const char *out, const char *csv, int convert)
{
    int rc;
    if ((rc = cli_refuse_same_file("dmcenc", "-o", out, "input", in)) != EXIT_OK ||
        (rc = cli_refuse_same_file("dmcenc", "-o", out, "mesh", mesh)) != EXIT_OK ||
        (rc = cli_refuse_same_file("dmcenc", "--csv", csv, "input", in)) != EXIT_OK ||
        (rc = cli_refuse_same_file("dmcenc", "--csv", csv, "mesh", mesh)) != EXIT_OK)
        return rc;
    if (out && strcmp(out, "-") && !convert && !cli_has_extension(out, ".dmc") && !is_scene_output(out))
        return cli_usage_error("dmcenc", "-o %s: dmcenc writes a .dmc file (or - for standard output)", out);
    if (out && convert && dmc_guess_format(out) == DMC_FORMAT_UNKNOWN)
        return cli_usage_error("dmcenc", "-o %s: --convert writes .pc2, .mdd, .obj, an OBJ pattern such as "
                               "f_%%04d.obj, .glb or .gltf", out);
    if ((rc = cli_check_output_dir("dmcenc", "-o", out)) != EXIT_OK)
        return rc;
    return cli_check_output_dir("dmcenc", "--csv", csv);
}

int main(int argc, char **argv)
{
    const char *in = NULL, *out = NULL, *mesh = NULL;
    int verbose = 0, quiet = 0, json = 0, i, rc = EXIT_BAD_DATA;
    dmc_encoder_params p;
    dmc_animation *anim = NULL, *decoded = NULL;
    dmc_encode_stats stats;
    dmc_error err = {0};
    uint8_t *bytes = NULL;
    size_t size = 0;
    double t0, t_enc, t_dec = 0, t_opt = 0, V, F;
    dmc_metric_result m;
    int have_metric = 0, optimise = 0, no_progress = 0, rd_curve = 0, curve_modes = 1, exhaustive = 0;
    double curve[3] = {0, 0, 0};
    const char *csv_path = NULL;
    dmc_rd_target rd;
    dmc_rd_result rdr;
    FILE *report;
    gltf_input gi = {NULL, NULL, NULL, 0};
    const char *clip_arg = NULL;
    double fps = 30.0, weld_tolerance = DMC_WELD_TOLERANCE_DEFAULT;
    uint32_t uv_bits = 12;
    int order = -1; /* --keep-order 1, --reorder 0, else by the input */
    int list_clips_only = 0, convert = 0, weld = 0, is_gltf, gltf_order = 0, tolerance_given = 0;
    uint64_t vmap_bytes = 0;
    dmc_vertex_map_input vertex_map;

    dmc_encoder_params_default(&p);
    dmc_rd_target_default(&rd);
    rd.threads = 2; /* the metric's share of an invocation, on two cores */
    for (i = 1; i < argc; i++) {
        const char *a = argv[i], *v = i + 1 < argc ? argv[i + 1] : NULL;
        uint32_t u;
        if (!strcmp(a, "--help") || !strcmp(a, "-h")) {
            usage(stdout);
            return EXIT_OK;
        } else if (!strcmp(a, "--version")) {
            return cli_version("dmcenc");
        } else if (!strcmp(a, "-o")) {
            if (!v) return bad_usage("-o needs a file", NULL);
            out = v; i++;
        } else if (!strcmp(a, "--mesh")) {
            if (!v) return bad_usage("--mesh needs a file", NULL);
            mesh = v; i++;
        } else if (!strcmp(a, "-b") || !strcmp(a, "--basis")) {
            if (!cli_parse_u32(v, 0, 65535, &p.basis_count)) return bad_usage("-b needs an integer 0..65535", v);
            i++;
        } else if (!strcmp(a, "-k") || !strcmp(a, "--qr")) {
            if (!cli_parse_double(v, &p.k) || p.k < -30 || p.k > 30) return bad_usage("-k needs a number -30..30", v);
            i++;
        } else if (!strcmp(a, "--qb")) {
            if (!cli_parse_double(v, &p.qb) || p.qb < 2 || p.qb > 28) return bad_usage("--qb needs a number 2..28", v);
            i++;
        } else if (!strcmp(a, "--anchors")) {
            if (!cli_parse_u32(v, 1, DMC_MAX_VERTICES, &p.anchor_count)) return bad_usage("--anchors needs a positive integer", v);
            i++;
        } else if (!strcmp(a, "--patch-vertices")) {
            if (v && !strcmp(v, "none"))
                p.patch_vertices = DMC_PATCH_VERTICES_NONE;
            else if (!cli_parse_u32(v, 256, UINT32_MAX, &p.patch_vertices))
                return bad_usage("--patch-vertices needs an integer of at least 256, or none", v);
            i++;
        } else if (!strcmp(a, "--segment")) {
            if (!cli_parse_u32(v, 1, DMC_MAX_FRAMES, &p.segment_frames)) return bad_usage("--segment needs a positive integer", v);
            i++;
        } else if (!strcmp(a, "--seed")) {
            if (!cli_parse_u32(v, 0, UINT32_MAX, &u)) return bad_usage("--seed needs an integer", v);
            p.seed = u; i++;
        } else if (!strcmp(a, "--anchor-trials")) {
            if (!cli_parse_u32(v, 1, 64, &p.anchor_trials)) return bad_usage("--anchor-trials needs an integer 1..64", v);
            i++;
        } else if (!strcmp(a, "--threads")) {
            if (!cli_parse_u32(v, 1, 64, &p.threads)) return bad_usage("--threads needs an integer 1..64", v);
            rd.threads = p.threads; /* the optimiser's metric too */
            i++;
        } else if (!strcmp(a, "--sted") || !strcmp(a, "--kg") || !strcmp(a, "--bpfv")) {
            if (!cli_parse_double(v, &rd.value) || !(rd.value > 0)) return bad_usage("the target needs a positive number", v);
            rd.metric = !strcmp(a, "--kg") ? DMC_RD_KG : DMC_RD_STED;
            rd.constraint = !strcmp(a, "--bpfv") ? DMC_RD_RATE : DMC_RD_DISTORTION;
            optimise = 1;
            i++;
        } else if (!strcmp(a, "--slope")) {
            if (!cli_parse_double(v, &rd.value) || !(rd.value > 0)) return bad_usage("--slope needs a positive number", v);
            rd.constraint = DMC_RD_SLOPE;
            optimise = 1;
            i++;
        } else if (!strcmp(a, "--fix")) {
            const char *t = v;
            if (!v) return bad_usage("--fix needs b, k or qb (FAMC: first, translation, transform, weight, residual)", NULL);
            while (*t) {
                size_t n = strcspn(t, ",");
                uint32_t bit = fix_bit(t, n);
                if (!bit)
                    return bad_usage("--fix needs b, k or qb (FAMC: first, translation, transform, weight, residual), "
                                     "comma-separated", v);
                rd.fixed |= bit;
                t += n + (t[n] == ',');
            }
            i++;
        } else if (!strcmp(a, "--basis-adapt")) {
            if (!cli_parse_double(v, &p.basis_adapt) || p.basis_adapt < 0 || p.basis_adapt > 2)
                return bad_usage("--basis-adapt needs a number 0..2", v);
            i++;
        } else if (!strcmp(a, "--geometry-columns")) {
            if (v && !strcmp(v, "auto"))
                p.geometry_columns = DMC_GEOMETRY_COLUMNS_AUTO;
            else if (!cli_parse_u32(v, 0, 255, &p.geometry_columns))
                return bad_usage("--geometry-columns needs auto or an integer 0..255", v);
            i++;
        } else if (!strcmp(a, "--part-values")) {
            if (v && !strcmp(v, "none"))
                p.part_values = DMC_PART_VALUES_NONE;
            else if (!cli_parse_u32(v, 1, DMC_PART_VALUES_NONE - 1, &p.part_values))
                return bad_usage("--part-values needs none or a positive integer", v);
            i++;
        } else if (!strcmp(a, "--noise-shaping")) {
            if (!cli_parse_double(v, &p.noise_shaping) || p.noise_shaping < 0 || p.noise_shaping > 1)
                return bad_usage("--noise-shaping needs a number 0..1", v);
            i++;
        } else if (!strcmp(a, "--step-adapt")) {
            if (!cli_parse_double(v, &p.step_adapt) || p.step_adapt < 0 || p.step_adapt > 2)
                return bad_usage("--step-adapt needs a number 0..2", v);
            i++;
        } else if (!strcmp(a, "--mode")) {
            if (v && !strcmp(v, "laplacian"))
                p.mode = DMC_MODE_LAPLACIAN;
            else if (v && !strcmp(v, "coddyc"))
                p.mode = DMC_MODE_CODDYC;
            else if (v && !strcmp(v, "famc"))
                p.mode = DMC_MODE_FAMC;
            else
                return bad_usage("--mode needs laplacian, coddyc or famc", v);
            i++;
        } else if (famc_option(a, &p)) {
            double *q = famc_option(a, &p);
            int threshold = q == &p.famc_threshold;
            if (!cli_parse_double(v, q) || (threshold ? *q < 0 : (*q < -64 || *q > 64)))
                return bad_usage(threshold ? "--famc-threshold needs a number >= 0"
                                           : "FAMC step exponents need a number -64..64", v);
            i++;
        } else if (!strcmp(a, "--rd-curve")) {
            if (!v || sscanf(v, "%lf:%lf:%lf", &curve[0], &curve[1], &curve[2]) != 3 || !(curve[0] > 0) ||
                !(curve[1] >= curve[0]) || !(curve[2] > 0) || (curve[1] - curve[0]) / curve[2] > 1000)
                return bad_usage("--rd-curve needs A:B:STEP with 0 < A <= B and STEP > 0", v);
            rd_curve = 1;
            i++;
        } else if (!strcmp(a, "--csv")) {
            if (!v) return bad_usage("--csv needs a file", NULL);
            csv_path = v;
            i++;
        } else if (!strcmp(a, "--metric")) {
            if (v && !strcmp(v, "sted")) rd.metric = DMC_RD_STED;
            else if (v && !strcmp(v, "kg")) rd.metric = DMC_RD_KG;
            else return bad_usage("--metric needs sted or kg", v);
            i++;
        } else if (!strcmp(a, "--modes")) {
            if (!v) return bad_usage("--modes needs laplacian, coddyc or famc (comma-separated)", NULL);
            curve_modes = 0;
            if (strstr(v, "laplacian")) curve_modes |= 1;
            if (strstr(v, "coddyc")) curve_modes |= 2;
            if (strstr(v, "famc")) curve_modes |= 4;
            if (!curve_modes) return bad_usage("--modes needs laplacian, coddyc or famc (comma-separated)", v);
            i++;
        } else if (!strcmp(a, "--exhaustive")) {
            exhaustive = 1;
        } else if (!strcmp(a, "--no-progress")) {
            no_progress = 1;
        } else if (!strcmp(a, "--list-clips")) {
            list_clips_only = 1;
        } else if (!strcmp(a, "--clip")) {
            if (!v) return bad_usage("--clip needs a name or an index", NULL);
            clip_arg = v; i++;
        } else if (!strcmp(a, "--fps")) {
            if (v && !strcmp(v, "keys"))
                fps = 0;
            /* a bound below as well: 5e-324 fps would make one frame last forever */
            else if (!cli_parse_double(v, &fps) || !(fps >= 1e-3) || fps > 10000)
                return bad_usage("--fps needs frames per second from 0.001 to 10000, or keys", v);
            i++;
        } else if (!strcmp(a, "--weld-tolerance")) {
            if (!cli_parse_double(v, &weld_tolerance) || !(weld_tolerance >= 0) ||
                weld_tolerance > DMC_WELD_TOLERANCE_MAX)
                return bad_usage("--weld-tolerance needs a fraction of the diagonal from 0 to 0.01", v);
            tolerance_given = 1;
            i++;
        } else if (!strcmp(a, "--gltf-order")) {
            gltf_order = 1;
        } else if (!strcmp(a, "--convert")) {
            convert = convert ? convert : 1;
        } else if (!strcmp(a, "--weld")) {
            weld = 1;
        } else if (!strcmp(a, "--uv-bits")) {
            if (!cli_parse_u32(v, 0, 24, &uv_bits)) return bad_usage("--uv-bits needs an integer 0..24", v);
            i++;
        } else if (!strcmp(a, "--keep-order")) {
            order = 1;
        } else if (!strcmp(a, "--reorder")) {
            order = 0;
        } else if (!strcmp(a, "-v") || !strcmp(a, "--verbose")) {
            verbose = 1;
        } else if (!strcmp(a, "-q") || !strcmp(a, "--quiet")) {
            quiet = 1;
        } else if (!strcmp(a, "--json")) {
            json = 1;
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
    if (rd.fixed && !optimise && !rd_curve) {
        if (rd.fixed & (rd.fixed - 1))
            return bad_usage("--fix without a target holds exactly one parameter", NULL);
        rd.constraint = DMC_RD_PARAMETER;
        optimise = 1;
    }
    is_gltf = strcmp(in, "-") && dmc_guess_format(in) == DMC_FORMAT_GLTF;
    /* a point cache round-trips in its own order unless delivered reordered */
    p.keep_order = order >= 0 ? order : !is_gltf;
    if (weld && !convert)
        return bad_usage("--weld goes with --convert", NULL);
    if (weld)
        convert = 2;
    if ((list_clips_only || convert || clip_arg || tolerance_given) && !is_gltf)
        return bad_usage("--list-clips, --clip, --convert and --weld-tolerance need a .gltf or .glb input", in);
    if (!out && !rd_curve && !list_clips_only)
        return bad_usage("no output: give -o OUT.dmc (or -o - for standard output)", NULL);
    if (!list_clips_only && (rc = check_outputs(in, mesh, out, rd_curve ? csv_path : NULL, convert)) != EXIT_OK)
        return rc;
    rc = EXIT_BAD_DATA;

    if (is_gltf && list_clips_only) {
        rc = list_gltf(in, quiet, &gi);
        goto done;
    }
    if (is_scene_output(out) && (!is_gltf || convert || rd_curve)) {
        rc = bad_usage("-o OUT.dmc.glb needs a .gltf or .glb input, and neither --convert nor --rd-curve", out);
        goto done;
    }
    if (clip_arg && !strcmp(clip_arg, "all") && !is_scene_output(out) && !list_clips_only) {
        rc = bad_usage("--clip all needs an output named OUT.dmc.glb or OUT.dmc.gltf", NULL);
        goto done;
    }
    if (is_gltf && is_scene_output(out)) {
        rc = encode_scene(in, out, clip_arg, fps, weld_tolerance, uv_bits, &p, optimise ? &rd : NULL, exhaustive,
                          quiet, json, &gi);
        goto done;
    }
    if (is_gltf) {
        rc = load_gltf(in, clip_arg, fps, weld_tolerance, convert, quiet, &gi, &anim);
        if (rc != EXIT_OK)
            goto done;
        rc = EXIT_BAD_DATA;
        if (convert) {
            const dmc_animation *w = convert == 2 ? anim : gi.baked;
            if (dmc_write_animation(out, DMC_FORMAT_UNKNOWN, w, &err) != DMC_OK) {
                fprintf(stderr, "dmcenc: %s\n", err.message);
                goto done;
            }
            if (!quiet)
                printf("%s: %u %s vertices x %u frames at %g fps, baked in %.0f ms\n", out,
                       dmc_animation_vertex_count(w), convert == 2 ? "welded" : "glTF", dmc_animation_frame_count(w),
                       dmc_animation_timing(w).fps, gi.bake_seconds * 1e3);
            rc = EXIT_OK;
            goto done;
        }
    } else if ((!strcmp(in, "-") ? load_stdin(mesh, &anim) : cli_load("dmcenc", in, mesh, &anim)) != DMC_OK) {
        goto done;
    }
    if (!dmc_animation_triangle_count(anim)) {
        fprintf(stderr, "dmcenc: %s has no triangles; give them with --mesh M.obj\n", in);
        rc = EXIT_USAGE;
        goto done;
    }
    if (rd_curve) {
        rc = write_rd_curve(anim, &p, &rd, curve, curve_modes, csv_path, quiet || no_progress);
        goto done;
    }
    if (optimise) {
        t0 = seconds();
        rd.progress_opaque = &p;
        if (!quiet && !no_progress && isatty(2))
            rd.progress = show_progress;
        if ((exhaustive ? dmc_optimise_exhaustive(anim, &rd, &p, &rdr, &err)
                        : dmc_optimise(anim, &rd, &p, &rdr, &err)) != DMC_OK) {
            if (rd.progress)
                fputc('\n', stderr);
            fprintf(stderr, "dmcenc: %s: %s\n", in, err.message);
            goto done;
        }
        if (rd.progress)
            fputc('\n', stderr); /* end the progress line */
        t_opt = seconds() - t0;
        if (!quiet && !json)
            print_optimised(strcmp(out, "-") ? stdout : stderr, &rd, &p, &rdr, seconds() - t0);
    }
    if (is_gltf) {
        /* the map back to the glTF vertices (and their UVs), written by the encoder */
        vertex_map.vertex_count = dmc_animation_vertex_count(gi.baked);
        vertex_map.map = gi.map;
        vertex_map.triangles = dmc_animation_triangles(gi.baked);
        vertex_map.texcoords = uv_bits ? dmc_gltf_texcoords(gi.gltf) : NULL;
        vertex_map.uv_bits = uv_bits;
        vertex_map.keep_order = gltf_order;
        p.vertex_map = &vertex_map;
    }
    t0 = seconds();
    if (dmc_encode(anim, &p, NULL, &bytes, &size, &stats, &err) != DMC_OK) {
        fprintf(stderr, "dmcenc: %s: %s\n", in, err.message);
        goto done;
    }
    t_enc = seconds() - t0;
    vmap_bytes = stats.vertex_map_bytes;
    if (verbose) {
        dmc_metric *metric = NULL;
        t0 = seconds();
        if (dmc_decode(bytes, size, NULL, &decoded, &err) != DMC_OK) {
            fprintf(stderr, "dmcenc: decoding the result failed: %s\n", err.message);
            goto done;
        }
        t_dec = seconds() - t0;
        /* measure in the input's vertex order (files without it decode in
         * the coder's order, which dmc_vertex_order tells) */
        if (!p.keep_order) {
            uint32_t n = dmc_animation_vertex_count(anim), nf = dmc_animation_frame_count(anim), f, v;
            uint32_t *order = malloc((size_t)n * sizeof *order);
            float *tmp = malloc((size_t)n * 3 * sizeof *tmp);
            float *pos = dmc_animation_positions(decoded);
            if (!order || !tmp || dmc_vertex_order(anim, NULL, order, &err) != DMC_OK) {
                free(order);
                free(tmp);
                fprintf(stderr, "dmcenc: cannot measure: %s\n", err.message);
                goto done;
            }
            for (f = 0; f < nf; f++) {
                float *frame = pos + (size_t)f * n * 3;
                memcpy(tmp, frame, (size_t)n * 3 * sizeof *tmp);
                for (v = 0; v < n; v++)
                    memcpy(frame + 3 * (size_t)order[v], tmp + 3 * (size_t)v, 3 * sizeof *tmp);
            }
            free(order);
            free(tmp);
        }
        {
            dmc_sted_params sp;
            dmc_sted_params_default(&sp);
            sp.threads = 2;
            if (dmc_metric_create(&sp, dmc_animation_vertex_count(anim), dmc_animation_frame_count(anim),
                                  dmc_animation_positions_const(anim), DMC_FLOAT32,
                                  dmc_animation_triangles(anim), dmc_animation_triangle_count(anim), NULL,
                                  &metric, &err) == DMC_OK &&
                dmc_metric_evaluate(metric, dmc_animation_positions_const(decoded), DMC_FLOAT32, &m, &err) == DMC_OK)
                have_metric = 1;
            else
                fprintf(stderr, "dmcenc: cannot measure: %s\n", err.message);
        }
        dmc_metric_destroy(metric);
    }
    if (!write_output(out, bytes, size))
        goto done;
    rc = EXIT_OK;
    V = dmc_animation_vertex_count(anim);
    F = dmc_animation_frame_count(anim);
    report = strcmp(out, "-") ? stdout : stderr;
    if (json) {
        fprintf(report,
                "{\"bytes\": %llu, \"bpfv\": %.6f, \"bpfv_without_connectivity\": %.6f, "
                "\"connectivity_bytes\": %llu, \"permutation_bytes\": %llu, \"anchor_bytes\": %llu, \"segment_bytes\": %llu, "
                "\"mean_basis_bytes\": %llu, \"vertices\": %.0f, \"frames\": %.0f, \"segments\": %u, "
                "\"basis\": %u, \"anchors\": %u, \"k\": %g, \"qb\": %g, \"encode_ms\": %.1f",
                (unsigned long long)stats.total_bytes, stats.total_bytes * 8.0 / (V * F),
                (stats.total_bytes - stats.connectivity_bytes) * 8.0 / (V * F),
                (unsigned long long)stats.connectivity_bytes, (unsigned long long)stats.permutation_bytes,
                (unsigned long long)stats.anchor_bytes, (unsigned long long)stats.segment_bytes,
                (unsigned long long)stats.mean_basis_bytes, V, F,
                stats.segment_count, stats.basis_count, stats.anchor_count, p.k, p.qb, t_enc * 1e3);
        fprintf(report, ", \"mode\": \"%s\"", mode_name(p.mode));
        if (p.mode == DMC_MODE_FAMC)
            fprintf(report, ", \"clusters\": %u, \"famc_first\": %g, \"famc_translation\": %g, \"famc_transform\": %g, "
                    "\"famc_weight\": %g, \"famc_residual\": %g, \"famc_threshold\": %g", stats.cluster_count,
                    p.famc_first, p.famc_translation, p.famc_transform, p.famc_weight, p.famc_residual,
                    p.famc_threshold);
        if (have_metric)
            fprintf(report, ", \"sted\": %.8g, \"kg\": %.8g, \"decode_ms\": %.1f", m.sted, m.kg, t_dec * 1e3);
        if (optimise)
            fprintf(report, ", \"invocations\": %u, \"optimise_ms\": %.1f, \"target_met\": %s", rdr.invocations,
                    t_opt * 1e3, rdr.met ? "true" : "false");
        if (is_gltf)
            fprintf(report, ", \"gltf_vertices\": %u, \"vertex_map_bytes\": %llu, \"bake_ms\": %.1f",
                    dmc_animation_vertex_count(gi.baked), (unsigned long long)vmap_bytes, gi.bake_seconds * 1e3);
        fprintf(report, "}\n");
    } else if (!quiet) {
        fprintf(report, "%s: %llu bytes, %.4f bpfv (%.4f without connectivity), %.0f vertices x %.0f frames\n",
                out, (unsigned long long)stats.total_bytes, stats.total_bytes * 8.0 / (V * F),
                (stats.total_bytes - stats.connectivity_bytes) * 8.0 / (V * F), V, F);
        fprintf(report, "  connectivity %llu B (%.2f bits/vertex), permutation %llu B, anchors %llu B, segments %llu B (mean+basis %llu B)\n",
                (unsigned long long)stats.connectivity_bytes, stats.connectivity_bytes * 8.0 / V,
                (unsigned long long)stats.permutation_bytes, (unsigned long long)stats.anchor_bytes,
                (unsigned long long)stats.segment_bytes,
                (unsigned long long)stats.mean_basis_bytes);
        if (p.mode == DMC_MODE_FAMC)
            fprintf(report, "  %u segment(s), FAMC: %u clusters (first segment), steps 2^-%g %g %g %g %g, threshold %g; "
                    "encoded in %.0f ms\n", stats.segment_count, stats.cluster_count, p.famc_first,
                    p.famc_translation, p.famc_transform, p.famc_weight, p.famc_residual, p.famc_threshold,
                    t_enc * 1e3);
        else
            fprintf(report, "  %u segment(s), B=%u, k=%g, QB=%g, %u anchors; encoded in %.0f ms\n",
                    stats.segment_count, stats.basis_count, p.k, p.qb, stats.anchor_count, t_enc * 1e3);
        if (have_metric)
            fprintf(report, "  STED %.6f, KG %.6f (decoded in %.0f ms)\n", m.sted, m.kg, t_dec * 1e3);
        if (is_gltf)
            fprintf(report, "  glTF: %u vertices welded to %.0f, %.0f frames baked at %g fps in %.0f ms; vertex map %llu B%s\n",
                    dmc_animation_vertex_count(gi.baked), V, F, dmc_animation_timing(gi.baked).fps,
                    gi.bake_seconds * 1e3, (unsigned long long)vmap_bytes,
                    uv_bits && dmc_gltf_texcoords(gi.gltf) ? " (with UVs)" : "");
    }
done:
    dmc_gltf_destroy(gi.gltf);
    dmc_animation_destroy(gi.baked);
    free(gi.map);
    dmc_buffer_free(NULL, bytes);
    dmc_animation_destroy(anim);
    dmc_animation_destroy(decoded);
    return rc;
}
