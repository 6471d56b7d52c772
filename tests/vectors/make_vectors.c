/*
 * make_vectors.c - writes the test vectors in tests/vectors/ (`make vectors`).
 *
 *   make_vectors [DIR]      (default tests/vectors)
 *
 * Encodes small synthetic animations with dmc_encode at fixed parameters,
 * derives invalid files from them by editing bytes (recomputing the CRC
 * where the edit is meant to reach a check behind it), decodes everything
 * with the native decoder and writes the .dmc files and DIR/manifest.json with
 * the hashes of the decoded output (tests/vectors/vectors.h says what is
 * hashed). Every invalid file must fail with the status the format
 * specification prescribes and a message containing a given phrase; the
 * program exits non-zero if one does not.
 *
 * The .dmc files are the inputs and are committed; if the encoder changes,
 * they stay valid. Regenerate only when the decoder's output changes on
 * purpose (then the change is a format change: see docs/FORMAT.md).
 */
#include "dmc.h"
#include "vectors.h"

#include <math.h>
#include <stdarg.h>

#define MAX_VECTORS 32

typedef struct vector {
    const char *name, *description;
    uint8_t *bytes;
    size_t size;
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

/* ---- animations ------------------------------------------------------------------ */

/* A waving nx x ny grid (vertex j nx + i), placed at (x0, y0), with `extra`
 * vertices that no triangle uses. Deterministic: positions are rounded to a
 * 1/1024 grid so libm differences cannot change the encoder's input. */
static void add_grid(float *p, uint32_t V, uint32_t F, uint32_t base, uint32_t nx, uint32_t ny,
                     float x0, float y0, double phase, uint32_t *tris, uint32_t *t)
{
    uint32_t i, j, f;
    for (f = 0; f < F; f++)
        for (j = 0; j < ny; j++)
            for (i = 0; i < nx; i++) {
                float *q = p + ((size_t)f * V + base + j * nx + i) * 3;
                double z = 0.25 * sin(0.7 * i + 0.21 * f + phase) * cos(0.45 * j - 0.13 * f);
                q[0] = x0 + 0.125f * (float)i + (float)(floor(0.02 * f * 1024) / 1024);
                q[1] = y0 + 0.125f * (float)j;
                q[2] = (float)(floor(z * 1024 + 0.5) / 1024);
            }
    for (j = 0; j + 1 < ny; j++)
        for (i = 0; i + 1 < nx; i++) {
            uint32_t v = base + j * nx + i;
            uint32_t q[6] = {v, v + 1, v + nx + 1, v, v + nx + 1, v + nx};
            memcpy(tris + 3 * *t, q, sizeof q);
            *t += 2;
        }
}

static dmc_animation *grid_animation(uint32_t nx, uint32_t ny, uint32_t F, uint32_t extra)
{
    uint32_t V = nx * ny + extra, T = 0, k, f;
    uint32_t *tris = malloc((size_t)(nx - 1) * (ny - 1) * 6 * sizeof *tris);
    dmc_animation *a = NULL;
    dmc_error err = {0};
    float *p;
    check(dmc_animation_create(V, F, NULL, &a, &err), &err, "animation");
    p = dmc_animation_positions(a);
    add_grid(p, V, F, 0, nx, ny, 0, 0, 0.0, tris, &T);
    for (k = 0; k < extra; k++)
        for (f = 0; f < F; f++) {
            float *q = p + ((size_t)f * V + nx * ny + k) * 3;
            q[0] = 2.0f + (float)k;
            q[1] = 0.0625f * (float)f;
            q[2] = -1.0f;
        }
    check(dmc_animation_set_triangles(a, tris, T, &err), &err, "triangles");
    free(tris);
    return a;
}

/* Renumbers the vertices of `a` by a fixed pseudo-random permutation, so
 * that the input order differs from the coder's. */
static void shuffle_vertices(dmc_animation *a)
{
    uint32_t V = dmc_animation_vertex_count(a), F = dmc_animation_frame_count(a);
    uint32_t T = dmc_animation_triangle_count(a), i, f;
    uint32_t *perm = malloc(V * sizeof *perm), *tris = malloc((size_t)T * 3 * sizeof *tris);
    float *p = dmc_animation_positions(a), *old = malloc((size_t)V * F * 3 * sizeof *old);
    uint64_t s = 0x2545F4914F6CDD1Dull;
    dmc_error err = {0};
    for (i = 0; i < V; i++)
        perm[i] = i;
    for (i = V - 1; i > 0; i--) {
        uint32_t j, t;
        s = s * 6364136223846793005ull + 1442695040888963407ull;
        j = (uint32_t)((s >> 33) % (i + 1));
        t = perm[i]; perm[i] = perm[j]; perm[j] = t;
    }
    memcpy(old, p, (size_t)V * F * 3 * sizeof *old);
    for (f = 0; f < F; f++)
        for (i = 0; i < V; i++)
            memcpy(p + ((size_t)f * V + perm[i]) * 3, old + ((size_t)f * V + i) * 3, 3 * sizeof *p);
    for (i = 0; i < T * 3; i++)
        tris[i] = perm[dmc_animation_triangles(a)[i]];
    check(dmc_animation_set_triangles(a, tris, T, &err), &err, "shuffled triangles");
    free(perm);
    free(tris);
    free(old);
}

/* Two grids and a lone triangle: three connected components. */
static dmc_animation *components_animation(uint32_t F)
{
    uint32_t V = 5 * 4 + 4 * 4 + 3, T = 0, f, k;
    uint32_t tris[3 * (4 * 3 * 2 + 3 * 3 * 2 + 1)];
    dmc_animation *a = NULL;
    dmc_error err = {0};
    dmc_timing timing = {24.0, 10.0, 0.5};
    float *p;
    check(dmc_animation_create(V, F, NULL, &a, &err), &err, "animation");
    p = dmc_animation_positions(a);
    add_grid(p, V, F, 0, 5, 4, 0, 0, 0.0, tris, &T);
    add_grid(p, V, F, 20, 4, 4, 1.0f, 0.5f, 1.3, tris, &T);
    for (f = 0; f < F; f++)
        for (k = 0; k < 3; k++) {
            float *q = p + ((size_t)f * V + 36 + k) * 3;
            q[0] = -1.0f + 0.25f * (float)(k == 1) + 0.0078125f * (float)f;
            q[1] = 0.25f * (float)(k == 2);
            q[2] = 0.03125f * (float)(f % 5);
        }
    tris[3 * T] = 36; tris[3 * T + 1] = 37; tris[3 * T + 2] = 38;
    T++;
    check(dmc_animation_set_triangles(a, tris, T, &err), &err, "triangles");
    check(dmc_animation_set_timing(a, timing, &err), &err, "timing");
    return a;
}

/* Three equal 4 x 4 grids in different places and motions: CONN codes the
 * second and third as copies of the first. */
static dmc_animation *repeated_animation(uint32_t F)
{
    uint32_t V = 3 * 16, T = 0, k;
    uint32_t tris[3 * 3 * 3 * 3 * 2];
    dmc_animation *a = NULL;
    dmc_error err = {0};
    check(dmc_animation_create(V, F, NULL, &a, &err), &err, "animation");
    for (k = 0; k < 3; k++)
        add_grid(dmc_animation_positions(a), V, F, 16 * k, 4, 4, 1.5f * (float)k, 0.25f * (float)k, 0.7 * k, tris, &T);
    check(dmc_animation_set_triangles(a, tris, T, &err), &err, "triangles");
    return a;
}

static int coding_mode = 0; /* DMC_MODE_LAPLACIAN unless a vector says otherwise */
static double step_adapt = 1.0; /* the encoder's defaults unless a vector says otherwise */
static uint32_t geometry_columns = 3;
static double basis_adapt = 1.0; /* the default */

/* Squeezes a grid towards x = 0 (x -> x |x| / max): edge lengths then vary
 * across the mesh and so do the per-vertex steps. */
static dmc_animation *graded(dmc_animation *a)
{
    float *p = dmc_animation_positions(a);
    size_t i, n = (size_t)dmc_animation_vertex_count(a) * dmc_animation_frame_count(a);
    float mx = 0;
    for (i = 0; i < n; i++)
        if (p[3 * i] > mx || -p[3 * i] > mx)
            mx = p[3 * i] > 0 ? p[3 * i] : -p[3 * i];
    for (i = 0; i < n && mx > 0; i++)
        p[3 * i] = p[3 * i] * (p[3 * i] > 0 ? p[3 * i] : -p[3 * i]) / mx;
    return a;
}

static uint8_t *encode(dmc_animation *a, uint32_t B, double qr, uint32_t segment_frames,
                       uint32_t anchors, int keep_order, size_t *size)
{
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *out = NULL, *copy;
    dmc_encoder_params_default(&p);
    p.basis_count = B;
    p.qr = qr;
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
    check(dmc_encode(a, &p, NULL, &out, size, NULL, &err), &err, "encode");
    copy = copy_bytes(out, *size);
    dmc_buffer_free(NULL, out);
    dmc_animation_destroy(a);
    return copy;
}

/* A grid split along its middle column as glTF splits at a UV seam: the
 * triangles right of column nx / 2 use copies of that column's vertices
 * (u shifted by 1), each with its own texture coordinates. Welded, encoded
 * and given a vmap chunk (with UVs or with the input order). */
static uint8_t *vertex_map_file(uint32_t nx, uint32_t ny, uint32_t F, int with_uv, int keep_order, size_t *size)
{
    uint32_t G = nx * ny + ny, T, i, j, f, c = nx / 2;
    dmc_animation *grid = grid_animation(nx, ny, F, 0), *split = NULL, *welded = NULL;
    dmc_error err = {0};
    uint32_t *tris, *map = malloc(G * sizeof *map);
    float *uv = malloc((size_t)G * 2 * sizeof *uv);
    uint8_t *plain, *out = NULL, *copy;
    size_t plain_size;
    check(dmc_animation_create(G, F, NULL, &split, &err), &err, "split animation");
    T = dmc_animation_triangle_count(grid);
    tris = malloc((size_t)T * 3 * sizeof *tris);
    for (f = 0; f < F; f++) {
        const float *src = dmc_animation_positions_const(grid) + (size_t)f * nx * ny * 3;
        float *dst = dmc_animation_positions(split) + (size_t)f * G * 3;
        memcpy(dst, src, (size_t)nx * ny * 3 * sizeof *dst);
        for (j = 0; j < ny; j++) /* the copies of the seam column */
            memcpy(dst + (size_t)(nx * ny + j) * 3, src + (size_t)(j * nx + c) * 3, 3 * sizeof *dst);
    }
    for (j = 0; j < ny; j++)
        for (i = 0; i < nx; i++) {
            uv[2 * (j * nx + i)] = (float)i / (float)(nx - 1);
            uv[2 * (j * nx + i) + 1] = (float)j / (float)(ny - 1);
        }
    for (j = 0; j < ny; j++) {
        uv[2 * (nx * ny + j)] = 1.0f + (float)c / (float)(nx - 1);
        uv[2 * (nx * ny + j) + 1] = (float)j / (float)(ny - 1);
    }
    for (i = 0; i < T * 3; i++) {
        uint32_t v = dmc_animation_triangles(grid)[i], t = i / 3, k;
        int right = 1;
        /* a triangle is right of the seam when none of its corners is left of it */
        for (k = 0; k < 3; k++)
            right = right && dmc_animation_triangles(grid)[3 * t + k] % nx >= c;
        tris[i] = right && v % nx == c ? nx * ny + v / nx : v;
    }
    check(dmc_animation_set_triangles(split, tris, T, &err), &err, "split triangles");
    check(dmc_weld(split, NULL, &welded, map, &err), &err, "weld");
    if (dmc_animation_vertex_count(welded) != nx * ny)
        die("vertex_map: welding gave %u vertices, not %u", dmc_animation_vertex_count(welded), nx * ny);
    plain = encode(welded, 4, 6, 0, 0, 0, &plain_size); /* destroys welded */
    check(dmc_weld(split, NULL, &welded, map, &err), &err, "weld");
    check(dmc_add_vertex_map(plain, plain_size, welded, map, G, tris, with_uv ? uv : NULL, 10, keep_order, NULL, &out,
                             size, &err),
          &err, "vertex map");
    copy = copy_bytes(out, *size);
    dmc_buffer_free(NULL, out);
    free(plain);
    free(tris);
    free(map);
    free(uv);
    dmc_animation_destroy(grid);
    dmc_animation_destroy(split);
    dmc_animation_destroy(welded);
    return copy;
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

/* ---- collection and output ----------------------------------------------------------- */

static void add_valid(const char *name, const char *description, uint8_t *bytes, size_t size)
{
    vector *v = &valid[n_valid++];
    v->name = name;
    v->description = description;
    v->bytes = bytes;
    v->size = size;
}

static void add_invalid(const char *name, const char *description, uint8_t *bytes, size_t size,
                        const char *status, const char *phrase)
{
    vector *v = &invalid[n_invalid++];
    v->name = name;
    v->description = description;
    v->bytes = bytes;
    v->size = size;
    v->status = status;
    v->phrase = phrase;
}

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

    /* ---- valid files ---- */
    m = encode(grid_animation(9, 7, 40, 0), 6, 6, 12, 0, 0, &ms);
    add_valid("multi_segment.dmc", "9 x 7 grid, 40 frames, segment_frames 12 (the encoder makes 4 equal segments of 10), B = 6", m, ms);
    {
        dmc_animation *a = grid_animation(8, 6, 20, 1);
        shuffle_vertices(a);
        b = encode(a, 4, 6, 10, 0, 1, &n);
        add_valid("keep_order.dmc", "8 x 6 grid plus an unused vertex, shuffled input order, --keep-order (PERM), 2 segments, B = 4", b, n);
    }
    b = encode(grid_animation(6, 5, 24, 0), 0, 6, 8, 0, 0, &n);
    add_valid("mean_only.dmc", "6 x 5 grid, 24 frames in 3 segments, B = 0 (mean trajectories only)", b, n);
    b = encode(grid_animation(7, 5, 1, 0), 48, 8, 0, 0, 0, &n);
    add_valid("single_frame.dmc", "7 x 5 grid, a single frame (B clamped to 3)", b, n);
    b = encode(components_animation(30), 5, 6, 0, 6, 0, &n);
    add_valid("components.dmc", "three connected components, 6 anchors, fps 24, start frame 10, sampling 0.5, B = 5", b, n);
    coding_mode = 1;
    b = encode(grid_animation(9, 7, 30, 1), 6, 7, 12, 0, 1, &n);
    add_valid("coddyc.dmc", "mode 1 (Coddyc: parallelogram prediction), 9 x 7 grid plus an unused vertex, 3 segments, --keep-order, B = 6", b, n);
    b = encode(repeated_animation(20), 4, 6, 0, 6, 0, &n);
    add_valid("repeated.dmc", "mode 1 (Coddyc), three equal 4 x 4 grids (CONN copies the second and third), 6 anchors, B = 4", b, n);
    coding_mode = 0;
    b = encode(graded(grid_animation(10, 8, 16, 0)), 5, 6, 0, 0, 0, &n);
    add_valid("graded_steps.dmc", "10 x 8 grid squeezed towards x = 0, 16 frames, B = 5: per-vertex steps vary", b, n);
    step_adapt = 0.0;
    basis_adapt = 0.0;
    b = encode(graded(grid_animation(10, 8, 16, 0)), 5, 6, 0, 0, 0, &n);
    add_valid("uniform_step.dmc", "graded_steps.dmc's animation with one feature step and one basis step (SEGM flags 0)", b, n);
    step_adapt = 1.0;
    basis_adapt = 1.0;
    geometry_columns = 0;
    b = encode(graded(grid_animation(10, 8, 16, 0)), 5, 6, 0, 0, 0, &n);
    add_valid("tutte_weights.dmc", "graded_steps.dmc's animation with Tutte weights for every basis vector (no geometric stage: SEGM geometry columns 0)", b, n);
    geometry_columns = 3;
    {
        /* optional chunks and a later minor version: must decode as multi_segment */
        size_t n1, n2;
        uint8_t *t1 = insert_chunk(m, ms, chunk_offset(m, ms, "CONN", 0), "note", "an optional chunk", &n1);
        uint8_t *t2 = insert_chunk(t1, n1, chunk_offset(t1, n1, "SEGM", 1), "xtra", "skipped", &n2);
        free(t1);
        t2[6] = 7; /* minor version 7 */
        add_valid("future_minor.dmc", "multi_segment.dmc with minor version 1.7 and two optional (lower-case) chunks: decodes to the same output", t2, n2);
    }

    b = vertex_map_file(7, 5, 16, 1, 0, &n);
    add_valid("vertex_map.dmc", "7 x 5 grid split at a UV seam (40 input vertices, 35 coded): vmap chunk with 10-bit texture coordinates", b, n);
    b = vertex_map_file(6, 4, 12, 0, 1, &n);
    add_valid("vertex_map_ordered.dmc", "6 x 4 grid split at a seam (28 input vertices, 24 coded): vmap chunk with the input order, no texture coordinates", b, n);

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
    b[4] = 2;
    add_invalid("version_2.dmc", "major version 2", b, ms, "DMC_ERROR_UNSUPPORTED", "version 2.0");
    b = copy_bytes(m, ms);
    at = chunk_offset(b, ms, "HEAD", 0);
    b[at + 8 + 24] |= 0x02;
    fix_crc(b, at);
    add_invalid("reserved_flag.dmc", "HEAD flags bit 1 (reserved) set, CRC valid", b, ms,
                "DMC_ERROR_FORMAT", "reserved flag");
    b = copy_bytes(m, ms);
    b[at + 8 + 28] = 2;
    fix_crc(b, at);
    add_invalid("coding_mode.dmc", "HEAD mode 2 (reserved), CRC valid", b, ms, "DMC_ERROR_UNSUPPORTED", "coding mode 2");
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
        /* the anchor seed's old place is reserved */
        b = copy_bytes(c->bytes, c->size);
        b[at + 8 + 32] = 1;
        fix_crc(b, at);
        add_invalid("head_reserved.dmc", "components.dmc with HEAD byte 32 (reserved) set, CRC valid", b, c->size,
                    "DMC_ERROR_FORMAT", "reserved field");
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
        vector *c = &valid[n_valid - 2];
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
        fprintf(f, "      \"segments\": [\n");
        for (s = 0; s < r.info.segment_count; s++)
            fprintf(f, "        {\"first_frame\": %u, \"frame_count\": %u, \"basis_count\": %u, \"sha256\": \"%s\"}%s\n",
                    r.segments[s].first_frame, r.segments[s].frame_count, r.segments[s].basis_count,
                    r.segments[s].sha256, s + 1 < r.info.segment_count ? "," : "");
        fprintf(f, "      ]\n    }%s\n", i + 1 < n_valid ? "," : "");
        printf("  %-22s %6zu bytes  V %3u  T %3u  F %3u  S %u\n", v->name, v->size, r.info.vertex_count,
               r.info.triangle_count, r.info.frame_count, r.info.segment_count);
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
    for (i = 0; i < n_valid; i++)
        free(valid[i].bytes);
    for (i = 0; i < n_invalid; i++)
        free(invalid[i].bytes);
    printf("wrote %d valid and %d invalid vectors and %s\n", n_valid, n_invalid, path);
    return 0;
}
