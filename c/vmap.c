/*
 * vmap.c - decoding the optional vmap chunk (vmap.h, docs/FORMAT.md).
 * Hostile input: counts are checked against the payload's length before
 * anything is allocated, every decoded value against its range.
 */
#include "container.h"
#include "vmap.h"

#include <math.h>
#include <stdio.h>

#define VALUES_PER_BYTE 2048u /* as decoder.c: a decision costs more than 1/190 bit */

void dmc_vmap_members(const uint32_t *source, uint32_t G, uint32_t V, uint32_t *offsets, uint32_t *members)
{
    uint32_t g, v;
    for (v = 0; v <= V; v++)
        offsets[v] = 0;
    for (g = 0; g < G; g++)
        offsets[source[g] + 1]++;
    for (v = 0; v < V; v++)
        offsets[v + 1] += offsets[v];
    /* offsets[v] is used as a cursor, then restored */
    for (g = 0; g < G; g++)
        members[offsets[source[g]]++] = g;
    for (v = V; v > 0; v--)
        offsets[v] = offsets[v - 1];
    offsets[0] = 0;
}

void dmc_vmap_free(const dmc_alloc *alloc, dmc_vmap *m)
{
    dmc_free(alloc, m->source);
    dmc_free(alloc, m->triangles);
    dmc_free(alloc, m->texcoords);
    memset(m, 0, sizeof *m);
}

static dmc_status corrupt(dmc_error *err, const char *what)
{
    return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: %s", what);
}

dmc_status dmc_vmap_decode(const dmc_alloc *alloc, const uint8_t *p, size_t n, uint32_t V, const uint32_t *tris,
                           uint32_t T, dmc_vmap *out, dmc_error *err)
{
    dmc_reader r;
    dmc_rc_decoder rc;
    dmc_int_model ms, mc, mu, mv;
    uint32_t G, flags, bits, reserved, g, *offsets = NULL, *members = NULL;
    double origin[2], step[2];
    size_t coded, c;
    int64_t prev = 0, qu = 0, qv = 0;
    dmc_status st = DMC_OK;
    memset(out, 0, sizeof *out);
    if (n < DMC_VMAP_FIXED_SIZE)
        return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: %zu bytes, shorter than its fixed part", n);
    dmc_reader_init(&r, p, n);
    G = dmc_read_u32(&r);
    flags = dmc_read_u32(&r);
    bits = dmc_read_u32(&r);
    reserved = dmc_read_u32(&r);
    origin[0] = dmc_read_f64(&r);
    origin[1] = dmc_read_f64(&r);
    step[0] = dmc_read_f64(&r);
    step[1] = dmc_read_f64(&r);
    coded = n - DMC_VMAP_FIXED_SIZE;
    if ((flags & ~DMC_VMAP_TEXCOORDS) || reserved)
        return corrupt(err, "reserved flags or field set");
    if (G < V || G > DMC_MAX_VERTICES)
        return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: %u output vertices for %u coded ones (must be %u..%u)", G, V,
                        V, DMC_MAX_VERTICES);
    if (flags & DMC_VMAP_TEXCOORDS) {
        if (bits < 1 || bits > DMC_VMAP_MAX_UV_BITS || !isfinite(origin[0]) || !isfinite(origin[1]) ||
            !isfinite(step[0]) || !isfinite(step[1]) || !(step[0] > 0) || !(step[1] > 0))
            return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: texture coordinate quantisation (%u bits, steps %g %g) is invalid",
                            bits, step[0], step[1]);
    } else if (bits || origin[0] != 0 || origin[1] != 0 || step[0] != 0 || step[1] != 0) {
        return corrupt(err, "quantisation fields set without texture coordinates");
    }
    if ((uint64_t)G * ((flags & DMC_VMAP_TEXCOORDS) ? 3 : 1) > (uint64_t)VALUES_PER_BYTE * (coded + 16))
        return dmc_fail(err, DMC_ERROR_FORMAT, "vmap: %u output vertices cannot fit in %zu bytes", G, coded);
    out->count = G;
    out->source = dmc_alloc_array(alloc, G, sizeof(uint32_t));
    out->triangles = dmc_alloc_array(alloc, (size_t)T * 3 + 1, sizeof(uint32_t));
    offsets = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *offsets);
    members = dmc_alloc_array(alloc, G, sizeof *members);
    if (flags & DMC_VMAP_TEXCOORDS)
        out->texcoords = dmc_alloc_array(alloc, (size_t)G * 2, sizeof(float));
    if (!out->source || !out->triangles || !offsets || !members || ((flags & DMC_VMAP_TEXCOORDS) && !out->texcoords)) {
        st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for a vertex map of %u vertices", G);
        goto done;
    }
    dmc_rc_decoder_init(&rc, p + DMC_VMAP_FIXED_SIZE, coded);
    dmc_int_model_init(&ms);
    dmc_int_model_init(&mc);
    dmc_int_model_init(&mu);
    dmc_int_model_init(&mv);
    /* 1. the source of each output vertex, as differences */
    for (g = 0; g < G && !rc.error; g++) {
        int64_t s = prev + dmc_rc_decode_int(&rc, &ms);
        if (s < 0 || s >= (int64_t)V) {
            st = dmc_fail(err, DMC_ERROR_FORMAT, "vmap: output vertex %u maps to vertex %lld of %u", g, (long long)s, V);
            goto done;
        }
        out->source[g] = (uint32_t)s;
        prev = s;
    }
    if (rc.error) {
        st = corrupt(err, "the coded data ends early");
        goto done;
    }
    dmc_vmap_members(out->source, G, V, offsets, members);
    for (g = 0; g < V; g++)
        if (offsets[g + 1] == offsets[g]) {
            st = dmc_fail(err, DMC_ERROR_FORMAT, "vmap: coded vertex %u has no output vertex", g);
            goto done;
        }
    /* 2. each triangle corner: which of its vertex's output vertices */
    for (c = 0; c < (size_t)T * 3 && !rc.error; c++) {
        uint32_t w = tris[c], count = offsets[w + 1] - offsets[w], i = 0;
        if (count > 1)
            i = dmc_rc_decode_uint(&rc, &mc);
        if (i >= count) {
            st = dmc_fail(err, DMC_ERROR_FORMAT, "vmap: corner %zu chooses output vertex %u of %u", c, i, count);
            goto done;
        }
        out->triangles[c] = members[offsets[w] + i];
    }
    /* 3. texture coordinates, quantised, as differences */
    for (g = 0; (flags & DMC_VMAP_TEXCOORDS) && g < G && !rc.error; g++) {
        qu += dmc_rc_decode_int(&rc, &mu);
        qv += dmc_rc_decode_int(&rc, &mv);
        if (qu < 0 || qv < 0 || qu >> bits || qv >> bits) {
            st = dmc_fail(err, DMC_ERROR_FORMAT, "vmap: texture coordinate %u is outside its %u-bit range", g, bits);
            goto done;
        }
        out->texcoords[2 * (size_t)g] = (float)(origin[0] + (double)qu * step[0]);
        out->texcoords[2 * (size_t)g + 1] = (float)(origin[1] + (double)qv * step[1]);
    }
    if (rc.error)
        st = corrupt(err, "the coded data ends early");
done:
    dmc_free(alloc, offsets);
    dmc_free(alloc, members);
    if (st != DMC_OK)
        dmc_vmap_free(alloc, out);
    return st;
}
