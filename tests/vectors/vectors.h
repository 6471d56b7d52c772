/*
 * vectors.h - what the test vectors hash, shared by the generator
 * (make_vectors.c) and the native check (tests/unit/test_vectors.c).
 *
 * SHA-256 (FIPS 180-4), and vec_decode(): decodes a .dmc file with the
 * public incremental decoder and hashes its output the way
 * tests/vectors/README.md defines (the JS tests compute the same hashes from
 * the wasm decoder):
 *
 *   positions          float32 positions of every frame, frame 0 first, each
 *                      frame in decoder vertex order, little-endian bytes
 *   positions_original the same in the input's vertex order (equal to
 *                      positions for files without a PERM chunk)
 *   triangles          the triangle indices in decoder order, u32 LE
 *   original_index     the PERM permutation, u32 LE (files with PERM only)
 *   vertex_map         files with a vmap chunk only: u32 LE G, u32 LE 1 or 0
 *                      (input order), then source (G u32), triangles
 *                      (3T u32), texcoords (2G float32, when present)
 *   segment i          mean (3F floats), then basis (3F x B), then
 *                      features (B x V), float32 LE, as dmc_segment_view
 *
 * Also the synthetic animations the valid vectors encode (vec_source), so
 * that the generator and the test build them from one copy, and
 * vec_max_error(), which measures a file's decoded positions against one.
 *
 * Header only; everything is static.
 */
#ifndef DMC_VECTORS_H
#define DMC_VECTORS_H

#include "dmc.h"
#include "dmc_io.h"

#include <math.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* ---- SHA-256 ------------------------------------------------------------------ */

typedef struct vec_sha256 {
    uint32_t h[8];
    uint64_t length;
    uint8_t block[64];
    size_t used;
} vec_sha256;

static const uint32_t vec_sha256_k[64] = {
    0x428a2f98u, 0x71374491u, 0xb5c0fbcfu, 0xe9b5dba5u, 0x3956c25bu, 0x59f111f1u, 0x923f82a4u, 0xab1c5ed5u,
    0xd807aa98u, 0x12835b01u, 0x243185beu, 0x550c7dc3u, 0x72be5d74u, 0x80deb1feu, 0x9bdc06a7u, 0xc19bf174u,
    0xe49b69c1u, 0xefbe4786u, 0x0fc19dc6u, 0x240ca1ccu, 0x2de92c6fu, 0x4a7484aau, 0x5cb0a9dcu, 0x76f988dau,
    0x983e5152u, 0xa831c66du, 0xb00327c8u, 0xbf597fc7u, 0xc6e00bf3u, 0xd5a79147u, 0x06ca6351u, 0x14292967u,
    0x27b70a85u, 0x2e1b2138u, 0x4d2c6dfcu, 0x53380d13u, 0x650a7354u, 0x766a0abbu, 0x81c2c92eu, 0x92722c85u,
    0xa2bfe8a1u, 0xa81a664bu, 0xc24b8b70u, 0xc76c51a3u, 0xd192e819u, 0xd6990624u, 0xf40e3585u, 0x106aa070u,
    0x19a4c116u, 0x1e376c08u, 0x2748774cu, 0x34b0bcb5u, 0x391c0cb3u, 0x4ed8aa4au, 0x5b9cca4fu, 0x682e6ff3u,
    0x748f82eeu, 0x78a5636fu, 0x84c87814u, 0x8cc70208u, 0x90befffau, 0xa4506cebu, 0xbef9a3f7u, 0xc67178f2u,
};

static inline uint32_t vec_ror(uint32_t x, int n) { return (x >> n) | (x << (32 - n)); }

static inline void vec_sha256_init(vec_sha256 *s)
{
    static const uint32_t h0[8] = {0x6a09e667u, 0xbb67ae85u, 0x3c6ef372u, 0xa54ff53au,
                                   0x510e527fu, 0x9b05688cu, 0x1f83d9abu, 0x5be0cd19u};
    memcpy(s->h, h0, sizeof h0);
    s->length = 0;
    s->used = 0;
}

static inline void vec_sha256_block(vec_sha256 *s, const uint8_t *p)
{
    uint32_t w[64], a, b, c, d, e, f, g, h;
    int i;
    for (i = 0; i < 16; i++)
        w[i] = (uint32_t)p[4 * i] << 24 | (uint32_t)p[4 * i + 1] << 16 | (uint32_t)p[4 * i + 2] << 8 | p[4 * i + 3];
    for (i = 16; i < 64; i++) {
        uint32_t s0 = vec_ror(w[i - 15], 7) ^ vec_ror(w[i - 15], 18) ^ (w[i - 15] >> 3);
        uint32_t s1 = vec_ror(w[i - 2], 17) ^ vec_ror(w[i - 2], 19) ^ (w[i - 2] >> 10);
        w[i] = w[i - 16] + s0 + w[i - 7] + s1;
    }
    a = s->h[0]; b = s->h[1]; c = s->h[2]; d = s->h[3];
    e = s->h[4]; f = s->h[5]; g = s->h[6]; h = s->h[7];
    for (i = 0; i < 64; i++) {
        uint32_t t1 = h + (vec_ror(e, 6) ^ vec_ror(e, 11) ^ vec_ror(e, 25)) + ((e & f) ^ (~e & g)) + vec_sha256_k[i] + w[i];
        uint32_t t2 = (vec_ror(a, 2) ^ vec_ror(a, 13) ^ vec_ror(a, 22)) + ((a & b) ^ (a & c) ^ (b & c));
        h = g; g = f; f = e; e = d + t1;
        d = c; c = b; b = a; a = t1 + t2;
    }
    s->h[0] += a; s->h[1] += b; s->h[2] += c; s->h[3] += d;
    s->h[4] += e; s->h[5] += f; s->h[6] += g; s->h[7] += h;
}

static inline void vec_sha256_update(vec_sha256 *s, const void *data, size_t n)
{
    const uint8_t *p = data;
    s->length += n;
    while (n > 0) {
        size_t take = 64 - s->used < n ? 64 - s->used : n;
        memcpy(s->block + s->used, p, take);
        s->used += take;
        p += take;
        n -= take;
        if (s->used == 64) {
            vec_sha256_block(s, s->block);
            s->used = 0;
        }
    }
}

/* Writes the digest as 64 lower-case hex digits and a NUL. */
static inline void vec_sha256_hex(vec_sha256 *s, char hex[65])
{
    uint64_t bits = s->length * 8;
    uint8_t pad = 0x80, zero = 0, len[8];
    int i;
    vec_sha256_update(s, &pad, 1);
    while (s->used != 56)
        vec_sha256_update(s, &zero, 1);
    for (i = 0; i < 8; i++)
        len[i] = (uint8_t)(bits >> (56 - 8 * i));
    vec_sha256_update(s, len, 8);
    for (i = 0; i < 8; i++)
        sprintf(hex + 8 * i, "%08x", (unsigned)s->h[i]);
}

/* Little-endian bytes whatever the host's order. */
static inline void vec_sha256_u32le(vec_sha256 *s, const uint32_t *v, size_t n)
{
    uint8_t b[256];
    size_t i = 0;
    while (i < n) {
        size_t k, m = n - i < 64 ? n - i : 64;
        for (k = 0; k < m; k++) {
            uint32_t x = v[i + k];
            b[4 * k] = (uint8_t)x; b[4 * k + 1] = (uint8_t)(x >> 8);
            b[4 * k + 2] = (uint8_t)(x >> 16); b[4 * k + 3] = (uint8_t)(x >> 24);
        }
        vec_sha256_update(s, b, 4 * m);
        i += m;
    }
}

static inline void vec_sha256_f32le(vec_sha256 *s, const float *v, size_t n)
{
    uint32_t bits[64];
    size_t i = 0;
    while (i < n) {
        size_t k, m = n - i < 64 ? n - i : 64;
        for (k = 0; k < m; k++)
            memcpy(&bits[k], &v[i + k], 4);
        vec_sha256_u32le(s, bits, m);
        i += m;
    }
}

/* ---- decoding and hashing -------------------------------------------------------- */

typedef struct vec_segment {
    uint32_t first_frame, frame_count, basis_count;
    char sha256[65];
} vec_segment;

typedef struct vec_result {
    dmc_status status;           /* DMC_OK or the decoder's error */
    char message[512];           /* the decoder's message on error */
    int header_seen;             /* a HEADER event came (before the error, if any) */
    uint32_t segments_decoded;   /* SEGMENT events (before the error, if any) */
    uint32_t previews;           /* PREVIEW events */
    dmc_stream_info info;        /* valid when header_seen */
    vec_segment *segments;       /* info.segment_count entries, the first segments_decoded filled */
    char positions[65], positions_original[65], triangles[65], original_index[65]; /* "" when absent */
    char vertex_map[65];
} vec_result;

static inline void vec_result_free(vec_result *r)
{
    free(r->segments);
    r->segments = NULL;
}

/* Decodes `size` bytes pushed in pieces of at most `chunk` bytes (0: all at
 * once), drains dmc_decoder_next after each push, and hashes the output.
 * Returns 0 when the result is complete (r->status says whether the file
 * decoded), -1 on an internal failure (out of memory). */
static inline int vec_decode(const uint8_t *bytes, size_t size, size_t chunk, vec_result *r)
{
    dmc_decoder *d = NULL;
    dmc_error err = {0};
    vec_sha256 pos, orig;
    float *frame = NULL;
    size_t at = 0;
    int done = 0;
    memset(r, 0, sizeof *r);
    vec_sha256_init(&pos);
    vec_sha256_init(&orig);
    if (dmc_decoder_create(NULL, &d, &err) != DMC_OK)
        return -1;
    if (chunk == 0)
        chunk = size ? size : 1;
    while (!done) {
        size_t n = size - at < chunk ? size - at : chunk;
        dmc_status st = dmc_decoder_push(d, bytes + at, n, &err);
        at += n;
        if (at == size)
            dmc_decoder_finish(d);
        while (st == DMC_OK) {
            dmc_event ev;
            st = dmc_decoder_next(d, &ev, &err);
            if (st != DMC_OK || ev.type == DMC_EVENT_NEED_DATA)
                break;
            if (ev.type == DMC_EVENT_HEADER) {
                vec_sha256 s;
                const uint32_t *oi;
                dmc_decoder_info(d, &r->info);
                r->header_seen = 1;
                r->segments = calloc(r->info.segment_count, sizeof *r->segments);
                frame = malloc((size_t)r->info.vertex_count * 3 * sizeof *frame);
                if (!r->segments || !frame)
                    goto fail;
                vec_sha256_init(&s);
                vec_sha256_u32le(&s, dmc_decoder_triangles(d), (size_t)r->info.triangle_count * 3);
                vec_sha256_hex(&s, r->triangles);
                {
                    dmc_vertex_map vm;
                    if (dmc_decoder_vertex_map(d, &vm) == DMC_OK) {
                        uint32_t head[2];
                        head[0] = vm.vertex_count;
                        head[1] = (uint32_t)vm.original_order;
                        vec_sha256_init(&s);
                        vec_sha256_u32le(&s, head, 2);
                        vec_sha256_u32le(&s, vm.source, vm.vertex_count);
                        vec_sha256_u32le(&s, vm.triangles, (size_t)r->info.triangle_count * 3);
                        if (vm.texcoords)
                            vec_sha256_f32le(&s, vm.texcoords, (size_t)vm.vertex_count * 2);
                        vec_sha256_hex(&s, r->vertex_map);
                    }
                }
                oi = dmc_decoder_original_index(d);
                if (oi) {
                    vec_sha256_init(&s);
                    vec_sha256_u32le(&s, oi, r->info.vertex_count);
                    vec_sha256_hex(&s, r->original_index);
                }
            } else if (ev.type == DMC_EVENT_SEGMENT) {
                dmc_segment_view v;
                vec_segment *out = &r->segments[ev.segment];
                vec_sha256 s;
                size_t V = r->info.vertex_count, F, B;
                uint32_t f;
                if (dmc_decoder_segment(d, ev.segment, &v) != DMC_OK)
                    goto fail;
                F = v.frame_count;
                B = v.basis_count;
                out->first_frame = v.first_frame;
                out->frame_count = v.frame_count;
                out->basis_count = v.basis_count;
                vec_sha256_init(&s);
                if (v.positions) { /* FAMC: the segment is its positions */
                    vec_sha256_f32le(&s, v.positions, 3 * F * V);
                } else {
                    vec_sha256_f32le(&s, v.mean, 3 * F);
                    vec_sha256_f32le(&s, v.basis, 3 * F * B);
                    vec_sha256_f32le(&s, v.features, B * V);
                }
                vec_sha256_hex(&s, out->sha256);
                for (f = v.first_frame; f < v.first_frame + v.frame_count; f++) {
                    if (dmc_decoder_frame_positions(d, f, 0, frame, &err) != DMC_OK)
                        goto fail;
                    vec_sha256_f32le(&pos, frame, V * 3);
                    if (dmc_decoder_frame_positions(d, f, 1, frame, &err) != DMC_OK)
                        goto fail;
                    vec_sha256_f32le(&orig, frame, V * 3);
                }
                dmc_decoder_release_segment(d, ev.segment);
                r->segments_decoded++;
            } else if (ev.type == DMC_EVENT_PREVIEW) {
                r->previews++; /* the complete segment is what the hashes pin */
            } else {
                done = 1;
                break;
            }
        }
        if (st != DMC_OK) {
            r->status = st;
            snprintf(r->message, sizeof r->message, "%s", err.message);
            done = 1;
        } else if (!done && at == size) {
            goto fail; /* finished, yet the decoder asks for more: a decoder bug */
        }
    }
    if (r->status == DMC_OK) {
        vec_sha256_hex(&pos, r->positions);
        vec_sha256_hex(&orig, r->positions_original);
    }
    free(frame);
    dmc_decoder_destroy(d);
    return 0;
fail:
    free(frame);
    vec_result_free(r);
    dmc_decoder_destroy(d);
    return -1;
}

/* ---- the source animations ------------------------------------------------------ */

static inline void vec_need(dmc_status st, const dmc_error *err, const char *what)
{
    if (st != DMC_OK) {
        fprintf(stderr, "vectors: %s: %s (%s)\n", what, err->message, dmc_status_string(st));
        exit(1);
    }
}

/* A waving nx x ny grid (vertex j nx + i), placed at (x0, y0), its
 * triangles appended at tris + 3 *t. Deterministic: positions are rounded
 * to a 1/1024 grid so libm differences cannot change the encoder's input. */
static inline void vec_add_grid(float *p, uint32_t V, uint32_t F, uint32_t base, uint32_t nx, uint32_t ny,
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

/* One grid with `extra` vertices that no triangle uses. */
static inline dmc_animation *vec_grid_animation(uint32_t nx, uint32_t ny, uint32_t F, uint32_t extra)
{
    uint32_t V = nx * ny + extra, T = 0, k, f;
    uint32_t *tris = malloc((size_t)(nx - 1) * (ny - 1) * 6 * sizeof *tris);
    dmc_animation *a = NULL;
    dmc_error err = {0};
    float *p;
    vec_need(dmc_animation_create(V, F, NULL, &a, &err), &err, "animation");
    p = dmc_animation_positions(a);
    vec_add_grid(p, V, F, 0, nx, ny, 0, 0, 0.0, tris, &T);
    for (k = 0; k < extra; k++)
        for (f = 0; f < F; f++) {
            float *q = p + ((size_t)f * V + nx * ny + k) * 3;
            q[0] = 2.0f + (float)k;
            q[1] = 0.0625f * (float)f;
            q[2] = -1.0f;
        }
    vec_need(dmc_animation_set_triangles(a, tris, T, &err), &err, "triangles");
    free(tris);
    return a;
}

/* Renumbers the vertices by a fixed pseudo-random permutation, so that the
 * input order differs from the coder's. */
static inline dmc_animation *vec_shuffle_vertices(dmc_animation *a)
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
    vec_need(dmc_animation_set_triangles(a, tris, T, &err), &err, "shuffled triangles");
    free(perm);
    free(tris);
    free(old);
    return a;
}

/* Two grids and a lone triangle: three connected components. */
static inline dmc_animation *vec_components_animation(uint32_t F)
{
    uint32_t V = 5 * 4 + 4 * 4 + 3, T = 0, f, k;
    uint32_t tris[3 * (4 * 3 * 2 + 3 * 3 * 2 + 1)];
    dmc_animation *a = NULL;
    dmc_error err = {0};
    dmc_timing timing = {24.0, 10.0, 0.5};
    float *p;
    vec_need(dmc_animation_create(V, F, NULL, &a, &err), &err, "animation");
    p = dmc_animation_positions(a);
    vec_add_grid(p, V, F, 0, 5, 4, 0, 0, 0.0, tris, &T);
    vec_add_grid(p, V, F, 20, 4, 4, 1.0f, 0.5f, 1.3, tris, &T);
    for (f = 0; f < F; f++)
        for (k = 0; k < 3; k++) {
            float *q = p + ((size_t)f * V + 36 + k) * 3;
            q[0] = -1.0f + 0.25f * (float)(k == 1) + 0.0078125f * (float)f;
            q[1] = 0.25f * (float)(k == 2);
            q[2] = 0.03125f * (float)(f % 5);
        }
    tris[3 * T] = 36; tris[3 * T + 1] = 37; tris[3 * T + 2] = 38;
    T++;
    vec_need(dmc_animation_set_triangles(a, tris, T, &err), &err, "triangles");
    vec_need(dmc_animation_set_timing(a, timing, &err), &err, "timing");
    return a;
}

/* Three equal 4 x 4 grids in different places and motions: CONN codes the
 * second and third as copies of the first. */
static inline dmc_animation *vec_repeated_animation(uint32_t F)
{
    uint32_t V = 3 * 16, T = 0, k;
    uint32_t tris[3 * 3 * 3 * 3 * 2];
    dmc_animation *a = NULL;
    dmc_error err = {0};
    vec_need(dmc_animation_create(V, F, NULL, &a, &err), &err, "animation");
    for (k = 0; k < 3; k++)
        vec_add_grid(dmc_animation_positions(a), V, F, 16 * k, 4, 4, 1.5f * (float)k, 0.25f * (float)k, 0.7 * k,
                     tris, &T);
    vec_need(dmc_animation_set_triangles(a, tris, T, &err), &err, "triangles");
    return a;
}

/* Squeezes a grid towards x = 0 (x -> x |x| / max): edge lengths then vary
 * across the mesh and so do the per-vertex steps. */
static inline dmc_animation *vec_graded(dmc_animation *a)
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

/* A grid split along its middle column as glTF splits at a UV seam: the
 * triangles right of column nx / 2 use copies of that column's vertices
 * (vertices nx ny + j), each with its own texture coordinates (u shifted by
 * 1), written to uv (2 (nx ny + ny) floats) unless NULL. */
static inline dmc_animation *vec_seam_animation(uint32_t nx, uint32_t ny, uint32_t F, float *uv)
{
    uint32_t G = nx * ny + ny, T, i, j, f, c = nx / 2;
    dmc_animation *grid = vec_grid_animation(nx, ny, F, 0), *split = NULL;
    dmc_error err = {0};
    uint32_t *tris;
    vec_need(dmc_animation_create(G, F, NULL, &split, &err), &err, "split animation");
    T = dmc_animation_triangle_count(grid);
    tris = malloc((size_t)T * 3 * sizeof *tris);
    for (f = 0; f < F; f++) {
        const float *src = dmc_animation_positions_const(grid) + (size_t)f * nx * ny * 3;
        float *dst = dmc_animation_positions(split) + (size_t)f * G * 3;
        memcpy(dst, src, (size_t)nx * ny * 3 * sizeof *dst);
        for (j = 0; j < ny; j++) /* the copies of the seam column */
            memcpy(dst + (size_t)(nx * ny + j) * 3, src + (size_t)(j * nx + c) * 3, 3 * sizeof *dst);
    }
    for (j = 0; uv && j < ny; j++) {
        for (i = 0; i < nx; i++) {
            uv[2 * (j * nx + i)] = (float)i / (float)(nx - 1);
            uv[2 * (j * nx + i) + 1] = (float)j / (float)(ny - 1);
        }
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
    vec_need(dmc_animation_set_triangles(split, tris, T, &err), &err, "split triangles");
    free(tris);
    dmc_animation_destroy(grid);
    return split;
}

static inline dmc_animation *vec_welded(dmc_animation *a)
{
    dmc_animation *w = NULL;
    dmc_error err = {0};
    uint32_t *map = malloc((size_t)dmc_animation_vertex_count(a) * sizeof *map);
    vec_need(dmc_weld(a, 0, NULL, &w, map, &err), &err, "weld");
    free(map);
    dmc_animation_destroy(a);
    return w;
}

/* The animation a valid vector encodes (its manifest "source"), new, or
 * NULL for an unknown name. The seam grids are the welded animations, i.e.
 * the coded vertices: a seam copy is bit-equal to its original, so the
 * error over the G output vertices is the error over these. */
static inline dmc_animation *vec_source(const char *name)
{
    if (!strcmp(name, "grid 9x7, 40 frames"))
        return vec_grid_animation(9, 7, 40, 0);
    if (!strcmp(name, "grid 32x24, 12 frames"))
        return vec_grid_animation(32, 24, 12, 0);
    if (!strcmp(name, "grid 8x6 + 1 unused, 20 frames, shuffled"))
        return vec_shuffle_vertices(vec_grid_animation(8, 6, 20, 1));
    if (!strcmp(name, "grid 6x5, 24 frames"))
        return vec_grid_animation(6, 5, 24, 0);
    if (!strcmp(name, "grid 7x5, 1 frame"))
        return vec_grid_animation(7, 5, 1, 0);
    if (!strcmp(name, "components, 30 frames"))
        return vec_components_animation(30);
    if (!strcmp(name, "grid 9x7 + 1 unused, 30 frames"))
        return vec_grid_animation(9, 7, 30, 1);
    if (!strcmp(name, "repeated, 20 frames"))
        return vec_repeated_animation(20);
    if (!strcmp(name, "graded grid 10x8, 16 frames"))
        return vec_graded(vec_grid_animation(10, 8, 16, 0));
    if (!strcmp(name, "seam grid 7x5, 16 frames, welded"))
        return vec_welded(vec_seam_animation(7, 5, 16, NULL));
    if (!strcmp(name, "seam grid 6x4, 12 frames, welded"))
        return vec_welded(vec_seam_animation(6, 4, 12, NULL));
    return NULL;
}

/* ---- error against the source ----------------------------------------------------- */

/* A triangle rotated to start at its smallest index (orientation kept). */
static inline void vec_canonical_triangle(uint32_t *t)
{
    while (t[0] > t[1] || t[0] > t[2]) {
        uint32_t x = t[0];
        t[0] = t[1]; t[1] = t[2]; t[2] = x;
    }
}

static inline int vec_triangle_cmp(const void *a, const void *b)
{
    const uint32_t *x = a, *y = b;
    int k;
    for (k = 0; k < 3; k++)
        if (x[k] != y[k])
            return x[k] < y[k] ? -1 : 1;
    return 0;
}

/* The largest |decoded - source| over every frame, vertex and axis (in
 * double, NaN if a position is NaN) of a valid file against the animation
 * it encodes. Decoder-order vertex i is source vertex orig[i], orig being
 * the file's PERM or, without one, dmc_vertex_order(source); the decoded
 * triangles must be the source's through orig, which catches a vertex
 * order that no longer matches the file's. Returns 0, or -1 with msg. */
static inline int vec_max_error(const uint8_t *bytes, size_t size, const dmc_animation *source,
                                double *max_error, char *msg, size_t msg_size)
{
    dmc_decoder *d = NULL;
    dmc_error err = {0};
    dmc_stream_info info;
    uint32_t V = dmc_animation_vertex_count(source), F = dmc_animation_frame_count(source);
    uint32_t T = dmc_animation_triangle_count(source), *orig = NULL, *ta = NULL, *tb = NULL, i;
    const float *src = dmc_animation_positions_const(source);
    float *frame = NULL;
    int rc = -1;
    *max_error = 0;
    snprintf(msg, msg_size, "out of memory");
    if (dmc_decoder_create(NULL, &d, &err) != DMC_OK)
        return -1;
    if (dmc_decoder_push(d, bytes, size, &err) != DMC_OK)
        goto out;
    dmc_decoder_finish(d);
    for (;;) {
        dmc_event ev;
        if (dmc_decoder_next(d, &ev, &err) != DMC_OK) {
            snprintf(msg, msg_size, "does not decode: %.200s", err.message);
            goto out;
        }
        if (ev.type == DMC_EVENT_HEADER) {
            const uint32_t *oi = dmc_decoder_original_index(d);
            dmc_decoder_info(d, &info);
            if (info.vertex_count != V || info.frame_count != F || info.triangle_count != T) {
                snprintf(msg, msg_size, "V %u, F %u, T %u; the source has %u, %u, %u", info.vertex_count,
                         info.frame_count, info.triangle_count, V, F, T);
                goto out;
            }
            orig = malloc((size_t)V * sizeof *orig);
            frame = malloc((size_t)V * 3 * sizeof *frame);
            ta = malloc(((size_t)T * 3 + 1) * sizeof *ta);
            tb = malloc(((size_t)T * 3 + 1) * sizeof *tb);
            if (!orig || !frame || !ta || !tb)
                goto out;
            if (oi)
                memcpy(orig, oi, (size_t)V * sizeof *orig);
            else if (dmc_vertex_order(source, NULL, orig, &err) != DMC_OK) {
                snprintf(msg, msg_size, "dmc_vertex_order: %.200s", err.message);
                goto out;
            }
            for (i = 0; i < 3 * T; i++) {
                ta[i] = orig[dmc_decoder_triangles(d)[i]];
                tb[i] = dmc_animation_triangles(source)[i];
            }
            for (i = 0; i < T; i++) {
                vec_canonical_triangle(ta + 3 * i);
                vec_canonical_triangle(tb + 3 * i);
            }
            qsort(ta, T, 3 * sizeof *ta, vec_triangle_cmp);
            qsort(tb, T, 3 * sizeof *tb, vec_triangle_cmp);
            if (memcmp(ta, tb, (size_t)T * 3 * sizeof *ta) != 0) {
                snprintf(msg, msg_size, "the decoded triangles are not the source's in the vertex order %s",
                         oi ? "of PERM" : "dmc_vertex_order gives");
                goto out;
            }
        } else if (ev.type == DMC_EVENT_SEGMENT) {
            dmc_segment_view s;
            uint32_t f;
            if (dmc_decoder_segment(d, ev.segment, &s) != DMC_OK)
                goto out;
            for (f = s.first_frame; f < s.first_frame + s.frame_count; f++) {
                if (dmc_decoder_frame_positions(d, f, 0, frame, &err) != DMC_OK)
                    goto out;
                for (i = 0; i < 3 * V; i++) {
                    double e = fabs((double)frame[i] - (double)src[((size_t)f * V + orig[i / 3]) * 3 + i % 3]);
                    if (e > *max_error || e != e) /* a NaN sticks */
                        *max_error = e;
                }
            }
            dmc_decoder_release_segment(d, ev.segment);
        } else if (ev.type == DMC_EVENT_PREVIEW) {
            continue;
        } else if (ev.type == DMC_EVENT_END) {
            rc = 0;
            msg[0] = 0;
            break;
        } else {
            snprintf(msg, msg_size, "the decoder wants more data at the end of the file");
            goto out;
        }
    }
out:
    free(orig);
    free(frame);
    free(ta);
    free(tb);
    dmc_decoder_destroy(d);
    return rc;
}

#endif
