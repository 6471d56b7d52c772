/*
 * make_vectors.c - writes the test vectors in tests/vectors/ (`make vectors`).
 *
 *   make_vectors [DIR]      (default tests/vectors)
 *
 * Encodes small synthetic animations (vectors.h, vec_source) with
 * dmc_encode at fixed parameters, derives invalid files from them by
 * editing bytes (recomputing the CRC where the edit is meant to reach a
 * check behind it), decodes everything with the native decoder and writes
 * the .dmc files and DIR/manifest.json with the hashes of the decoded output
 * (tests/vectors/vectors.h says what is hashed) and each valid file's max
 * error against its source with a bound on it (error_bound below), and the
 * tables of DIR/README.md. Every invalid file must fail with the status the
 * format specification prescribes and a message containing a given phrase,
 * every valid file must decode within its bound; the program exits
 * non-zero if one does not.
 *
 * The .dmc files are the inputs and are committed; if the encoder changes,
 * they stay valid. Regenerate only when the decoder's output changes on
 * purpose (then the change is a format change: see docs/FORMAT.md).
 */
#include "dmc.h"
#include "vectors.h"
#include "dmc_io.h"

#include <math.h>
#include <stdarg.h>

#define MAX_VECTORS 64

typedef struct vector {
    const char *name, *description;
    uint8_t *bytes;
    size_t size;
    /* valid files: the animation encoded (vec_source's name), k, the
     * encoder's stats and, measured, the error and its bound */
    const char *source;
    double k;
    dmc_encode_stats stats;
    double max_error, bound;
    /* invalid files */
    const char *status, *phrase;
} vector;

static vector valid[MAX_VECTORS], invalid[MAX_VECTORS];
static int n_valid, n_invalid;

static void die(const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "make_vectors: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n");
    va_end(ap);
    exit(1);
}

static void check(dmc_status st, const dmc_error *err, const char *what)
{
    if (st != DMC_OK)
        die("%s: %s (%s)", what, err->message, dmc_status_string(st));
}

static uint8_t *copy_bytes(const uint8_t *p, size_t n)
{
    uint8_t *q = malloc(n ? n : 1);
    if (!q)
        die("out of memory");
    if (n)
        memcpy(q, p, n);
    return q;
}

static vector *add_valid(const char *name, const char *description, const char *source, uint8_t *bytes, size_t size)
{
    vector *v;
    if (n_valid == MAX_VECTORS)
        die("more than %d valid vectors", MAX_VECTORS);
    v = &valid[n_valid++];
    v->name = name;
    v->description = description;
    v->source = source;
    v->bytes = bytes;
    v->size = size;
    return v;
}

/* The valid vector of that name (made before). */
static vector *valid_named(const char *name)
{
    int i;
    for (i = 0; i < n_valid; i++)
        if (!strcmp(valid[i].name, name))
            return &valid[i];
    die("no valid vector %s", name);
    return NULL;
}

static void add_invalid(const char *name, const char *description, uint8_t *bytes, size_t size,
                        const char *status, const char *phrase)
{
    vector *v;
    if (n_invalid == MAX_VECTORS)
        die("more than %d invalid vectors", MAX_VECTORS);
    v = &invalid[n_invalid++];
    v->name = name;
    v->description = description;
    v->bytes = bytes;
    v->size = size;
    v->status = status;
    v->phrase = phrase;
}

static int coding_mode = 0; /* DMC_MODE_LAPLACIAN unless a vector says otherwise */
static double step_adapt = 1.0; /* the encoder's defaults unless a vector says otherwise */
static uint32_t geometry_columns = 3;
static double basis_adapt = 1.0; /* the default */
static uint32_t part_values = DMC_PART_VALUES_NONE; /* one chunk per segment unless a vector says otherwise */
static uint32_t patch_vertices = DMC_PATCH_VERTICES_NONE; /* one solve unless a vector says otherwise */

/* Encodes (and destroys) a at the vectors' fixed parameters and these. */
static uint8_t *encode_mapped(dmc_animation *a, uint32_t B, double qr, uint32_t segment_frames, uint32_t anchors,
                              int keep_order, const dmc_vertex_map_input *vertex_map, size_t *size,
                              dmc_encode_stats *stats)
{
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *out = NULL, *copy;
    dmc_encoder_params_default(&p);
    p.basis_count = B;
    p.k = qr;
    p.qb = 12;
    p.segment_frames = segment_frames;
    p.anchor_count = anchors;
    p.keep_order = keep_order;
    p.seed = 1;
    p.anchor_trials = 1;
    p.mode = (dmc_mode)coding_mode;
    p.step_adapt = step_adapt;
    p.basis_adapt = basis_adapt;
    p.geometry_columns = geometry_columns;
    p.vertex_map = vertex_map;
    p.part_values = part_values;
    p.patch_vertices = patch_vertices;
    if (p.mode == DMC_MODE_FAMC)
        p.famc_residual = qr; /* the other FAMC steps at their defaults */
    check(dmc_encode(a, &p, NULL, &out, size, stats, &err), &err, "encode");
    copy = copy_bytes(out, *size);
    dmc_buffer_free(NULL, out);
    dmc_animation_destroy(a);
    return copy;
}

static uint8_t *encode_animation(dmc_animation *a, uint32_t B, double qr, uint32_t segment_frames,
                                 uint32_t anchors, int keep_order, size_t *size, dmc_encode_stats *stats)
{
    return encode_mapped(a, B, qr, segment_frames, anchors, keep_order, NULL, size, stats);
}

static dmc_animation *source_animation(const char *source)
{
    dmc_animation *a = vec_source(source);
    if (!a)
        die("vec_source does not know '%s'", source);
    return a;
}

/* Encodes the animation vec_source(source) at these parameters and adds it. */
static vector *add_encoded(const char *name, const char *description, const char *source, uint32_t B, double qr,
                           uint32_t segment_frames, uint32_t anchors, int keep_order)
{
    vector *v;
    size_t n;
    dmc_encode_stats stats;
    uint8_t *b = encode_animation(source_animation(source), B, qr, segment_frames, anchors, keep_order, &n, &stats);
    v = add_valid(name, description, source, b, n);
    v->k = qr;
    v->stats = stats;
    return v;
}

/* The seam grid vec_seam_animation(nx, ny, F) (source names its welded
 * animation), welded, encoded and given a vmap chunk (with UVs or with the
 * input order). */
static vector *add_vertex_map(const char *name, const char *description, const char *source, uint32_t nx, uint32_t ny,
                              uint32_t F, int with_uv, int keep_order)
{
    const double qr = 6;
    uint32_t G = nx * ny + ny;
    float *uv = malloc((size_t)G * 2 * sizeof *uv);
    dmc_animation *split = vec_seam_animation(nx, ny, F, uv), *welded = NULL;
    dmc_error err = {0};
    dmc_encode_stats stats;
    uint32_t *map = malloc(G * sizeof *map);
    dmc_vertex_map_input vm;
    uint8_t *out;
    size_t size;
    vector *v;
    check(dmc_weld(split, 0, NULL, &welded, map, &err), &err, "weld");
    if (dmc_animation_vertex_count(welded) != nx * ny)
        die("vertex_map: welding gave %u vertices, not %u", dmc_animation_vertex_count(welded), nx * ny);
    vm.vertex_count = G;
    vm.map = map;
    vm.triangles = dmc_animation_triangles(split);
    vm.texcoords = with_uv ? uv : NULL;
    vm.uv_bits = 10;
    vm.keep_order = keep_order;
    out = encode_mapped(welded, 4, qr, 0, 0, 0, &vm, &size, &stats); /* destroys welded */
    v = add_valid(name, description, source, out, size);
    v->k = qr;
    v->stats = stats;
    free(map);
    free(uv);
    dmc_animation_destroy(split);
    return v;
}

/* ---- the error bound -------------------------------------------------------------- */

/* Eigenvectors of the symmetric n x n matrix a (destroyed) by cyclic Jacobi
 * rotations: w[k] the eigenvalues, z[i n + k] their vectors. Independent of
 * the encoder's LAPACK PCA, which the bound is meant to check. */
static void jacobi(double *a, int n, double *w, double *z)
{
    int i, j, k, sweep;
    for (i = 0; i < n * n; i++)
        z[i] = i % (n + 1) == 0;
    for (sweep = 0; sweep < 100; sweep++) {
        double off = 0, all = 0;
        for (i = 0; i < n * n; i++) {
            all += a[i] * a[i];
            off += i % (n + 1) ? a[i] * a[i] : 0;
        }
        if (off <= 1e-26 * all)
            break;
        for (i = 0; i < n; i++)
            for (j = i + 1; j < n; j++) {
                double theta, t, c, s;
                if (a[i * n + j] == 0)
                    continue;
                theta = (a[j * n + j] - a[i * n + i]) / (2 * a[i * n + j]);
                t = (theta >= 0 ? 1 : -1) / (fabs(theta) + sqrt(theta * theta + 1));
                c = 1 / sqrt(t * t + 1);
                s = t * c;
                for (k = 0; k < n; k++) {
                    double x = a[k * n + i], y = a[k * n + j];
                    a[k * n + i] = c * x - s * y;
                    a[k * n + j] = s * x + c * y;
                }
                for (k = 0; k < n; k++) {
                    double x = a[i * n + k], y = a[j * n + k];
                    a[i * n + k] = c * x - s * y;
                    a[j * n + k] = s * x + c * y;
                }
                for (k = 0; k < n; k++) {
                    double x = z[k * n + i], y = z[k * n + j];
                    z[k * n + i] = c * x - s * y;
                    z[k * n + j] = s * x + c * y;
                }
            }
    }
    for (i = 0; i < n; i++)
        w[i] = a[i * n + i];
}

/* The largest |residual| of the exact rank-B PCA of frames first ..
 * first + Fs - 1 (trajectories centred on the mean over the vertices, as
 * the format's mean is): what B basis vectors cannot represent even
 * unquantised. */
static double pca_truncation(const dmc_animation *src, uint32_t first, uint32_t Fs, uint32_t B)
{
    uint32_t V = dmc_animation_vertex_count(src), v, b;
    int N = (int)(3 * Fs), i, j, *top = malloc((size_t)N * sizeof *top);
    const float *p = dmc_animation_positions_const(src);
    double *A = malloc((size_t)V * N * sizeof *A), *C = calloc((size_t)N * N, sizeof *C);
    double *w = malloc((size_t)N * sizeof *w), *z = malloc((size_t)N * N * sizeof *z), *r = malloc((size_t)N * sizeof *r);
    double worst = 0;
    if (!top || !A || !C || !w || !z || !r)
        die("out of memory");
    for (j = 0; j < N; j++) { /* column a Fs + t: axis a of frame first + t */
        double mean = 0;
        for (v = 0; v < V; v++)
            mean += A[(size_t)v * N + j] = p[((size_t)(first + j % Fs) * V + v) * 3 + j / Fs];
        mean /= V;
        for (v = 0; v < V; v++)
            A[(size_t)v * N + j] -= mean;
    }
    for (v = 0; v < V; v++)
        for (i = 0; i < N; i++)
            for (j = 0; j < N; j++)
                C[i * N + j] += A[(size_t)v * N + i] * A[(size_t)v * N + j];
    jacobi(C, N, w, z);
    for (i = 0; i < N; i++) { /* indices by decreasing eigenvalue */
        for (j = i; j > 0 && w[top[j - 1]] < w[i]; j--)
            top[j] = top[j - 1];
        top[j] = i;
    }
    for (v = 0; v < V; v++) {
        memcpy(r, A + (size_t)v * N, (size_t)N * sizeof *r);
        for (b = 0; b < B && b < (uint32_t)N; b++) {
            double d = 0;
            for (j = 0; j < N; j++)
                d += A[(size_t)v * N + j] * z[j * N + top[b]];
            for (j = 0; j < N; j++)
                r[j] -= d * z[j * N + top[b]];
        }
        for (j = 0; j < N; j++)
            worst = fabs(r[j]) > worst ? fabs(r[j]) : worst;
    }
    free(top);
    free(A);
    free(C);
    free(w);
    free(z);
    free(r);
    return worst;
}

static int edge_cmp(const void *a, const void *b)
{
    uint64_t x = *(const uint64_t *)a, y = *(const uint64_t *)b;
    return x < y ? -1 : x > y;
}

/* l: the mean length of the distinct triangle edges over all frames, as
 * the encoder defines it (computed here to check its). */
static double average_edge_length(const dmc_animation *src)
{
    uint32_t V = dmc_animation_vertex_count(src), F = dmc_animation_frame_count(src);
    uint32_t T = dmc_animation_triangle_count(src), f, k;
    const uint32_t *t = dmc_animation_triangles(src);
    const float *p = dmc_animation_positions_const(src);
    uint64_t *e = malloc(((size_t)T * 3 + 1) * sizeof *e);
    size_t n = 0, i, distinct = 0;
    double sum = 0;
    for (i = 0; i < (size_t)T * 3; i++) {
        uint32_t a = t[i], b = t[i - i % 3 + (i + 1) % 3];
        if (a != b)
            e[n++] = a < b ? (uint64_t)a << 32 | b : (uint64_t)b << 32 | a;
    }
    qsort(e, n, sizeof *e, edge_cmp);
    for (i = 0; i < n; i++) {
        const uint32_t a = (uint32_t)(e[i] >> 32), b = (uint32_t)e[i];
        if (i > 0 && e[i] == e[i - 1])
            continue;
        distinct++;
        for (f = 0; f < F; f++) {
            double d2 = 0;
            for (k = 0; k < 3; k++) {
                double d = (double)p[((size_t)f * V + a) * 3 + k] - p[((size_t)f * V + b) * 3 + k];
                d2 += d * d;
            }
            sum += sqrt(d2);
        }
    }
    free(e);
    return distinct ? sum / ((double)distinct * F) : 0;
}

/* The bound on a valid file's max error, per segment (B_s basis vectors)
 * and the largest over them:
 *
 *   pca_truncation + s / 16 + 2 sqrt(B_s) s + 1e-6,   s = l / 2^k
 *
 * The mean is rounded to steps of s / 8 (the encoder's rule). A basis
 * vector's features are coordinates rounded to s and solved back; as the
 * basis vectors are orthonormal, their errors reach a position at most
 * sqrt(B_s) times the largest, allowed here 4 rounding errors (s / 2) each,
 * which covers the basis's rounding too. That allowance is an assumption
 * (the solve's gain is not bounded here), sized from the vectors: they
 * need 2.7 at most (multi_segment.dmc). 1e-6 covers float positions. */
static double error_bound(const vector *v, const dmc_animation *src, const vec_result *r)
{
    double l = average_edge_length(src), s = l / pow(2.0, v->k), worst = 0;
    uint32_t i;
    if (!(fabs(l - v->stats.average_edge_length) <= 1e-9 * l))
        die("%s: average edge length %.17g, the encoder's %.17g", v->name, l, v->stats.average_edge_length);
    for (i = 0; i < r->info.segment_count; i++) {
        const vec_segment *g = &r->segments[i];
        /* FAMC (k: the residuals' exponent): the residuals close the loop,
         * so only their DCT coefficients' rounding (at most 0.8 s each,
         * dead zone included) reaches a position, at most sqrt(3 F) of
         * them through the orthonormal DCTs of its three axes */
        double b = r->info.mode == DMC_MODE_FAMC
                       ? 0.8 * sqrt(3.0 * g->frame_count) * s + 1e-6
                       : pca_truncation(src, g->first_frame, g->frame_count, g->basis_count) + s / 16 +
                             2 * sqrt((double)g->basis_count) * s + 1e-6;
        worst = b > worst ? b : worst;
    }
    return worst;
}

/* x rounded up to 4 significant digits, exactly as printed with %.4g. */
static double round_up(double x)
{
    double unit = pow(10.0, floor(log10(x)) - 3), y = ceil(x / unit) * unit;
    char buf[64];
    for (;;) {
        snprintf(buf, sizeof buf, "%.4g", y);
        if (strtod(buf, NULL) >= x)
            return strtod(buf, NULL);
        y += unit;
    }
}

/* ---- byte surgery ------------------------------------------------------------------ */

static uint32_t crc32(const uint8_t *p, size_t n)
{
    uint32_t c = 0xFFFFFFFFu;
    int k;
    while (n--) {
        c ^= *p++;
        for (k = 0; k < 8; k++)
            c = (c >> 1) ^ (0xEDB88320u & (0u - (c & 1u)));
    }
    return ~c;
}

static uint32_t le32(const uint8_t *p) { return p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24; }
static void put_le32(uint8_t *p, uint32_t v) { p[0] = (uint8_t)v; p[1] = (uint8_t)(v >> 8); p[2] = (uint8_t)(v >> 16); p[3] = (uint8_t)(v >> 24); }

/* Offset of chunk number `index` (0 = HEAD) with the given tag. */
static size_t chunk_offset(const uint8_t *b, size_t size, const char *tag, int index)
{
    size_t at = 8;
    int seen = 0;
    while (at + 12 <= size) {
        uint32_t len = le32(b + at + 4);
        if (memcmp(b + at, tag, 4) == 0 && seen++ == index)
            return at;
        at += 12 + (size_t)len;
    }
    die("no chunk %s #%d", tag, index);
    return 0;
}

static size_t chunk_end(const uint8_t *b, size_t at) { return at + 12 + le32(b + at + 4); }

static void fix_crc(uint8_t *b, size_t at)
{
    uint32_t len = le32(b + at + 4);
    put_le32(b + at + 8 + len, crc32(b + at, 8 + (size_t)len));
}

/* A copy of b with a chunk (tag, payload) inserted at byte `at`. */
static uint8_t *insert_chunk(const uint8_t *b, size_t size, size_t at, const char *tag,
                             const char *payload, size_t *out_size)
{
    size_t n = strlen(payload);
    uint8_t *q = malloc(size + 12 + n);
    memcpy(q, b, at);
    memcpy(q + at, tag, 4);
    put_le32(q + at + 4, (uint32_t)n);
    memcpy(q + at + 8, payload, n);
    fix_crc(q, at);
    memcpy(q + at + 12 + n, b + at, size - at);
    *out_size = size + 12 + n;
    return q;
}

/* ---- output ----------------------------------------------------------------------- */

static void write_file(const char *dir, const char *name, const uint8_t *b, size_t n)
{
    char path[4096];
    FILE *f;
    snprintf(path, sizeof path, "%s/%s", dir, name);
    f = fopen(path, "wb");
    if (!f || fwrite(b, 1, n, f) != n || fclose(f) != 0)
        die("cannot write %s", path);
}

static void json_string(FILE *f, const char *s)
{
    fputc('"', f);
    for (; *s; s++) {
        if (*s == '"' || *s == '\\')
            fprintf(f, "\\%c", *s);
        else if ((unsigned char)*s < 0x20)
            fprintf(f, "\\u%04x", (unsigned)(unsigned char)*s);
        else
            fputc(*s, f);
    }
    fputc('"', f);
}

static void md_text(FILE *f, const char *s)
{
    for (; *s; s++) {
        if (*s == '|')
            fputc('\\', f);
        fputc(*s, f);
    }
}

/* Rewrites DIR/README.md's tables between their marker comments, keeping
 * the prose around them; skipped (with a note) where DIR has no README.md. */
static void write_readme(const char *dir)
{
    static const char *const kinds[2] = {"valid", "invalid"};
    char path[4096], begin[96], end[96];
    char *text, *out = NULL;
    size_t size = 0, n;
    FILE *f, *o;
    int k, i;
    snprintf(path, sizeof path, "%s/README.md", dir);
    f = fopen(path, "rb");
    if (!f) {
        printf("no %s: its tables are not written\n", path);
        return;
    }
    text = malloc((1 << 20) + 1);
    if (!text)
        die("out of memory");
    n = fread(text, 1, 1 << 20, f);
    fclose(f);
    if (n == 1 << 20)
        die("%s is too long", path);
    text[n] = 0;
    o = open_memstream(&out, &size);
    if (!o)
        die("out of memory");
    {
        const char *at = text;
        for (k = 0; k < 2; k++) {
            const char *b, *e;
            snprintf(begin, sizeof begin, "<!-- generated by make_vectors: %s files begin -->\n", kinds[k]);
            snprintf(end, sizeof end, "<!-- generated by make_vectors: %s files end -->", kinds[k]);
            b = strstr(at, begin);
            e = b ? strstr(b, end) : NULL;
            if (!e)
                die("%s lacks the markers '%s' and '%s'", path, begin, end);
            fwrite(at, 1, (size_t)(b - at) + strlen(begin), o);
            if (k == 0) {
                fprintf(o, "| file | what it covers | max error | bound |\n|---|---|---|---|\n");
                for (i = 0; i < n_valid; i++) {
                    fprintf(o, "| `%s` | ", valid[i].name);
                    md_text(o, valid[i].description);
                    fprintf(o, " | %.5g | %.4g |\n", valid[i].max_error, valid[i].bound);
                }
            } else {
                fprintf(o, "| file | what it is | status | message contains |\n|---|---|---|---|\n");
                for (i = 0; i < n_invalid; i++) {
                    fprintf(o, "| `%s` | ", invalid[i].name);
                    md_text(o, invalid[i].description);
                    fprintf(o, " | `%s` | `%s` |\n", invalid[i].status, invalid[i].phrase);
                }
            }
            at = e;
        }
        fputs(at, o);
    }
    fclose(o);
    f = fopen(path, "wb");
    if (!f || fwrite(out, 1, size, f) != size || fclose(f) != 0)
        die("cannot write %s", path);
    free(out);
    free(text);
}

static void same_result(const vec_result *a, const vec_result *b, const char *name)
{
    uint32_t i;
    if (a->status != b->status || strcmp(a->positions, b->positions) || strcmp(a->triangles, b->triangles) ||
        strcmp(a->positions_original, b->positions_original) || a->segments_decoded != b->segments_decoded)
        die("%s: decoding in small pieces gives another result", name);
    for (i = 0; i < a->segments_decoded; i++)
        if (strcmp(a->segments[i].sha256, b->segments[i].sha256))
            die("%s: segment %u differs when decoded in small pieces", name, i);
}

int main(int argc, char **argv)
{
    const char *dir = argc > 1 ? argv[1] : "tests/vectors";
    char path[4096];
    FILE *f;
    uint8_t *m, *b;
    size_t ms, n, at;
    int i;

    /* ---- valid files (the sources: vectors.h, vec_source) ---- */
    add_encoded("multi_segment.dmc",
                "9 x 7 grid, 40 frames, segment_frames 12 (the encoder makes 4 equal segments of 10), B = 6",
                "grid 9x7, 40 frames", 6, 6, 12, 0, 0);
    add_encoded("keep_order.dmc",
                "8 x 6 grid plus an unused vertex, shuffled input order, --keep-order (PERM), 2 segments, B = 4",
                "grid 8x6 + 1 unused, 20 frames, shuffled", 4, 6, 10, 0, 1);
    add_encoded("mean_only.dmc", "6 x 5 grid, 24 frames in 3 segments, B = 0 (mean trajectories only)",
                "grid 6x5, 24 frames", 0, 6, 8, 0, 0);
    add_encoded("single_frame.dmc", "7 x 5 grid, a single frame (B clamped to 3)", "grid 7x5, 1 frame", 48, 8, 0, 0, 0);
    add_encoded("components.dmc",
                "three connected components, 6 anchors, fps 24, start frame 10, sampling 0.5, B = 5",
                "components, 30 frames", 5, 6, 0, 6, 0);
    coding_mode = 1;
    add_encoded("coddyc.dmc",
                "mode 1 (Coddyc: parallelogram prediction), 9 x 7 grid plus an unused vertex, 3 segments, --keep-order, B = 6",
                "grid 9x7 + 1 unused, 30 frames", 6, 7, 12, 0, 1);
    add_encoded("repeated.dmc",
                "mode 1 (Coddyc), three equal 4 x 4 grids (CONN copies the second and third), 6 anchors, B = 4",
                "repeated, 20 frames", 4, 6, 0, 6, 0);
    coding_mode = 0;
    add_encoded("graded_steps.dmc", "10 x 8 grid squeezed towards x = 0, 16 frames, B = 5: per-vertex steps vary",
                "graded grid 10x8, 16 frames", 5, 6, 0, 0, 0);
    step_adapt = 0.0;
    basis_adapt = 0.0;
    add_encoded("uniform_step.dmc", "graded_steps.dmc's animation with one feature step and one basis step (SEGM flags 0)",
                "graded grid 10x8, 16 frames", 5, 6, 0, 0, 0);
    step_adapt = 1.0;
    basis_adapt = 1.0;
    geometry_columns = 0;
    add_encoded("tutte_weights.dmc",
                "graded_steps.dmc's animation with Tutte weights for every basis vector (no geometric stage: SEGM geometry columns 0)",
                "graded grid 10x8, 16 frames", 5, 6, 0, 0, 0);
    geometry_columns = 3;
    patch_vertices = 256;
    add_encoded("patches.dmc",
                "32 x 24 grid, 12 frames, B = 6, HEAD patch_vertices 256: the normal equations solved patch by patch "
                "(FORMAT.md \"Patches\")",
                "grid 32x24, 12 frames", 6, 6, 0, 0, 0);
    patch_vertices = DMC_PATCH_VERTICES_NONE;
    m = valid[0].bytes;
    ms = valid[0].size;
    {
        /* optional chunks and a later minor version: must decode as multi_segment */
        size_t n1, n2;
        uint8_t *t1 = insert_chunk(m, ms, chunk_offset(m, ms, "CONN", 0), "note", "an optional chunk", &n1);
        uint8_t *t2 = insert_chunk(t1, n1, chunk_offset(t1, n1, "SEGM", 1), "xtra", "skipped", &n2);
        vector *v;
        free(t1);
        t2[6] = 7; /* minor version 7 */
        v = add_valid("future_minor.dmc",
                      "multi_segment.dmc with minor version 2.7 and two optional (lower-case) chunks: decodes to the same output",
                      valid[0].source, t2, n2);
        v->k = valid[0].k;
        v->stats = valid[0].stats;
    }
    add_vertex_map("vertex_map.dmc",
                   "7 x 5 grid split at a UV seam (40 input vertices, 35 coded): vmap chunk with 10-bit texture coordinates",
                   "seam grid 7x5, 16 frames, welded", 7, 5, 16, 1, 0);
    add_vertex_map("vertex_map_ordered.dmc",
                   "6 x 4 grid split at a seam (28 input vertices, 24 coded): vmap chunk with the input order, no texture coordinates",
                   "seam grid 6x4, 12 frames, welded", 6, 4, 12, 0, 1);

    /* progressive segments: SEGM with the first basis vector, PART chunks
     * of at least 64 coded values with the others */
    part_values = 64;
    add_encoded("progressive.dmc",
                "9 x 7 grid, 40 frames in one segment, B = 8 in a SEGM and PART chunks (3 geometry columns: the "
                "geometric stage starts inside a PART)",
                "grid 9x7, 40 frames", 8, 6, 0, 0, 0);
    coding_mode = 1;
    add_encoded("progressive_coddyc.dmc",
                "mode 1 (Coddyc), 9 x 7 grid plus an unused vertex, 2 segments of B = 6, each in a SEGM and PART chunks",
                "grid 9x7 + 1 unused, 30 frames", 6, 7, 15, 0, 1);
    coding_mode = 0;
    part_values = DMC_PART_VALUES_NONE;

    /* ---- invalid files, all derived from multi_segment.dmc ---- */
    at = chunk_offset(m, ms, "SEGM", 1);
    add_invalid("truncated.dmc", "multi_segment.dmc cut in the middle of its second segment",
                copy_bytes(m, at + 40), at + 40, "DMC_ERROR_TRUNCATED", "ends early");
    add_invalid("truncated_header.dmc", "the first 30 bytes of multi_segment.dmc", copy_bytes(m, 30), 30,
                "DMC_ERROR_TRUNCATED", "ends early");
    add_invalid("empty.dmc", "no bytes at all", copy_bytes(m, 0), 0, "DMC_ERROR_TRUNCATED", "ends early");
    b = copy_bytes(m, ms);
    at = chunk_end(b, chunk_offset(b, ms, "SEGM", 0));
    b[at - 2] ^= 0x10;
    add_invalid("crc_flipped.dmc", "one bit of the first SEGM chunk's CRC flipped", b, ms,
                "DMC_ERROR_FORMAT", "CRC mismatch");
    b = copy_bytes(m, ms);
    b[1] = 'X';
    add_invalid("bad_signature.dmc", "signature \\x89XMC", b, ms, "DMC_ERROR_FORMAT", "signature");
    b = copy_bytes(m, ms);
    b[4] = 6;
    add_invalid("version_6.dmc", "major version 6", b, ms, "DMC_ERROR_UNSUPPORTED", "version 6.0");
    b = copy_bytes(m, ms);
    b[4] = 4;
    add_invalid("version_4.dmc", "major version 4 (before patches)", b, ms, "DMC_ERROR_UNSUPPORTED",
                "version 4.0");
    b = copy_bytes(m, ms);
    b[4] = 3;
    add_invalid("version_3.dmc", "major version 3 (before FAMC mode)", b, ms, "DMC_ERROR_UNSUPPORTED",
                "version 3.0");
    b = copy_bytes(m, ms);
    b[4] = 2;
    add_invalid("version_2.dmc", "major version 2 (8 unused vertices a CONN byte)", b, ms,
                "DMC_ERROR_UNSUPPORTED", "version 2.0");
    b = copy_bytes(m, ms);
    b[4] = 1;
    add_invalid("version_1.dmc", "major version 1 (before progressive segments)", b, ms, "DMC_ERROR_UNSUPPORTED",
                "version 1.0");
    {
        /* progressive.dmc's chunks out of order */
        vector *g = &valid[n_valid - 2];
        size_t p0, p1, e0;
        if (strcmp(g->name, "progressive.dmc"))
            die("the progressive vector moved");
        p0 = chunk_offset(g->bytes, g->size, "PART", 0);
        p1 = chunk_offset(g->bytes, g->size, "PART", 1);
        e0 = chunk_end(g->bytes, p0);
        if (p1 != e0)
            die("progressive.dmc has fewer than two PART chunks");
        /* the first PART left out: the second starts past the decoded vectors */
        b = (uint8_t *)malloc(g->size);
        memcpy(b, g->bytes, p0);
        memcpy(b + p0, g->bytes + e0, g->size - e0);
        add_invalid("part_gap.dmc", "progressive.dmc without its first PART chunk", b, g->size - (e0 - p0),
                    "DMC_ERROR_FORMAT", "are decoded");
        /* a PART after the segment's last basis vector */
        b = (uint8_t *)malloc(g->size + (e0 - p0));
        memcpy(b, g->bytes, g->size);
        memcpy(b + g->size, g->bytes + p0, e0 - p0);
        add_invalid("part_extra.dmc", "progressive.dmc with its first PART chunk again at the end", b,
                    g->size + (e0 - p0), "DMC_ERROR_FORMAT", "after the last segment");
        /* cut after the first PART: a preview, then the end */
        add_invalid("part_truncated.dmc", "progressive.dmc cut after its first PART chunk", copy_bytes(g->bytes, e0),
                    e0, "DMC_ERROR_TRUNCATED", "ends early");
        /* a SEGM that holds none of its basis vectors */
        b = copy_bytes(g->bytes, g->size);
        at = chunk_offset(b, g->size, "SEGM", 0);
        put_le32(b + at + 8 + 40, 0);
        fix_crc(b, at);
        add_invalid("segm_columns.dmc", "progressive.dmc's SEGM claiming 0 of its 8 basis vectors, CRC valid", b,
                    g->size, "DMC_ERROR_FORMAT", "basis vectors in the chunk");
        /* a PART whose count passes the segment's basis vectors */
        b = copy_bytes(g->bytes, g->size);
        put_le32(b + p0 + 8 + 4, 9);
        fix_crc(b, p0);
        add_invalid("part_count.dmc", "progressive.dmc's first PART claiming 9 basis vectors, CRC valid", b, g->size,
                    "DMC_ERROR_FORMAT", "are decoded");
    }

    /* FAMC mode: valid files (added after the vectors the blocks above
     * find by index) and the ways a FAMC chunk can be wrong */
    coding_mode = DMC_MODE_FAMC;
    {
        vector *g = add_encoded("famc.dmc",
                                "mode 2 (FAMC), 9 x 7 grid plus an unused vertex, 30 frames in 2 segments of 15, "
                                "--keep-order, residual exponent 6",
                                "grid 9x7 + 1 unused, 30 frames", 0, 6, 15, 0, 1);
        size_t f0, f1;
        add_encoded("famc_components.dmc",
                    "mode 2 (FAMC), three connected components moving apart, fps 24, one segment, residual "
                    "exponent 8", "components, 30 frames", 0, 8, 0, 0, 0);
        f0 = chunk_offset(g->bytes, g->size, "FAMC", 0);
        f1 = chunk_offset(g->bytes, g->size, "FAMC", 1);
        b = copy_bytes(g->bytes, g->size);
        memcpy(b + f0, "SEGM", 4);
        fix_crc(b, f0);
        add_invalid("famc_segm.dmc", "famc.dmc with its first FAMC chunk tagged SEGM, CRC valid", b, g->size,
                    "DMC_ERROR_FORMAT", "unexpected chunk");
        b = copy_bytes(g->bytes, g->size);
        put_le32(b + f1 + 8, le32(b + f1 + 8) + 1);
        fix_crc(b, f1);
        add_invalid("famc_gap.dmc", "famc.dmc's second FAMC chunk starting a frame late, CRC valid", b, g->size,
                    "DMC_ERROR_FORMAT", "do not continue");
        b = copy_bytes(g->bytes, g->size);
        b[f0 + 8 + 4 + 46] = 1; /* the stream header's reserved bytes */
        fix_crc(b, f0);
        add_invalid("famc_reserved.dmc", "famc.dmc with a reserved byte of its first FAMC stream header set, CRC valid",
                    b, g->size, "DMC_ERROR_FORMAT", "reserved header bits");
        b = copy_bytes(g->bytes, g->size);
        put_le32(b + f0 + 8 + 4 + 4, le32(b + f0 + 8 + 4 + 4) - 1); /* V */
        fix_crc(b, f0);
        add_invalid("famc_vertices.dmc", "famc.dmc's first FAMC stream claiming one vertex fewer than HEAD, CRC valid",
                    b, g->size, "DMC_ERROR_FORMAT", "vertex_count");
        b = copy_bytes(g->bytes, g->size);
        at = chunk_offset(b, g->size, "HEAD", 0);
        put_le32(b + at + 8 + 20, 2);
        fix_crc(b, at);
        add_invalid("famc_anchors.dmc", "famc.dmc with HEAD anchor_count 2 (mode 2 has none), CRC valid", b, g->size,
                    "DMC_ERROR_FORMAT", "has no anchors");
    }
    coding_mode = 0;
    b = copy_bytes(m, ms);
    at = chunk_offset(b, ms, "HEAD", 0);
    b[at + 8 + 24] |= 0x02;
    fix_crc(b, at);
    add_invalid("reserved_flag.dmc", "HEAD flags bit 1 (reserved) set, CRC valid", b, ms,
                "DMC_ERROR_FORMAT", "reserved flag");
    b = copy_bytes(m, ms);
    b[at + 8 + 28] = 3;
    fix_crc(b, at);
    add_invalid("coding_mode.dmc", "HEAD mode 3 (reserved), CRC valid", b, ms, "DMC_ERROR_UNSUPPORTED", "coding mode 3");
    b = copy_bytes(m, ms);
    at = chunk_offset(b, ms, "SEGM", 0);
    b[at + 8 + 12] |= 4;
    fix_crc(b, at);
    add_invalid("segment_reserved.dmc", "first SEGM flags bit 2 (reserved) set, CRC valid", b, ms,
                "DMC_ERROR_FORMAT", "unknown flags");
    b = copy_bytes(m, ms);
    at = chunk_offset(b, ms, "SEGM", 1);
    b[at + 8] += 1;
    fix_crc(b, at);
    add_invalid("segment_gap.dmc", "second SEGM starts one frame late, CRC valid", b, ms,
                "DMC_ERROR_FORMAT", "do not continue");
    {
        /* finite steps whose values leave float's range: the decoder must
         * refuse them rather than output Inf or NaN (FORMAT.md, "Limits") */
        static const struct {
            const char *file, *what, *phrase;
            size_t field[2]; /* offsets in the SEGM payload of the steps set (0: none) */
            double step[2];
        } range[3] = {
            {"mean_range.dmc", "first SEGM mean_step 1e200, CRC valid", "the mean leaves float's range", {16, 0},
             {1e200, 0}},
            {"feature_range.dmc", "first SEGM feature_step 1e200, CRC valid", "features leave float's range",
             {32, 0}, {1e200, 0}},
            {"position_range.dmc",
             "first SEGM basis_step 1e12 and feature_step 1e28: finite floats whose products pass FLT_MAX, CRC valid",
             "positions would leave float's range", {24, 32}, {1e12, 1e28}},
        };
        int r, f;
        for (r = 0; r < 3; r++) {
            b = copy_bytes(m, ms);
            at = chunk_offset(b, ms, "SEGM", 0);
            for (f = 0; f < 2 && range[r].field[f]; f++) {
                uint64_t bits;
                int k;
                memcpy(&bits, &range[r].step[f], sizeof bits);
                for (k = 0; k < 8; k++)
                    b[at + 8 + range[r].field[f] + k] = (uint8_t)(bits >> (8 * k));
            }
            fix_crc(b, at);
            add_invalid(range[r].file, range[r].what, b, ms, "DMC_ERROR_FORMAT", range[r].phrase);
        }
    }
    b = malloc(ms + 3);
    memcpy(b, m, ms);
    memset(b + ms, 0, 3);
    add_invalid("trailing_bytes.dmc", "three zero bytes after the last SEGM chunk", b, ms + 3,
                "DMC_ERROR_FORMAT", "after the last segment");
    b = insert_chunk(m, ms, chunk_offset(m, ms, "CONN", 0), "XTRA", "not optional", &n);
    add_invalid("unknown_chunk.dmc", "an upper-case (mandatory) unknown chunk XTRA before CONN", b, n,
                "DMC_ERROR_FORMAT", "unexpected chunk");
    {
        /* graded_steps.dmc codes 3 of its 5 basis vectors' coordinates with
         * Tutte weights; claim 5 (all), and a blend without the stage */
        vector *c = &valid[7], *t = &valid[9];
        if (strcmp(c->name, "graded_steps.dmc") || strcmp(t->name, "tutte_weights.dmc"))
            die("the geometry vectors moved");
        b = copy_bytes(c->bytes, c->size);
        at = chunk_offset(b, c->size, "SEGM", 0);
        b[at + 8 + 13] = 5;
        fix_crc(b, at);
        add_invalid("geometry_columns.dmc", "graded_steps.dmc with SEGM geometry columns 5 = B, CRC valid", b, c->size,
                    "DMC_ERROR_FORMAT", "geometry columns");
        b = copy_bytes(t->bytes, t->size);
        at = chunk_offset(b, t->size, "SEGM", 0);
        b[at + 8 + 14] = 2;
        fix_crc(b, at);
        add_invalid("geometry_blend.dmc", "tutte_weights.dmc with a SEGM blend but no geometry columns, CRC valid", b,
                    t->size, "DMC_ERROR_FORMAT", "without geometry columns");
        b = copy_bytes(t->bytes, t->size);
        at = chunk_offset(b, t->size, "SEGM", 0);
        b[at + 8 + 14] = 4 << 4; /* flags bits 20-22: prior 4 */
        fix_crc(b, at);
        add_invalid("geometry_prior.dmc", "tutte_weights.dmc with a SEGM weights' prior but no geometry columns, CRC valid",
                    b, t->size, "DMC_ERROR_FORMAT", "without geometry columns");
    }
    {
        /* components.dmc claims 6 anchors; 2 is fewer than its 3 components */
        vector *c = &valid[4];
        b = copy_bytes(c->bytes, c->size);
        at = chunk_offset(b, c->size, "HEAD", 0);
        put_le32(b + at + 8 + 20, 2);
        fix_crc(b, at);
        add_invalid("too_few_anchors.dmc", "components.dmc with HEAD anchor_count 2 < its 3 components, CRC valid",
                    b, c->size, "DMC_ERROR_FORMAT", "components");
        /* more anchors than its ANCH chunk lists: the gaps read past the
         * stream run beyond V or off its end */
        b = copy_bytes(c->bytes, c->size);
        put_le32(b + at + 8 + 20, 39);
        fix_crc(b, at);
        add_invalid("anchor_list.dmc", "components.dmc with HEAD anchor_count 39 (= V) for its ANCH chunk of 3, CRC valid",
                    b, c->size, "DMC_ERROR_FORMAT", "ANCH: ");
        /* HEAD's reserved word */
        b = copy_bytes(c->bytes, c->size);
        b[at + 8 + 36] = 1;
        fix_crc(b, at);
        add_invalid("head_reserved.dmc", "components.dmc with HEAD byte 36 (reserved) set, CRC valid", b, c->size,
                    "DMC_ERROR_FORMAT", "reserved field");
        /* a patch size below the smallest (and one in mode 1: coddyc) */
        b = copy_bytes(c->bytes, c->size);
        b[at + 8 + 32] = 1;
        fix_crc(b, at);
        add_invalid("head_patches.dmc", "components.dmc with HEAD patch_vertices 1 (below 256), CRC valid", b, c->size,
                    "DMC_ERROR_FORMAT", "patch size");
        /* mode 0 without its anchors */
        {
            size_t anch = chunk_offset(c->bytes, c->size, "ANCH", 0), end = chunk_end(c->bytes, anch);
            b = copy_bytes(c->bytes, c->size);
            memmove(b + anch, b + end, c->size - end);
            add_invalid("no_anchors.dmc", "components.dmc without its ANCH chunk", b, c->size - (end - anch),
                        "DMC_ERROR_FORMAT", "unexpected chunk 'SEGM'");
        }
    }

    {
        /* vertex_map.dmc with a vmap output count below its 35 vertices, and a reserved flag */
        vector *c = valid_named("vertex_map.dmc");
        b = copy_bytes(c->bytes, c->size);
        at = chunk_offset(b, c->size, "vmap", 0);
        put_le32(b + at + 8, 20);
        fix_crc(b, at);
        add_invalid("vmap_count.dmc", "vertex_map.dmc with vmap output_count 20 < its 35 vertices, CRC valid", b, c->size,
                    "DMC_ERROR_FORMAT", "vmap: 20 output vertices");
        b = copy_bytes(c->bytes, c->size);
        b[at + 8 + 4] |= 4;
        fix_crc(b, at);
        add_invalid("vmap_reserved.dmc", "vertex_map.dmc with vmap flags bit 2 (reserved) set, CRC valid", b, c->size,
                    "DMC_ERROR_FORMAT", "vmap: reserved");
    }

    {
        /* FORMAT.md "Limits", rule 1: claims the CONN chunk cannot pay for */
        size_t head = chunk_offset(m, ms, "HEAD", 0), conn = chunk_offset(m, ms, "CONN", 0);
        uint32_t n = le32(m + conn + 4);
        b = copy_bytes(m, ms);
        put_le32(b + head + 8 + 4, 64 * (n + 16) + 1);
        fix_crc(b, head);
        add_invalid("conn_triangles.dmc", "multi_segment.dmc with HEAD triangle_count one more than its CONN chunk "
                    "pays for, 64 (n + 16) + 1, CRC valid", b, ms, "DMC_ERROR_FORMAT", "triangles need at least");
        b = copy_bytes(m, ms);
        put_le32(b + head + 8, le32(m + head + 8) + (n + 16) + 1);
        fix_crc(b, head);
        add_invalid("conn_unused.dmc", "multi_segment.dmc with HEAD vertex_count raised by one more unused vertex "
                    "than its CONN chunk pays for, n + 16 + 1, CRC valid", b, ms, "DMC_ERROR_FORMAT",
                    "vertices that no triangle uses need at least");
    }
    {
        /* rule 5: one-frame segments of a 12,000-vertex grid, each with a
         * geometry column (a refactorisation apiece), without the zero
         * bytes the encoder pads them with to pay for it */
        dmc_animation *g = vec_grid_animation(120, 100, 3, 0);
        dmc_encoder_params p;
        dmc_error err = {0};
        uint8_t *full = NULL;
        size_t n, off = 8, w = 8;
        dmc_encoder_params_default(&p);
        p.basis_count = 2;
        p.segment_frames = 1;
        p.geometry_columns = 1;
        p.k = -8;
        p.anchor_trials = 1;
        check(dmc_encode(g, &p, NULL, &full, &n, NULL, &err), &err, "encode");
        b = malloc(n);
        memcpy(b, full, 8);
        while (off + 12 <= n) {
            uint32_t len = le32(full + off + 4), keep = len;
            if (!memcmp(full + off, "SEGM", 4) || !memcmp(full + off, "PART", 4))
                while (keep > (!memcmp(full + off, "SEGM", 4) ? 44u : 8u) && full[off + 8 + keep - 1] == 0)
                    keep--;
            memcpy(b + w, full + off, 8 + (size_t)keep);
            put_le32(b + w + 4, keep);
            fix_crc(b, w);
            w += 12 + (size_t)keep;
            off += 12 + (size_t)len;
        }
        add_invalid("factor_unpaid.dmc", "3 one-frame segments of a 120 x 100 grid with a geometry column each, "
                    "their padding stripped: too few bytes for the factorisations they ask for, CRCs valid",
                    b, w, "DMC_ERROR_FORMAT", "coded bytes, the segment has");
        dmc_buffer_free(NULL, full);
        dmc_animation_destroy(g);
    }

    /* ---- decode, check, write ---- */
    snprintf(path, sizeof path, "%s/manifest.json", dir);
    f = fopen(path, "w");
    if (!f)
        die("cannot write %s", path);
    fprintf(f, "{\n  \"format\": \"dmc-test-vectors-1\",\n  \"hash\": \"sha256\",\n");
    fprintf(f, "  \"generator\": \"tests/vectors/make_vectors.c (make vectors); hashes: tests/vectors/README.md\",\n");
    fprintf(f, "  \"valid\": [\n");
    for (i = 0; i < n_valid; i++) {
        vector *v = &valid[i];
        vec_result r, r2;
        uint32_t s;
        if (vec_decode(v->bytes, v->size, 0, &r) != 0 || vec_decode(v->bytes, v->size, 7, &r2) != 0)
            die("%s: out of memory", v->name);
        if (r.status != DMC_OK)
            die("%s does not decode: %s (%s)", v->name, r.message, dmc_status_string(r.status));
        same_result(&r, &r2, v->name);
        {
            char msg[256];
            dmc_animation *src = source_animation(v->source);
            if (vec_max_error(v->bytes, v->size, src, &v->max_error, msg, sizeof msg) != 0)
                die("%s against '%s': %s", v->name, v->source, msg);
            v->bound = round_up(error_bound(v, src, &r));
            if (!(v->max_error <= v->bound))
                die("%s: max error %.6g is above its bound %.4g: the encoder (or decoder) moved positions away from "
                    "the source", v->name, v->max_error, v->bound);
            dmc_animation_destroy(src);
        }
        write_file(dir, v->name, v->bytes, v->size);
        fprintf(f, "    {\n      \"file\": ");
        json_string(f, v->name);
        fprintf(f, ",\n      \"description\": ");
        json_string(f, v->description);
        fprintf(f, ",\n      \"size\": %zu,\n", v->size);
        fprintf(f, "      \"vertex_count\": %u,\n      \"triangle_count\": %u,\n      \"frame_count\": %u,\n"
                   "      \"segment_count\": %u,\n      \"anchor_count\": %u,\n",
                r.info.vertex_count, r.info.triangle_count, r.info.frame_count, r.info.segment_count,
                r.info.anchor_count);
        fprintf(f, "      \"fps\": %.17g,\n      \"start_frame\": %.17g,\n      \"sampling\": %.17g,\n",
                r.info.fps, r.info.start_frame, r.info.sampling);
        fprintf(f, "      \"has_original_order\": %s,\n", r.info.has_original_order ? "true" : "false");
        fprintf(f, "      \"positions_sha256\": \"%s\",\n", r.positions);
        fprintf(f, "      \"positions_original_order_sha256\": \"%s\",\n", r.positions_original);
        fprintf(f, "      \"triangles_sha256\": \"%s\",\n", r.triangles);
        if (r.original_index[0])
            fprintf(f, "      \"original_index_sha256\": \"%s\",\n", r.original_index);
        else
            fprintf(f, "      \"original_index_sha256\": null,\n");
        if (r.vertex_map[0])
            fprintf(f, "      \"vertex_map_sha256\": \"%s\",\n", r.vertex_map);
        else
            fprintf(f, "      \"vertex_map_sha256\": null,\n");
        fprintf(f, "      \"source\": ");
        json_string(f, v->source);
        fprintf(f, ",\n      \"max_error\": %.17g,\n      \"max_error_bound\": %.4g,\n", v->max_error, v->bound);
        fprintf(f, "      \"segments\": [\n");
        for (s = 0; s < r.info.segment_count; s++)
            fprintf(f, "        {\"first_frame\": %u, \"frame_count\": %u, \"basis_count\": %u, \"sha256\": \"%s\"}%s\n",
                    r.segments[s].first_frame, r.segments[s].frame_count, r.segments[s].basis_count,
                    r.segments[s].sha256, s + 1 < r.info.segment_count ? "," : "");
        fprintf(f, "      ]\n    }%s\n", i + 1 < n_valid ? "," : "");
        printf("  %-22s %6zu bytes  V %3u  T %3u  F %3u  S %u  error %.5g <= %.4g\n", v->name, v->size,
               r.info.vertex_count, r.info.triangle_count, r.info.frame_count, r.info.segment_count, v->max_error,
               v->bound);
        vec_result_free(&r);
        vec_result_free(&r2);
    }
    fprintf(f, "  ],\n  \"invalid\": [\n");
    for (i = 0; i < n_invalid; i++) {
        vector *v = &invalid[i];
        vec_result r, r2;
        if (vec_decode(v->bytes, v->size, 0, &r) != 0 || vec_decode(v->bytes, v->size, 7, &r2) != 0)
            die("%s: out of memory", v->name);
        if (r.status == DMC_OK || strcmp(dmc_status_string(r.status), v->status) != 0)
            die("%s: status %s, expected %s (%s)", v->name, dmc_status_string(r.status), v->status, r.message);
        if (!strstr(r.message, v->phrase))
            die("%s: message '%s' lacks '%s'", v->name, r.message, v->phrase);
        if (r2.status != r.status || r2.header_seen != r.header_seen || r2.segments_decoded != r.segments_decoded)
            die("%s: decoding in small pieces fails differently", v->name);
        write_file(dir, v->name, v->bytes, v->size);
        fprintf(f, "    {\n      \"file\": ");
        json_string(f, v->name);
        fprintf(f, ",\n      \"description\": ");
        json_string(f, v->description);
        fprintf(f, ",\n      \"size\": %zu,\n      \"status\": \"%s\",\n      \"message_contains\": ", v->size, v->status);
        json_string(f, v->phrase);
        fprintf(f, ",\n      \"message\": ");
        json_string(f, r.message);
        fprintf(f, ",\n      \"header_before_error\": %s,\n      \"segments_before_error\": %u\n    }%s\n",
                r.header_seen ? "true" : "false", r.segments_decoded, i + 1 < n_invalid ? "," : "");
        printf("  %-22s %6zu bytes  %s: %s\n", v->name, v->size, v->status, r.message);
        vec_result_free(&r);
        vec_result_free(&r2);
    }
    fprintf(f, "  ]\n}\n");
    if (fclose(f) != 0)
        die("cannot write %s", path);
    write_readme(dir);
    for (i = 0; i < n_valid; i++)
        free(valid[i].bytes);
    for (i = 0; i < n_invalid; i++)
        free(invalid[i].bytes);
    printf("wrote %d valid and %d invalid vectors and %s\n", n_valid, n_invalid, path);
    return 0;
}
