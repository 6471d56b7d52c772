/*
 * animation.c - the in-memory animation: positions, triangles, timing.
 */
#include "internal.h"

#include <math.h>

dmc_status dmc_check_counts(uint32_t vertex_count, uint32_t frame_count,
                            const char *what, dmc_error *err)
{
    if (!what)
        what = "input";
    if (vertex_count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: zero vertices", what);
    if (frame_count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: zero frames", what);
    if (vertex_count > DMC_MAX_VERTICES)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "%s: %u vertices exceed the limit of %u",
                        what, vertex_count, DMC_MAX_VERTICES);
    if (frame_count > DMC_MAX_FRAMES)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "%s: %u frames exceed the limit of %u",
                        what, frame_count, DMC_MAX_FRAMES);
    if ((uint64_t)vertex_count * frame_count > DMC_MAX_POSITIONS)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE,
                        "%s: %u vertices x %u frames exceed the limit of %llu positions",
                        what, vertex_count, frame_count, (unsigned long long)DMC_MAX_POSITIONS);
    return DMC_OK;
}

dmc_status dmc_animation_create(uint32_t vertex_count, uint32_t frame_count,
                                const dmc_allocator *allocator,
                                dmc_animation **out, dmc_error *err)
{
    dmc_alloc alloc;
    dmc_animation *anim;
    dmc_status st;
    size_t count;

    if (!out)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_animation_create: out is NULL");
    *out = NULL;
    if (vertex_count == 0 || frame_count == 0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "dmc_animation_create: %u vertices, %u frames: both must be > 0",
                        vertex_count, frame_count);
    st = dmc_check_counts(vertex_count, frame_count, "dmc_animation_create", err);
    if (st != DMC_OK)
        return st;
    if (!dmc_mul_size((size_t)vertex_count * frame_count, 3, &count))
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "dmc_animation_create: size overflows");

    dmc_alloc_init(&alloc, allocator);
    anim = dmc_alloc_zeroed(&alloc, 1, sizeof *anim);
    if (!anim)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for an animation");
    anim->alloc = alloc;
    anim->vertex_count = vertex_count;
    anim->frame_count = frame_count;
    anim->positions = dmc_alloc_zeroed(&alloc, count, sizeof(float));
    if (!anim->positions) {
        dmc_free(&alloc, anim);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY,
                        "out of memory for %u vertices x %u frames", vertex_count, frame_count);
    }
    anim->timing.fps = 30.0;
    anim->timing.start_frame = 0.0;
    anim->timing.sampling = 1.0;
    *out = anim;
    return DMC_OK;
}

void dmc_animation_destroy(dmc_animation *anim)
{
    dmc_alloc alloc;
    if (!anim)
        return;
    alloc = anim->alloc;
    dmc_free(&alloc, anim->positions);
    dmc_free(&alloc, anim->triangles);
    dmc_free(&alloc, anim);
}

uint32_t dmc_animation_vertex_count(const dmc_animation *anim) { return anim ? anim->vertex_count : 0; }
uint32_t dmc_animation_frame_count(const dmc_animation *anim) { return anim ? anim->frame_count : 0; }
uint32_t dmc_animation_triangle_count(const dmc_animation *anim) { return anim ? anim->triangle_count : 0; }
float *dmc_animation_positions(dmc_animation *anim) { return anim ? anim->positions : NULL; }
const float *dmc_animation_positions_const(const dmc_animation *anim) { return anim ? anim->positions : NULL; }
const uint32_t *dmc_animation_triangles(const dmc_animation *anim) { return anim ? anim->triangles : NULL; }

dmc_status dmc_animation_set_triangles(dmc_animation *anim, const uint32_t *triangles,
                                       uint32_t triangle_count, dmc_error *err)
{
    uint32_t *copy;
    size_t i, n;

    if (!anim || (triangle_count && !triangles))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_animation_set_triangles: NULL argument");
    if (triangle_count > DMC_MAX_TRIANGLES)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "%u triangles exceed the limit of %u",
                        triangle_count, DMC_MAX_TRIANGLES);
    n = (size_t)triangle_count * 3;
    for (i = 0; i < n; i++)
        if (triangles[i] >= anim->vertex_count)
            return dmc_fail(err, DMC_ERROR_BAD_DATA,
                            "triangle %zu uses vertex index %u, but there are only %u vertices",
                            i / 3, triangles[i], anim->vertex_count);
    copy = NULL;
    if (triangle_count) {
        copy = dmc_alloc_array(&anim->alloc, n, sizeof *copy);
        if (!copy)
            return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u triangles", triangle_count);
        memcpy(copy, triangles, n * sizeof *copy);
    }
    dmc_free(&anim->alloc, anim->triangles);
    anim->triangles = copy;
    anim->triangle_count = triangle_count;
    return DMC_OK;
}

dmc_timing dmc_animation_timing(const dmc_animation *anim)
{
    dmc_timing none = {30.0, 0.0, 1.0};
    return anim ? anim->timing : none;
}

dmc_status dmc_animation_set_timing(dmc_animation *anim, dmc_timing t, dmc_error *err)
{
    if (!anim)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_animation_set_timing: NULL animation");
    if (!isfinite(t.fps) || !isfinite(t.start_frame) || !isfinite(t.sampling) ||
        t.fps <= 0.0 || t.sampling <= 0.0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "timing fps %g, start frame %g, sampling %g: fps and sampling must be finite and > 0",
                        t.fps, t.start_frame, t.sampling);
    anim->timing = t;
    return DMC_OK;
}

dmc_status dmc_animation_check_finite(const dmc_animation *anim, dmc_error *err)
{
    size_t i, n;
    if (!anim)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_animation_check_finite: NULL animation");
    n = (size_t)anim->vertex_count * anim->frame_count * 3;
    for (i = 0; i < n; i++) {
        if (!isfinite(anim->positions[i])) {
            size_t v = i / 3;
            return dmc_fail(err, DMC_ERROR_BAD_DATA,
                            "frame %zu, vertex %zu, %c coordinate is %s",
                            v / anim->vertex_count, v % anim->vertex_count, "xyz"[i % 3],
                            isnan(anim->positions[i]) ? "NaN" : "infinite");
        }
    }
    return DMC_OK;
}

dmc_status dmc_animation_take_connectivity(dmc_animation *anim, const dmc_animation *mesh,
                                           dmc_error *err)
{
    if (!anim || !mesh)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_animation_take_connectivity: NULL argument");
    if (mesh->triangle_count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "the mesh has no triangles");
    if (mesh->vertex_count != anim->vertex_count)
        return dmc_fail(err, DMC_ERROR_MISMATCH,
                        "the mesh has %u vertices but the animation has %u",
                        mesh->vertex_count, anim->vertex_count);
    return dmc_animation_set_triangles(anim, mesh->triangles, mesh->triangle_count, err);
}
