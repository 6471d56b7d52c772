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
 * Header only; everything is static.
 */
#ifndef DMC_VECTORS_H
#define DMC_VECTORS_H

#include "dmc.h"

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
                vec_sha256_f32le(&s, v.mean, 3 * F);
                vec_sha256_f32le(&s, v.basis, 3 * F * B);
                vec_sha256_f32le(&s, v.features, B * V);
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

#endif
