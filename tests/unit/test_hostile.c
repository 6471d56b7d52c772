/*
 * test_hostile.c - the decoder against hostile bytes, with an allocator
 * that counts: every truncation and thousands of bit flips and byte
 * overwrites of several valid files (most with their CRCs recomputed, so
 * they reach the parsers), every HEAD and SEGM field at boundary values,
 * crafted headers whose counts the bytes cannot justify, the caller's
 * memory cap, allocation failures injected one by one; and the encoder
 * against odd inputs.
 */
#include "testutil.h"

#include "connectivity.h"
#include "container.h"
#include "vmap.h"
#include "../vectors/vectors.h" /* vec_seam_animation */

#include <math.h>

static dmc_status decode_counted(const uint8_t *data, size_t n, test_counter *c)
{
    dmc_allocator al = {test_count_alloc, test_count_free, c};
    dmc_animation *a = NULL;
    dmc_error err = {0};
    dmc_status st = dmc_decode(data, n, &al, &a, &err);
    dmc_animation_destroy(a);
    return st;
}

/* ---- inputs ------------------------------------------------------------------------------- */

static uint64_t rng = 0x9e3779b97f4a7c15ull;
static uint32_t next_random(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 20);
}

static dmc_animation *wave(uint32_t nx, uint32_t ny, uint32_t F)
{
    uint32_t V = nx * ny, i, j, f, t = 0;
    uint32_t *tris = malloc((nx - 1) * (ny - 1) * 6 * sizeof *tris);
    dmc_animation *a = NULL;
    dmc_error err = {0};
    assert_int_equal(dmc_animation_create(V, F, NULL, &a, &err), DMC_OK);
    for (f = 0; f < F; f++)
        for (j = 0; j < ny; j++)
            for (i = 0; i < nx; i++) {
                float *q = dmc_animation_positions(a) + ((size_t)f * V + j * nx + i) * 3;
                q[0] = (float)i * 0.1f;
                q[1] = (float)j * 0.1f;
                q[2] = 0.2f * (float)sin(0.5 * i + 0.2 * f + 0.3 * j);
            }
    for (j = 0; j + 1 < ny; j++)
        for (i = 0; i + 1 < nx; i++) {
            uint32_t v = j * nx + i, q[6] = {v, v + 1, v + nx + 1, v, v + nx + 1, v + nx};
            memcpy(tris + 6 * t++, q, sizeof q);
        }
    assert_int_equal(dmc_animation_set_triangles(a, tris, 2 * t, &err), DMC_OK);
    free(tris);
    return a;
}

static uint8_t *encode(const dmc_animation *a, uint32_t B, uint32_t seg, int keep, size_t *n)
{
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *bytes = NULL;
    dmc_encoder_params_default(&p);
    p.basis_count = B;
    p.segment_frames = seg;
    p.keep_order = keep;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, n, NULL, &err), DMC_OK);
    return bytes;
}

/* The same animation in FAMC mode (mode 2), residual exponent 6. */
static uint8_t *encode_famc(const dmc_animation *a, uint32_t seg, int keep, size_t *n)
{
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *bytes = NULL;
    dmc_encoder_params_default(&p);
    p.mode = DMC_MODE_FAMC;
    p.famc_residual = 6;
    p.segment_frames = seg;
    p.keep_order = keep;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, n, NULL, &err), DMC_OK);
    return bytes;
}

static int allowed(dmc_status st)
{
    return st == DMC_ERROR_FORMAT || st == DMC_ERROR_TRUNCATED || st == DMC_ERROR_UNSUPPORTED ||
           st == DMC_ERROR_TOO_LARGE;
}

/* Recomputes the CRC of every chunk whose framing is intact, so that a
 * mutation reaches the parser behind the checksum. */
static void fix_crcs(uint8_t *b, size_t n)
{
    size_t off = DMC_SIGNATURE_SIZE;
    while (off + 12 <= n) {
        uint32_t len = dmc_load_le32(b + off + 4);
        if (len > n - off - 12)
            break;
        dmc_store_le32(b + off + 8 + len, dmc_crc32(0, b + off, 8 + (size_t)len));
        off += 12 + (size_t)len;
    }
}

/* The offset of the first `tag` chunk of a valid file. */
static size_t chunk_offset(const uint8_t *b, size_t n, uint32_t tag)
{
    size_t off = DMC_SIGNATURE_SIZE;
    while (off + 12 <= n) {
        if (dmc_load_le32(b + off) == tag)
            return off;
        off += 12 + (size_t)dmc_load_le32(b + off + 4);
    }
    fail_msg("no such chunk");
    return 0;
}

/* The most a mutant of a valid file may make the decoder hold beyond the
 * valid file's peak (FORMAT.md, "Limits"): its input twice, and what its
 * CONN chunk can pay for, 64 claimed triangles a byte at about 256 bytes
 * each and 1 unused vertex a byte at about 256 bytes; and what a FAMC
 * chunk can pay for: 2048 values a coded byte at about 24 bytes each (the
 * symbols, the reconstruction's doubles, the positions) and 64 DCT table
 * entries a byte. */
static size_t mutant_bound(size_t valid_peak, const uint8_t *bytes, size_t n)
{
    size_t conn = dmc_load_le32(bytes + chunk_offset(bytes, n, DMC_TAG_CONN) + 4), famc = 0, off;
    for (off = DMC_SIGNATURE_SIZE; off + 12 <= n; off += 12 + (size_t)dmc_load_le32(bytes + off + 4))
        if (dmc_load_le32(bytes + off) == DMC_TAG_FAMC)
            famc = famc > dmc_load_le32(bytes + off + 4) ? famc : dmc_load_le32(bytes + off + 4);
    return valid_peak + 2 * n + (64 + 1) * 256 * (conn + 16) + (famc ? (2048 * 24 + 64 * 8) * (famc + 16) : 0);
}

/* Every truncation (or an even sample of 3000 on large files), 1000 bit
 * flips and 1000 byte overwrites of which three in four get their chunks'
 * CRCs recomputed, so that they reach the parsers: each is an error or a
 * decode (a CRC-fixed mutant may be a valid file; a raw one only where the
 * minor version changed); no leak; memory within the valid file's peak plus
 * what the bytes pay for (mutant_bound). */
static void sweep(const uint8_t *bytes, size_t n, const char *what)
{
    test_counter valid = {0};
    uint8_t *copy = malloc(n);
    size_t i, step = n > 3000 ? n / 3000 : 1, worst = 0, bound;
    int k, decoded = 0;
    assert_int_equal(decode_counted(bytes, n, &valid), DMC_OK);
    assert_int_equal(valid.current, 0);
    bound = mutant_bound(valid.peak, bytes, n);
    for (i = 0; i < n; i += step) {
        test_counter c = {0};
        dmc_status st = decode_counted(bytes, i, &c);
        assert_true(allowed(st));
        assert_int_equal(c.current, 0);
        assert_true(c.peak <= valid.peak + 2 * n);
    }
    for (k = 0; k < 2000; k++) {
        test_counter c = {0};
        dmc_status st;
        int fixed = k % 4 != 0;
        memcpy(copy, bytes, n);
        i = next_random() % n;
        if (k & 1)
            copy[i] ^= (uint8_t)(1u << (next_random() % 8));
        else
            copy[i] = (uint8_t)next_random();
        if (fixed)
            fix_crcs(copy, n);
        st = decode_counted(copy, n, &c);
        if (fixed)
            assert_true(allowed(st) || st == DMC_OK);
        else
            assert_true(allowed(st) || (st == DMC_OK && (i == 6 || i == 7 || copy[i] == bytes[i])));
        decoded += st == DMC_OK;
        assert_int_equal(c.current, 0);
        assert_true(c.peak <= (fixed ? bound : valid.peak + 2 * n));
        if (c.peak > worst)
            worst = c.peak;
    }
    print_message("%s: %zu bytes, valid decode peaks at %zu bytes; %zu truncations and 2000 mutations (1500 with "
                  "CRCs fixed: %d decoded), the worst peaking at %zu bytes (bound %zu)\n",
                  what, n, valid.peak, (n + step - 1) / step, decoded, worst, bound);
    free(copy);
}

static void test_corruption_sweep(void **state)
{
    dmc_animation *a = wave(12, 9, 20), *one = wave(6, 5, 1);
    uint8_t *f1, *f2, *f3, *f4;
    size_t n1, n2, n3, n4;
    (void)state;
    f1 = encode(a, 8, 7, 1, &n1);   /* three segments, vertex order kept */
    f2 = encode(a, 0, 0, 0, &n2);   /* mean only */
    f3 = encode(one, 2, 0, 0, &n3); /* one frame */
    f4 = encode_famc(a, 10, 1, &n4); /* FAMC, two segments, vertex order kept */
    sweep(f1, n1, "3 segments + PERM");
    sweep(f2, n2, "B = 0");
    sweep(f3, n3, "one frame");
    sweep(f4, n4, "FAMC, 2 segments + PERM");
    dmc_buffer_free(NULL, f1);
    dmc_buffer_free(NULL, f2);
    dmc_buffer_free(NULL, f3);
    dmc_buffer_free(NULL, f4);
    dmc_animation_destroy(a);
    dmc_animation_destroy(one);
}

static void test_corruption_sweep_real(void **state)
{
    char pc2[4096], obj[4096];
    dmc_animation *a = NULL, *mesh = NULL, *cut = NULL;
    dmc_error err = {0};
    uint8_t *bytes;
    size_t n;
    uint32_t V;
    (void)state;
    shared_path(pc2, sizeof pc2, "seq/chickenCrossing.pc2");
    shared_path(obj, sizeof obj, "seq/chickenCrossing.obj");
    assert_int_equal(dmc_read_animation(pc2, DMC_FORMAT_UNKNOWN, NULL, &a, &err), DMC_OK);
    assert_int_equal(dmc_read_animation(obj, DMC_FORMAT_UNKNOWN, NULL, &mesh, &err), DMC_OK);
    V = dmc_animation_vertex_count(a);
    assert_int_equal(dmc_animation_create(V, 30, NULL, &cut, &err), DMC_OK);
    memcpy(dmc_animation_positions(cut), dmc_animation_positions_const(a), (size_t)V * 30 * 3 * sizeof(float));
    assert_int_equal(dmc_animation_take_connectivity(cut, mesh, &err), DMC_OK);
    bytes = encode(cut, 16, 15, 1, &n);
    sweep(bytes, n, "chickenCrossing, 30 frames");
    dmc_buffer_free(NULL, bytes);
    dmc_animation_destroy(a);
    dmc_animation_destroy(mesh);
    dmc_animation_destroy(cut);
}

/* Every listed field of the first `tag` chunk set to each boundary value,
 * CRCs fixed: an error or a decode, no leak, memory within mutant_bound.
 * Returns how many files it tried. */
static int field_sweep(const uint8_t *bytes, size_t n, uint32_t tag, const uint32_t *u32_fields, size_t nu,
                       const uint32_t *f64_fields, size_t nf)
{
    static const uint32_t ints[] = {0u, 1u, 2u, 1u << 24, 1u << 26, 1u << 27, 0x7fffffffu, 0xffffffffu};
    const double reals[] = {0.0, -1.0, 4.9406564584124654e-324, 1e308, HUGE_VAL, -HUGE_VAL, NAN};
    test_counter valid = {0};
    uint8_t *copy = malloc(n);
    size_t at = chunk_offset(bytes, n, tag) + 8, i, j, bound;
    int tried = 0;
    assert_int_equal(decode_counted(bytes, n, &valid), DMC_OK);
    bound = mutant_bound(valid.peak, bytes, n);
    for (i = 0; i < nu + nf; i++)
        for (j = 0; j < (i < nu ? sizeof ints / sizeof *ints : sizeof reals / sizeof *reals); j++) {
            test_counter c = {0};
            dmc_status st;
            memcpy(copy, bytes, n);
            if (i < nu) {
                dmc_store_le32(copy + at + u32_fields[i], ints[j]);
            } else {
                uint64_t bits;
                memcpy(&bits, &reals[j], sizeof bits);
                dmc_store_le32(copy + at + f64_fields[i - nu], (uint32_t)bits);
                dmc_store_le32(copy + at + f64_fields[i - nu] + 4, (uint32_t)(bits >> 32));
            }
            fix_crcs(copy, n);
            st = decode_counted(copy, n, &c);
            assert_true(allowed(st) || st == DMC_OK);
            assert_int_equal(c.current, 0);
            assert_true(c.peak <= bound);
            tried++;
        }
    free(copy);
    return tried;
}

static void test_field_sweep(void **state)
{
    static const uint32_t head_u32[] = {0, 4, 8, 12, 16, 20, 24, 28, 32, 36};
    static const uint32_t head_f64[] = {40, 48, 56, 64};
    static const uint32_t segm_u32[] = {0, 4, 8, 12, 40};
    static const uint32_t segm_f64[] = {16, 24, 32};
    static const uint32_t part_u32[] = {0, 4};
    dmc_animation *a = wave(12, 9, 20), *one = wave(6, 5, 1);
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *files[3];
    size_t sizes[3], f;
    int tried = 0;
    (void)state;
    files[0] = encode(a, 8, 7, 1, &sizes[0]);  /* three segments, PERM, geometry columns */
    files[1] = encode(one, 2, 0, 0, &sizes[1]); /* one frame */
    dmc_encoder_params_default(&p);
    p.basis_count = 6;
    p.mode = DMC_MODE_CODDYC;
    assert_int_equal(dmc_encode(a, &p, NULL, &files[2], &sizes[2], NULL, &err), DMC_OK);
    for (f = 0; f < 3; f++) {
        tried += field_sweep(files[f], sizes[f], DMC_TAG_HEAD, head_u32, 10, head_f64, 4);
        tried += field_sweep(files[f], sizes[f], DMC_TAG_SEGM, segm_u32, 5, segm_f64, 3);
        dmc_buffer_free(NULL, files[f]);
    }
    {
        /* a PART chunk's fields: the first file's animation in one segment
         * whose basis vectors arrive in PART chunks */
        uint8_t *parts = NULL;
        size_t n;
        dmc_encoder_params_default(&p);
        p.basis_count = 8;
        p.part_values = 64;
        assert_int_equal(dmc_encode(a, &p, NULL, &parts, &n, NULL, &err), DMC_OK);
        tried += field_sweep(parts, n, DMC_TAG_PART, part_u32, 2, NULL, 0);
        dmc_buffer_free(NULL, parts);
    }
    {
        /* the vmap chunk's fields, on a grid split at a UV seam (CONN, PERM
         * and ANCH hold coded streams only: the sweeps above reach them) */
        static const uint32_t vmap_u32[] = {0, 4, 8, 12};
        static const uint32_t vmap_f64[] = {16, 24, 32, 40};
        uint32_t G = 7 * 5 + 5, *map = malloc(G * sizeof *map);
        float *uv = malloc((size_t)G * 2 * sizeof *uv);
        dmc_animation *split = vec_seam_animation(7, 5, 6, uv), *welded = NULL;
        dmc_vertex_map_input vm;
        uint8_t *mapped = NULL;
        size_t n;
        assert_int_equal(dmc_weld(split, 0, NULL, &welded, map, &err), DMC_OK);
        vm.vertex_count = G;
        vm.map = map;
        vm.triangles = dmc_animation_triangles(split);
        vm.texcoords = uv;
        vm.uv_bits = 10;
        vm.keep_order = 0;
        dmc_encoder_params_default(&p);
        p.basis_count = 4;
        p.vertex_map = &vm;
        assert_int_equal(dmc_encode(welded, &p, NULL, &mapped, &n, NULL, &err), DMC_OK);
        tried += field_sweep(mapped, n, DMC_TAG_VMAP, vmap_u32, 4, vmap_f64, 4);
        dmc_buffer_free(NULL, mapped);
        dmc_animation_destroy(split);
        dmc_animation_destroy(welded);
        free(map);
        free(uv);
    }
    {
        /* a FAMC chunk's fields: first_frame, the stream header's counts,
         * steps and (in pairs) its exponents and reserved bytes */
        static const uint32_t famc_u32[] = {0, 4, 8, 12, 16, 20, 40, 44, 48};
        static const uint32_t famc_f64[] = {24, 32};
        size_t n;
        uint8_t *fam = encode_famc(a, 10, 0, &n);
        tried += field_sweep(fam, n, DMC_TAG_FAMC, famc_u32, 9, famc_f64, 2);
        tried += field_sweep(fam, n, DMC_TAG_HEAD, head_u32, 10, head_f64, 4);
        dmc_buffer_free(NULL, fam);
    }
    print_message("%d field values in HEAD and SEGM of 3 files, in a PART, a vmap and a FAMC chunk, CRCs fixed: each "
                  "refused or decoded within the bound\n", tried);
    assert_int_equal(tried, 3 * (10 * 8 + 4 * 7 + 5 * 8 + 3 * 7) + 2 * 8 + 4 * 8 + 4 * 7 + (9 * 8 + 2 * 7) +
                                (10 * 8 + 4 * 7));
    dmc_animation_destroy(a);
    dmc_animation_destroy(one);
}

/* Rule 5: a segment that makes the decoder factor pays for it in bytes.
 * Short one-frame segments with a geometry column each (a refactorisation
 * apiece, the costliest bytes a file can hold) come out of the encoder
 * padded to the rule and decode; the same file with the padding stripped,
 * CRCs fixed, is refused before the numeric work. */
static void test_factorisation_paid(void **state)
{
    dmc_animation *a = wave(120, 100, 3);
    dmc_encoder_params p;
    dmc_error err = {0};
    uint8_t *bytes = NULL, *cut;
    size_t n, off = DMC_SIGNATURE_SIZE, w = DMC_SIGNATURE_SIZE, padded = 0;
    test_counter c = {0};
    (void)state;
    dmc_encoder_params_default(&p);
    p.basis_count = 2;
    p.segment_frames = 1;
    p.geometry_columns = 1;
    p.k = -8;
    assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &n, NULL, &err), DMC_OK);
    assert_int_equal(decode_counted(bytes, n, &c), DMC_OK);
    /* strip the zero bytes that end each SEGM and PART (the range coder reads zeros
     * past the end, so the stream decodes the same) */
    cut = malloc(n);
    memcpy(cut, bytes, DMC_SIGNATURE_SIZE);
    while (off + 12 <= n) {
        uint32_t len = dmc_load_le32(bytes + off + 4), keep = len;
        uint32_t tag = dmc_load_le32(bytes + off);
        if (tag == DMC_TAG_SEGM || tag == DMC_TAG_PART)
            while (keep > (tag == DMC_TAG_SEGM ? DMC_SEGM_FIXED_SIZE : DMC_PART_FIXED_SIZE) &&
                   bytes[off + 8 + keep - 1] == 0)
                keep--;
        padded += len - keep;
        memcpy(cut + w, bytes + off, 8 + (size_t)keep);
        dmc_store_le32(cut + w + 4, keep);
        w += 12 + (size_t)keep;
        off += 12 + (size_t)len;
    }
    fix_crcs(cut, w);
    print_message("3 one-frame segments with a geometry column: %zu bytes, %zu of them padding\n", n, padded);
    assert_true(padded > n / 2); /* the padding is most of such a file */
    memset(&c, 0, sizeof c);
    assert_int_equal(decode_counted(cut, w, &c), DMC_ERROR_FORMAT);
    free(cut);
    dmc_buffer_free(NULL, bytes);
    dmc_animation_destroy(a);
}

/* ---- headers that claim more than their bytes hold -------------------------------------------- */

/* Rewrites a HEAD field (u32 at `offset` of the payload) and its CRC. */
static void set_head_u32(uint8_t *file, size_t offset, uint32_t value)
{
    uint8_t *chunk = file + DMC_SIGNATURE_SIZE; /* HEAD is the first chunk */
    uint32_t len = dmc_load_le32(chunk + 4);
    dmc_store_le32(chunk + 8 + offset, value);
    dmc_store_le32(chunk + 8 + len, dmc_crc32(0, chunk, 8 + (size_t)len));
}

static void test_claims_refused_before_allocating(void **state)
{
    dmc_animation *a = wave(10, 8, 12);
    struct { size_t offset; uint32_t value; const char *what; } claims[] = {
        {4, 1u << 27, "2^27 triangles"},
        {0, 1u << 26, "2^26 vertices"},
        {12, 12, "12 segments"},
        {8, 1u << 24, "2^24 frames"},
        {20, 80, "80 anchors"},
    };
    uint8_t *bytes, *copy;
    size_t n, k;
    (void)state;
    bytes = encode(a, 6, 0, 0, &n);
    copy = malloc(n);
    for (k = 0; k < sizeof claims / sizeof *claims; k++) {
        test_counter c = {0};
        dmc_status st;
        memcpy(copy, bytes, n);
        set_head_u32(copy, claims[k].offset, claims[k].value);
        st = decode_counted(copy, n, &c);
        print_message("%s: %s, peak %zu bytes\n", claims[k].what, dmc_status_string(st), c.peak);
        assert_true(allowed(st));
        assert_int_equal(c.current, 0);
        assert_true(c.peak < ((size_t)1 << 20)); /* a megabyte at most for a 1 KB file */
    }
    free(copy);
    dmc_buffer_free(NULL, bytes);
    dmc_animation_destroy(a);
}

/* ---- the caller's memory cap --------------------------------------------------------------- */

/* Streams the whole file through a decoder capped at limit (0: none), every
 * segment kept; *peak: the most the decoder held by its own count. */
static dmc_status decode_capped(const uint8_t *data, size_t n, uint64_t limit, test_counter *c, uint64_t *peak,
                                dmc_error *err)
{
    dmc_allocator al = {test_count_alloc, test_count_free, c};
    dmc_decoder *d = NULL;
    dmc_event ev = {DMC_EVENT_NEED_DATA, 0};
    dmc_status st;
    assert_int_equal(dmc_decoder_create(&al, &d, err), DMC_OK);
    assert_int_equal(dmc_decoder_set_memory_limit(d, limit, err), DMC_OK);
    st = dmc_decoder_push(d, data, n, err);
    dmc_decoder_finish(d);
    while (st == DMC_OK && ev.type != DMC_EVENT_END)
        st = dmc_decoder_next(d, &ev, err);
    if (st != DMC_OK) { /* the error sticks */
        dmc_error again = {0};
        assert_int_equal(dmc_decoder_next(d, &ev, &again), st);
        assert_string_equal(again.message, err->message);
    }
    dmc_decoder_memory(d, NULL, peak);
    dmc_decoder_destroy(d);
    assert_int_equal(c->current, 0);
    return st;
}

/* The file with its CONN chunk padded by `padding` bytes `fill` (zeros are
 * legal: a decoder ignores bytes after the coded stream) and HEAD claiming
 * per_byte (n + 16) triangles for the chunk's n bytes. CRCs fixed. */
static uint8_t *lying_triangle_count_fill(const uint8_t *bytes, size_t n, size_t padding, uint32_t per_byte,
                                          uint8_t fill, size_t *out_n)
{
    uint8_t *out = malloc(n + padding);
    size_t off = DMC_SIGNATURE_SIZE, w = DMC_SIGNATURE_SIZE;
    size_t conn = chunk_offset(bytes, n, DMC_TAG_CONN);
    uint64_t claim = per_byte * ((uint64_t)dmc_load_le32(bytes + conn + 4) + padding + 16);
    memcpy(out, bytes, DMC_SIGNATURE_SIZE);
    while (off + 12 <= n) {
        uint32_t len = dmc_load_le32(bytes + off + 4), add = 0;
        uint8_t *chunk = out + w;
        memcpy(chunk, bytes + off, 8 + (size_t)len);
        if (dmc_load_le32(bytes + off) == DMC_TAG_CONN) {
            add = (uint32_t)padding;
            memset(chunk + 8 + len, fill, padding);
        }
        dmc_store_le32(chunk + 4, len + add);
        if (dmc_load_le32(bytes + off) == DMC_TAG_HEAD)
            dmc_store_le32(chunk + 8 + 4, (uint32_t)(claim < DMC_MAX_TRIANGLES ? claim : DMC_MAX_TRIANGLES));
        dmc_store_le32(chunk + 8 + len + add, dmc_crc32(0, chunk, 8 + (size_t)len + add));
        w += 12 + (size_t)len + add;
        off += 12 + (size_t)len;
    }
    *out_n = w;
    return out;
}

static uint8_t *lying_triangle_count(const uint8_t *bytes, size_t n, size_t padding, uint32_t per_byte,
                                     size_t *out_n)
{
    return lying_triangle_count_fill(bytes, n, padding, per_byte, 0, out_n);
}

/* ---- memory grows with the triangles decoded ------------------------------------------------ */

/* The connectivity decoder alone on CONN payload p (n bytes) claiming V
 * vertices and T triangles, its allocations counted (the triangle list it
 * returns included): *done is the triangles decoded, from the error
 * message when it fails. */
static dmc_status conn_counted(const uint8_t *p, size_t n, uint32_t V, uint32_t T, test_counter *c,
                               uint32_t *done)
{
    dmc_allocator user = {test_count_alloc, test_count_free, c};
    dmc_alloc al;
    dmc_error err = {0};
    uint32_t *tris = NULL, claimed = 0;
    dmc_status st;
    dmc_alloc_init(&al, &user);
    st = dmc_connectivity_decode(&al, p, n, V, T, &tris, NULL, &err);
    *done = T;
    if (st != DMC_OK) {
        const char *at = strstr(err.message, "(after ");
        assert_int_equal(st, DMC_ERROR_FORMAT);
        assert_null(tris);
        assert_non_null(at);
        assert_int_equal(sscanf(at, "(after %u of %u triangles)", done, &claimed), 2);
        assert_int_equal(claimed, T);
    }
    dmc_free(&al, tris);
    assert_int_equal(c->current, 0);
    return st;
}

/* FORMAT.md "Limits": the connectivity decoder's state and its triangle
 * list (12 bytes a triangle), t triangles and v vertices decoded, its
 * tables at least GROW_MIN (1024) entries each. */
static size_t conn_state_bound(uint32_t t, uint32_t v)
{
    return 312 * (size_t)t + 60 * (size_t)v + 200 * 1024;
}

/* A header whose triangle count lies costs memory for the triangles the
 * bytes make, not for the count: a 23,562-triangle grid's file with CONN
 * padded by 64 KB and HEAD claiming the most rule 1 allows (64 a byte, 4.2
 * million; the decoder used to size its state for them, about 108 bytes
 * each, before decoding one). Padded with 0xFF bytes, the stream fails a
 * few thousand triangles after the real ones: the connectivity decoder
 * then holds no more than for the honest file and its doubling slack,
 * within the bound above and under a byte a claimed triangle (its
 * triangle list grows as the triangles decode too); the whole decode adds
 * only the input. Zero padding is a valid stream of
 * degenerate triangles (each costs about a tenth of a bit, less than rule
 * 1's 1/64 byte): those the decoder really decodes, every claimed one, and
 * its state stays within the bound for them. */
static void test_memory_grows_with_decoded(void **state)
{
    dmc_animation *a = wave(120, 100, 3);
    const uint32_t V = 120 * 100, T = 2 * 119 * 99;
    uint8_t *bytes, *lie, *zero;
    size_t n, lie_n, zero_n, conn, lie_conn, zero_conn;
    uint32_t claimed, done;
    test_counter honest = {0}, c = {0}, whole = {0};
    (void)state;
    bytes = encode(a, 2, 0, 0, &n);
    conn = chunk_offset(bytes, n, DMC_TAG_CONN);
    /* the honest file's connectivity: all its triangles, the state for them */
    assert_int_equal(conn_counted(bytes + conn + 8, dmc_load_le32(bytes + conn + 4), V, T, &honest, &done),
                     DMC_OK);
    assert_true(honest.peak <= conn_state_bound(T, V));
    assert_true(honest.peak >= 60 * (size_t)T); /* not vacuous: about 75 bytes a triangle */
    {
        /* every allocation, growth included, failing in turn: a clean DMC_ERROR_OUT_OF_MEMORY */
        uint32_t *tris = NULL;
        long k;
        assert_true(honest.allocs > 20); /* it grew */
        for (k = 1; k <= honest.allocs; k++) {
            test_counter f = {0};
            dmc_allocator user = {test_count_alloc, test_count_free, &f};
            dmc_alloc al;
            dmc_error err = {0};
            dmc_alloc_init(&al, &user);
            f.fail_at = k;
            assert_int_equal(dmc_connectivity_decode(&al, bytes + conn + 8, dmc_load_le32(bytes + conn + 4), V, T,
                                                     &tris, NULL, &err),
                             DMC_ERROR_OUT_OF_MEMORY);
            assert_null(tris);
            assert_int_equal(f.current, 0);
            assert_int_equal(f.allocs, f.frees);
        }
    }

    lie = lying_triangle_count_fill(bytes, n, 65536, DMC_CONN_TRIANGLES_PER_BYTE, 0xFF, &lie_n);
    lie_conn = chunk_offset(lie, lie_n, DMC_TAG_CONN);
    claimed = dmc_load_le32(lie + DMC_SIGNATURE_SIZE + 8 + 4);
    assert_int_equal(claimed, DMC_CONN_TRIANGLES_PER_BYTE * (dmc_load_le32(lie + lie_conn + 4) + 16));
    assert_true(claimed > 4000000);
    assert_int_equal(conn_counted(lie + lie_conn + 8, dmc_load_le32(lie + lie_conn + 4), V, claimed, &c, &done),
                     DMC_ERROR_FORMAT);
    assert_true(done >= T && done <= T + 4096); /* the real triangles, then a few from the 0xFF bytes */
    assert_true(c.peak <= conn_state_bound(done, V));
    assert_true(c.peak <= 2 * honest.peak);  /* doubling past the honest T: at most twice its state */
    assert_true(c.peak < (size_t)claimed);   /* under a byte a claimed triangle (it was 108) */
    /* the whole decode: the input, the caller's triangle list for the claim, the state for what decoded */
    assert_int_equal(decode_counted(lie, lie_n, &whole), DMC_ERROR_FORMAT);
    assert_int_equal(whole.current, 0);
    assert_true(whole.peak <= 3 * lie_n + c.peak + 4096);
    print_message("connectivity: honest %zu B for %u triangles; 0xFF padding %zu B after %u of %u claimed; whole "
                  "decode %zu B\n",
                  (size_t)honest.peak, T, (size_t)c.peak, done, claimed, (size_t)whole.peak);

    /* zero padding: 285,760 degenerate triangles that really decode */
    zero = lying_triangle_count_fill(bytes, n, 4096, DMC_CONN_TRIANGLES_PER_BYTE, 0, &zero_n);
    zero_conn = chunk_offset(zero, zero_n, DMC_TAG_CONN);
    claimed = dmc_load_le32(zero + DMC_SIGNATURE_SIZE + 8 + 4);
    memset(&c, 0, sizeof c);
    assert_int_equal(conn_counted(zero + zero_conn + 8, dmc_load_le32(zero + zero_conn + 4), V, claimed, &c, &done),
                     DMC_OK);
    assert_true(c.peak <= conn_state_bound(claimed, V));
    print_message("connectivity: zero padding %zu B for %u triangles\n", (size_t)c.peak, claimed);
    free(zero);
    free(lie);
    dmc_buffer_free(NULL, bytes);
    dmc_animation_destroy(a);
}

/* A mesh whose vertices mostly belong to no triangle is valid, and each
 * such vertex is a component of its own that needs an anchor. The worst
 * such file has all positions equal, so that its values cost next to
 * nothing and only CONN's padding pays for the vertices (rule 1: one a
 * byte): one triangle, 16,381 unused vertices, 2 frames. Its decode,
 * output included, peaks at 177 bytes a byte, less than honest files do
 * (default encodes: chickenCrossing 193, pdance 351). Format 2.0 allowed 8 unused vertices a byte, and this file peaked
 * at 1,277 bytes a byte; V = 2^k vertices, no triangles and B = 1 took 70
 * KB a byte before rule 1 held them at all. */
static void test_unused_vertices_paid(void **state)
{
    const uint32_t V = 16384, F = 2, tri[3] = {0, 1, 2};
    dmc_animation *a = NULL;
    dmc_error err = {0};
    test_counter c = {0};
    uint8_t *bytes;
    size_t n;
    uint32_t i, f;
    (void)state;
    assert_int_equal(dmc_animation_create(V, F, NULL, &a, &err), DMC_OK);
    for (f = 0; f < F; f++)
        for (i = 0; i < V; i++) {
            float *q = dmc_animation_positions(a) + ((size_t)f * V + i) * 3;
            q[0] = (float)(i == 1);
            q[1] = (float)(i == 2);
            q[2] = (float)f * 0.1f;
        }
    assert_int_equal(dmc_animation_set_triangles(a, tri, 1, &err), DMC_OK);
    bytes = encode(a, 1, 0, 0, &n);
    /* CONN's padding pays for the unused vertices; next to it the rest is small */
    assert_true(n >= (V - 3) / DMC_CONN_UNUSED_PER_BYTE && n <= (V - 3) / DMC_CONN_UNUSED_PER_BYTE + 512);
    assert_int_equal(decode_counted(bytes, n, &c), DMC_OK);
    assert_int_equal(c.current, 0);
    print_message("%u vertices, %u of them unused: %zu bytes, decode peak %zu B (%.1f a byte)\n", V, V - 3, n,
                  (size_t)c.peak, (double)c.peak / (double)n);
    assert_true(c.peak >= 12 * (size_t)V * F); /* not vacuous: the output alone */
    assert_true(c.peak <= 185 * n);
    dmc_buffer_free(NULL, bytes);
    dmc_animation_destroy(a);
}

static void test_memory_limit(void **state)
{
    dmc_animation *a = wave(40, 30, 24);
    uint8_t *bytes, *bomb;
    size_t n, bomb_n;
    uint64_t peak, capped_peak;
    test_counter c = {0};
    dmc_error err = {0};
    dmc_decoder *d = NULL;
    dmc_status st;
    (void)state;
    bytes = encode(a, 8, 0, 0, &n);
    /* what the file needs, by the decoder's count and by the allocator's */
    assert_int_equal(decode_capped(bytes, n, 0, &c, &peak, &err), DMC_OK);
    assert_true(peak > n);
    assert_true(c.peak >= peak && c.peak <= peak + 1024); /* + the decoder object */
    /* exactly that much is enough; a byte less is refused, holding no more than the cap */
    memset(&c, 0, sizeof c);
    assert_int_equal(decode_capped(bytes, n, peak, &c, &capped_peak, &err), DMC_OK);
    assert_true(capped_peak == peak);
    memset(&c, 0, sizeof c);
    assert_int_equal(decode_capped(bytes, n, peak - 1, &c, &capped_peak, &err), DMC_ERROR_TOO_LARGE);
    assert_non_null(strstr(err.message, "needs more than the memory limit of"));
    assert_true(capped_peak <= peak - 1);
    assert_true(c.peak <= peak - 1 + 1024);
    /* the cap is set before the bytes come */
    assert_int_equal(dmc_decoder_create(NULL, &d, &err), DMC_OK);
    assert_int_equal(dmc_decoder_push(d, bytes, 16, &err), DMC_OK);
    assert_int_equal(dmc_decoder_set_memory_limit(d, 1u << 20, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "before the first dmc_decoder_push"));
    dmc_decoder_destroy(d);
    /* Rule 1 lets a CONN chunk of n bytes claim 64 (n + 16) triangles, so
     * 64 KB of padding pays for 4.2 million (about 1 GB of connectivity
     * state uncapped); under a 16 MB cap that is refused within the cap.
     * A claim of 2048 (n + 16), which the rule allowed before, is refused
     * before anything is allocated for it. */
    bomb = lying_triangle_count(bytes, n, 65536, 2048, &bomb_n);
    memset(&c, 0, sizeof c);
    assert_int_equal(decode_capped(bomb, bomb_n, 0, &c, &capped_peak, &err), DMC_ERROR_FORMAT);
    assert_non_null(strstr(err.message, "triangles need at least"));
    assert_true(c.peak < 2 * bomb_n + 4096);
    free(bomb);
    bomb = lying_triangle_count(bytes, n, 65536, 64, &bomb_n);
    memset(&c, 0, sizeof c);
    st = decode_capped(bomb, bomb_n, 16u << 20, &c, &capped_peak, &err);
    print_message("%zu-byte file claiming the most triangles its CONN pays for: %s\n", bomb_n, err.message);
    assert_int_equal(st, DMC_ERROR_TOO_LARGE);
    assert_non_null(strstr(err.message, "triangles"));
    assert_true(c.peak <= (16u << 20) + 1024);
    free(bomb);
    dmc_buffer_free(NULL, bytes);
    dmc_animation_destroy(a);
}

/* ---- allocation failures ----------------------------------------------------------------------- */

static void test_out_of_memory_everywhere(void **state)
{
    dmc_animation *a = wave(9, 7, 14);
    uint8_t *bytes;
    size_t n;
    long k, total;
    test_counter probe = {0};
    (void)state;
    bytes = encode(a, 5, 6, 1, &n);
    assert_int_equal(decode_counted(bytes, n, &probe), DMC_OK);
    total = probe.allocs;
    for (k = 1; k <= total; k++) {
        test_counter c = {0};
        c.fail_at = k;
        assert_int_equal(decode_counted(bytes, n, &c), DMC_ERROR_OUT_OF_MEMORY);
        assert_int_equal(c.current, 0);
        assert_int_equal(c.allocs, c.frees);
    }
    /* the encoder too (LAPACK's and CHOLMOD's own workspace aside) */
    probe.allocs = 0;
    {
        dmc_allocator al = {test_count_alloc, test_count_free, &probe};
        uint8_t *out = NULL;
        size_t size = 0;
        dmc_encoder_params p;
        dmc_encoder_params_default(&p);
        p.basis_count = 5;
        p.keep_order = 1;
        assert_int_equal(dmc_encode(a, &p, &al, &out, &size, NULL, NULL), DMC_OK);
        dmc_buffer_free(&al, out);
        total = probe.allocs;
        for (k = 1; k <= total; k++) {
            test_counter c = {0};
            dmc_allocator al2 = {test_count_alloc, test_count_free, &c};
            dmc_status st;
            c.fail_at = k;
            out = NULL;
            st = dmc_encode(a, &p, &al2, &out, &size, NULL, NULL);
            assert_int_equal(st, DMC_ERROR_OUT_OF_MEMORY);
            assert_null(out);
            assert_int_equal(c.current, 0);
        }
        print_message("decoder and encoder: every one of their allocations failed in turn, no leak\n");
    }
    dmc_buffer_free(NULL, bytes);
    dmc_animation_destroy(a);
}

/* ---- odd encoder inputs ----------------------------------------------------------------------- */

static void round_trip(dmc_animation *a, double tolerance)
{
    dmc_animation *b = NULL;
    dmc_error err = {0};
    uint8_t *bytes;
    size_t n, i, count;
    {
        dmc_encoder_params p;
        dmc_encoder_params_default(&p);
        p.basis_count = 4;
        p.keep_order = 1;
        p.k = 14; /* fine steps: the tolerance below is about the coding, not the step */
        assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &n, NULL, &err), DMC_OK);
    }
    assert_int_equal(dmc_decode(bytes, n, NULL, &b, &err), DMC_OK);
    count = (size_t)dmc_animation_vertex_count(a) * dmc_animation_frame_count(a) * 3;
    for (i = 0; i < count; i++)
        assert_true(fabs((double)dmc_animation_positions_const(a)[i] - dmc_animation_positions_const(b)[i]) <= tolerance);
    dmc_animation_destroy(b);
    dmc_buffer_free(NULL, bytes);
}

static void test_odd_encoder_inputs(void **state)
{
    dmc_animation *a = NULL;
    dmc_error err = {0};
    const uint32_t degenerate[3] = {0, 0, 0}, tri[3] = {0, 1, 2};
    uint32_t i;
    (void)state;
    /* one vertex, one degenerate triangle, three frames */
    assert_int_equal(dmc_animation_create(1, 3, NULL, &a, &err), DMC_OK);
    for (i = 0; i < 9; i++)
        dmc_animation_positions(a)[i] = (float)i;
    assert_int_equal(dmc_animation_set_triangles(a, degenerate, 1, &err), DMC_OK);
    round_trip(a, 1e-3);
    dmc_animation_destroy(a);
    /* every vertex at the same point, moving: edge length 0 */
    assert_int_equal(dmc_animation_create(3, 4, NULL, &a, &err), DMC_OK);
    for (i = 0; i < 36; i++)
        dmc_animation_positions(a)[i] = (float)(i / 9);
    assert_int_equal(dmc_animation_set_triangles(a, tri, 1, &err), DMC_OK);
    round_trip(a, 1e-3);
    dmc_animation_destroy(a);
    /* zero frames cannot be made */
    assert_int_equal(dmc_animation_create(3, 0, NULL, &a, &err), DMC_ERROR_INVALID_ARGUMENT);
    /* a vertex of very high valence is refused with a message, not a huge factor */
    {
        uint32_t fan = 3000, *t = malloc(3 * (size_t)fan * sizeof *t);
        uint8_t *bytes = NULL;
        size_t n = 0;
        dmc_encoder_params p;
        assert_int_equal(dmc_animation_create(fan + 2, 2, NULL, &a, &err), DMC_OK);
        for (i = 0; i < (fan + 2) * 6; i++)
            dmc_animation_positions(a)[i] = (float)sin(0.37 * i);
        for (i = 0; i < fan; i++) {
            t[3 * i] = 0;
            t[3 * i + 1] = 1 + i;
            t[3 * i + 2] = 2 + i;
        }
        assert_int_equal(dmc_animation_set_triangles(a, t, fan, &err), DMC_OK);
        dmc_encoder_params_default(&p);
        p.basis_count = 2;
        assert_int_equal(dmc_encode(a, &p, NULL, &bytes, &n, NULL, &err), DMC_ERROR_TOO_LARGE);
        print_message("valence 3000: %s\n", err.message);
        assert_non_null(strstr(err.message, "valence"));
        free(t);
        dmc_animation_destroy(a);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_corruption_sweep),
        cmocka_unit_test(test_corruption_sweep_real),
        cmocka_unit_test(test_field_sweep),
        cmocka_unit_test(test_factorisation_paid),
        cmocka_unit_test(test_claims_refused_before_allocating),
        cmocka_unit_test(test_memory_grows_with_decoded),
        cmocka_unit_test(test_unused_vertices_paid),
        cmocka_unit_test(test_memory_limit),
        cmocka_unit_test(test_out_of_memory_everywhere),
        cmocka_unit_test(test_odd_encoder_inputs),
    };
    return cmocka_run_group_tests_name("hostile", tests, NULL, NULL);
}
