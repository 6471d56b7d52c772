/*
 * gltf_bake.c - baking a glTF clip into per-frame world-space positions
 * (gltf_bake.h), and the public dmc_gltf_* accessors and dmc_gltf_bake.
 *
 * Arithmetic is in double and rounded to float once per position, so the
 * result does not depend on how the hierarchy is traversed.
 */
#include "gltf_bake.h"
#include "dmc_io.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>

/* ---- freeing and checking ------------------------------------------------------ */

void dmc_gltf_scene_free(dmc_gltf_scene *sc)
{
    uint32_t i, j;
    const dmc_alloc *a = &sc->alloc;
    for (i = 0; sc->nodes && i < sc->node_count; i++)
        dmc_free(a, sc->nodes[i].weights);
    for (i = 0; sc->meshes && i < sc->mesh_count; i++) {
        dmc_gltf_mesh *m = &sc->meshes[i];
        for (j = 0; m->primitives && j < m->primitive_count; j++) {
            dmc_gltf_primitive *p = &m->primitives[j];
            dmc_free(a, p->positions);
            dmc_free(a, p->triangles);
            dmc_free(a, p->texcoords);
            dmc_free(a, p->joints);
            dmc_free(a, p->joint_weights);
            dmc_free(a, p->targets);
        }
        dmc_free(a, m->primitives);
        dmc_free(a, m->weights);
    }
    for (i = 0; sc->skins && i < sc->skin_count; i++) {
        dmc_free(a, sc->skins[i].joints);
        dmc_free(a, sc->skins[i].inverse_bind);
    }
    for (i = 0; sc->clips && i < sc->clip_count; i++) {
        dmc_gltf_clip *c = &sc->clips[i];
        for (j = 0; c->samplers && j < c->sampler_count; j++) {
            dmc_free(a, c->samplers[j].times);
            dmc_free(a, c->samplers[j].values);
        }
        dmc_free(a, c->samplers);
        dmc_free(a, c->channels);
        dmc_free(a, c->name);
    }
    dmc_free(a, sc->nodes);
    dmc_free(a, sc->meshes);
    dmc_free(a, sc->skins);
    dmc_free(a, sc->clips);
    dmc_free(a, sc->instances);
    for (i = 0; sc->warnings && i < sc->warning_count; i++)
        dmc_free(a, sc->warnings[i]);
    dmc_free(a, sc->warnings);
    sc->warnings = NULL;
    sc->warning_count = 0;
    sc->nodes = NULL;
    sc->meshes = NULL;
    sc->skins = NULL;
    sc->clips = NULL;
    sc->instances = NULL;
    sc->node_count = sc->mesh_count = sc->skin_count = sc->clip_count = sc->instance_count = 0;
}

static uint32_t mesh_target_count(const dmc_gltf_mesh *m)
{
    return m->primitive_count ? m->primitives[0].target_count : 0;
}

static dmc_status check_nodes(const dmc_gltf_scene *sc, const char *name, dmc_error *err)
{
    uint32_t i, j;
    for (i = 0; i < sc->node_count; i++) {
        const dmc_gltf_node *n = &sc->nodes[i];
        int32_t p = n->parent;
        uint32_t steps = 0;
        if (n->mesh >= (int32_t)sc->mesh_count || n->skin >= (int32_t)sc->skin_count)
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: node %u refers to mesh %d / skin %d, which do not exist",
                            name, i, n->mesh, n->skin);
        while (p >= 0) {
            if ((uint32_t)p >= sc->node_count || ++steps > sc->node_count)
                return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: node %u: its parents form a cycle or are missing",
                                name, i);
            p = sc->nodes[p].parent;
        }
        if (n->mesh >= 0) {
            const dmc_gltf_mesh *m = &sc->meshes[n->mesh];
            int skinned = m->primitive_count && m->primitives[0].influences;
            if (n->weight_count && n->weight_count != mesh_target_count(m))
                return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: node %u has %u weights for %u morph targets", name,
                                i, n->weight_count, mesh_target_count(m));
            if (skinned && n->skin < 0)
                return dmc_fail(err, DMC_ERROR_BAD_DATA,
                                "%s: node %u: mesh %d has JOINTS_0/WEIGHTS_0 but the node has no skin", name, i,
                                n->mesh);
            if (!skinned && n->skin >= 0)
                return dmc_fail(err, DMC_ERROR_BAD_DATA,
                                "%s: node %u has skin %d but its mesh %d has no JOINTS_0/WEIGHTS_0", name, i,
                                n->skin, n->mesh);
            for (j = 0; skinned && j < m->primitive_count; j++) {
                const dmc_gltf_primitive *pr = &m->primitives[j];
                size_t k, count = (size_t)pr->vertex_count * pr->influences;
                for (k = 0; k < count; k++)
                    if (pr->joints[k] >= sc->skins[n->skin].joint_count)
                        return dmc_fail(err, DMC_ERROR_BAD_DATA,
                                        "%s: mesh %d primitive %u: vertex %zu uses joint %u of a skin with %u joints",
                                        name, n->mesh, j, k / pr->influences, pr->joints[k],
                                        sc->skins[n->skin].joint_count);
            }
        }
    }
    for (i = 0; i < sc->skin_count; i++)
        for (j = 0; j < sc->skins[i].joint_count; j++)
            if (sc->skins[i].joints[j] >= sc->node_count)
                return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: skin %u: joint %u is node %u, which does not exist",
                                name, i, j, sc->skins[i].joints[j]);
    return DMC_OK;
}

static dmc_status check_meshes(const dmc_gltf_scene *sc, const char *name, dmc_error *err)
{
    uint32_t i, j;
    for (i = 0; i < sc->mesh_count; i++) {
        const dmc_gltf_mesh *m = &sc->meshes[i];
        for (j = 0; j < m->primitive_count; j++) {
            const dmc_gltf_primitive *p = &m->primitives[j];
            size_t k;
            if (p->target_count != mesh_target_count(m) || p->influences != m->primitives[0].influences)
                return dmc_fail(err, DMC_ERROR_BAD_DATA,
                                "%s: mesh %u: primitive %u has other morph targets or skinning than primitive 0",
                                name, i, j);
            for (k = 0; k < (size_t)p->triangle_count * 3; k++)
                if (p->triangles[k] >= p->vertex_count)
                    return dmc_fail(err, DMC_ERROR_BAD_DATA,
                                    "%s: mesh %u primitive %u: index %u at %zu is beyond its %u vertices", name, i,
                                    j, p->triangles[k], k, p->vertex_count);
        }
        if (m->weight_count && m->weight_count != mesh_target_count(m))
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: mesh %u has %u weights for %u morph targets", name, i,
                            m->weight_count, mesh_target_count(m));
    }
    return DMC_OK;
}

static dmc_status check_clips(const dmc_gltf_scene *sc, const char *name, dmc_error *err)
{
    uint32_t i, j, k;
    for (i = 0; i < sc->clip_count; i++) {
        const dmc_gltf_clip *c = &sc->clips[i];
        for (j = 0; j < c->sampler_count; j++) {
            const dmc_gltf_sampler *s = &c->samplers[j];
            if (s->key_count == 0)
                return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: animation %u sampler %u has no keys", name, i, j);
            for (k = 0; k < s->key_count; k++)
                if (!isfinite(s->times[k]) || (k && s->times[k] < s->times[k - 1]))
                    return dmc_fail(err, DMC_ERROR_BAD_DATA,
                                    "%s: animation %u sampler %u: key time %u (%g) is not finite or decreases", name,
                                    i, j, k, s->times[k]);
        }
        for (j = 0; j < c->channel_count; j++) {
            const dmc_gltf_channel *ch = &c->channels[j];
            uint32_t want;
            if (ch->node >= sc->node_count || ch->sampler >= c->sampler_count || ch->path > DMC_GLTF_WEIGHTS)
                return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: animation %u channel %u targets a missing node or sampler",
                                name, i, j);
            if (ch->path == DMC_GLTF_WEIGHTS) {
                int32_t mesh = sc->nodes[ch->node].mesh;
                if (mesh < 0)
                    return dmc_fail(err, DMC_ERROR_BAD_DATA,
                                    "%s: animation %u channel %u animates the weights of node %u, which has no mesh",
                                    name, i, j, ch->node);
                want = mesh_target_count(&sc->meshes[mesh]);
            } else {
                want = ch->path == DMC_GLTF_ROTATION ? 4 : 3;
            }
            if (c->samplers[ch->sampler].width != want)
                return dmc_fail(err, DMC_ERROR_BAD_DATA,
                                "%s: animation %u channel %u: the sampler gives %u values per key, the target needs %u",
                                name, i, j, c->samplers[ch->sampler].width, want);
        }
    }
    return DMC_OK;
}

dmc_status dmc_gltf_scene_check(dmc_gltf_scene *sc, const char *name, dmc_error *err)
{
    uint64_t verts = 0, tris = 0;
    uint32_t i, j;
    int uv = 1;
    dmc_status st;
    if (!name)
        name = "glTF";
    if (sc->clips_only)
        return DMC_OK; /* names and times: nothing refers to anything */
    if ((st = check_meshes(sc, name, err)) != DMC_OK || (st = check_nodes(sc, name, err)) != DMC_OK ||
        (st = check_clips(sc, name, err)) != DMC_OK)
        return st;
    if (sc->instance_count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: the scene has no mesh node (nothing to animate)", name);
    for (i = 0; i < sc->instance_count; i++) {
        const dmc_gltf_node *n;
        const dmc_gltf_mesh *m;
        if (sc->instances[i] >= sc->node_count || sc->nodes[sc->instances[i]].mesh < 0)
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: mesh instance %u is not a mesh node", name, i);
        n = &sc->nodes[sc->instances[i]];
        m = &sc->meshes[n->mesh];
        for (j = 0; j < m->primitive_count; j++) {
            verts += m->primitives[j].vertex_count;
            tris += m->primitives[j].triangle_count;
            uv = uv && m->primitives[j].texcoords;
        }
    }
    if (verts == 0 || tris == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: the scene's meshes have no triangles", name);
    if (verts > DMC_MAX_VERTICES || tris > DMC_MAX_TRIANGLES)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "%s: %llu vertices, %llu triangles exceed the limits", name,
                        (unsigned long long)verts, (unsigned long long)tris);
    sc->vertex_count = (uint32_t)verts;
    sc->triangle_count = (uint32_t)tris;
    sc->has_texcoords = uv;
    return DMC_OK;
}

/* ---- math ------------------------------------------------------------------------- */

void dmc_mat4_mul(const double *a, const double *b, double *out)
{
    int r, c, k;
    for (c = 0; c < 4; c++)
        for (r = 0; r < 4; r++) {
            double s = 0.0;
            for (k = 0; k < 4; k++)
                s += a[k * 4 + r] * b[c * 4 + k];
            out[c * 4 + r] = s;
        }
}

void dmc_mat4_trs(const double *t, const double *q, const double *s, double *m)
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    double x = n > 0 ? q[0] / n : 0, y = n > 0 ? q[1] / n : 0, z = n > 0 ? q[2] / n : 0, w = n > 0 ? q[3] / n : 1;
    /* columns of R, each scaled by its axis' scale */
    m[0] = (1 - 2 * (y * y + z * z)) * s[0];
    m[1] = (2 * (x * y + z * w)) * s[0];
    m[2] = (2 * (x * z - y * w)) * s[0];
    m[3] = 0;
    m[4] = (2 * (x * y - z * w)) * s[1];
    m[5] = (1 - 2 * (x * x + z * z)) * s[1];
    m[6] = (2 * (y * z + x * w)) * s[1];
    m[7] = 0;
    m[8] = (2 * (x * z + y * w)) * s[2];
    m[9] = (2 * (y * z - x * w)) * s[2];
    m[10] = (1 - 2 * (x * x + y * y)) * s[2];
    m[11] = 0;
    m[12] = t[0];
    m[13] = t[1];
    m[14] = t[2];
    m[15] = 1;
}

static void quat_normalise(double *q)
{
    double n = sqrt(q[0] * q[0] + q[1] * q[1] + q[2] * q[2] + q[3] * q[3]);
    int i;
    if (n > 0)
        for (i = 0; i < 4; i++)
            q[i] /= n;
}

void dmc_quat_slerp(const double *a, const double *b, double u, double *out)
{
    double d = a[0] * b[0] + a[1] * b[1] + a[2] * b[2] + a[3] * b[3], sign = 1.0, wa, wb;
    int i;
    /* q and -q are the same rotation: take the shorter way round */
    if (d < 0) {
        d = -d;
        sign = -1.0;
    }
    if (d > 0.9995) {
        wa = 1.0 - u;
        wb = u;
    } else {
        double th = acos(d), sn = sin(th);
        wa = sin((1.0 - u) * th) / sn;
        wb = sin(u * th) / sn;
    }
    for (i = 0; i < 4; i++)
        out[i] = wa * a[i] + sign * wb * b[i];
    quat_normalise(out);
}

/* The key interval [k, k+1] holding time (t_k <= time < t_{k+1}). */
static uint32_t find_key(const float *times, uint32_t n, double time)
{
    uint32_t lo = 0, hi = n - 1;
    while (hi - lo > 1) {
        uint32_t mid = lo + (hi - lo) / 2;
        if (times[mid] <= time)
            lo = mid;
        else
            hi = mid;
    }
    return lo;
}

void dmc_gltf_sample(const dmc_gltf_sampler *s, double time, int rot, double *out)
{
    uint32_t w = s->width, n = s->key_count, k, i;
    int cubic = s->interpolation == DMC_GLTF_CUBICSPLINE;
    size_t stride = cubic ? 3 * (size_t)w : w, mid = cubic ? w : 0;
    double t0, t1, u;
    if (n == 1 || time <= s->times[0] || time >= s->times[n - 1]) {
        k = (n == 1 || time <= s->times[0]) ? 0 : n - 1;
        for (i = 0; i < w; i++)
            out[i] = s->values[k * stride + mid + i];
        if (rot)
            quat_normalise(out);
        return;
    }
    k = find_key(s->times, n, time);
    t0 = s->times[k];
    t1 = s->times[k + 1];
    u = t1 > t0 ? (time - t0) / (t1 - t0) : 0.0;
    if (s->interpolation == DMC_GLTF_STEP) {
        for (i = 0; i < w; i++)
            out[i] = s->values[k * stride + i];
    } else if (!cubic) {
        const float *a = s->values + k * stride, *b = a + stride;
        if (rot) {
            double qa[4], qb[4];
            for (i = 0; i < 4; i++) {
                qa[i] = a[i];
                qb[i] = b[i];
            }
            /* keys are rotations even when not quite unit length (0.383,
             * 0.924 is 1.0002): interpolate the rotations they stand for */
            quat_normalise(qa);
            quat_normalise(qb);
            dmc_quat_slerp(qa, qb, u, out);
            return;
        }
        for (i = 0; i < w; i++)
            out[i] = a[i] + (b[i] - a[i]) * u;
    } else {
        /* Hermite spline: in-tangent a, value v, out-tangent b per key;
         * tangents are scaled by the interval length (glTF appendix C) */
        const float *k0 = s->values + k * stride, *k1 = k0 + stride;
        double td = t1 - t0, u2 = u * u, u3 = u2 * u;
        double h00 = 2 * u3 - 3 * u2 + 1, h10 = u3 - 2 * u2 + u, h01 = -2 * u3 + 3 * u2, h11 = u3 - u2;
        for (i = 0; i < w; i++)
            out[i] = h00 * k0[w + i] + h10 * td * k0[2 * w + i] + h01 * k1[w + i] + h11 * td * k1[i];
    }
    if (rot)
        quat_normalise(out);
}

/* ---- frame times ------------------------------------------------------------------ */

static int compare_doubles(const void *a, const void *b)
{
    double x = *(const double *)a, y = *(const double *)b;
    return x < y ? -1 : x > y;
}

dmc_status dmc_gltf_frame_times(const dmc_gltf_scene *sc, uint32_t clip, double fps, double **times,
                                uint32_t *count, dmc_error *err)
{
    const dmc_gltf_clip *c;
    double *t;
    uint32_t n = 0, i, j;
    *times = NULL;
    *count = 0;
    if (clip >= sc->clip_count)
        return dmc_fail(err, sc->clip_count ? DMC_ERROR_INVALID_ARGUMENT : DMC_ERROR_BAD_DATA,
                        sc->clip_count ? "clip %u does not exist" : "the file has no animation to bake (clip %u)",
                        clip);
    c = &sc->clips[clip];
    if (fps > 0) {
        /* rounded up, so the end pose is sampled (Fox's Survey ends at
         * 3.4167 s: at 30 fps frames 0 .. 103, the last at 3.4167 s, not
         * 3.4 s); 1e-4 frame of slack: key times are floats (3.4 s is
         * 3.3999999 s, and 1 s x 30 may come out as 30.000001) */
        double frames = ceil(fmax((c->end - c->start) * fps - 1e-4, 0.0)) + 1;
        if (!(frames <= DMC_MAX_FRAMES))
            return dmc_fail(err, DMC_ERROR_TOO_LARGE, "clip %u: %.0f frames at %g fps exceed the limit", clip,
                            frames, fps);
        n = (uint32_t)frames;
        t = dmc_alloc_array(&sc->alloc, n, sizeof *t);
        if (!t)
            return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for %u frame times", n);
        for (i = 0; i < n; i++)
            t[i] = c->start + i / fps;
        if (n > 1)
            t[n - 1] = c->end; /* at most one frame early, never past the end */
    } else {
        uint64_t total = 0;
        for (j = 0; j < c->sampler_count; j++)
            total += c->samplers[j].key_count;
        if (total == 0 || total > DMC_MAX_FRAMES * (uint64_t)16)
            return dmc_fail(err, DMC_ERROR_TOO_LARGE, "clip %u: %llu key times", clip, (unsigned long long)total);
        t = dmc_alloc_array(&sc->alloc, (size_t)total, sizeof *t);
        if (!t)
            return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the key times");
        for (j = 0; j < c->sampler_count; j++)
            for (i = 0; i < c->samplers[j].key_count; i++)
                t[n++] = c->samplers[j].times[i];
        qsort(t, n, sizeof *t, compare_doubles);
        for (i = 1, j = 1; i < n; i++)
            if (t[i] - t[j - 1] > 1e-6)
                t[j++] = t[i];
        n = j;
        if (n > DMC_MAX_FRAMES) {
            dmc_free(&sc->alloc, t);
            return dmc_fail(err, DMC_ERROR_TOO_LARGE, "clip %u: %u key times exceed the frame limit", clip, n);
        }
    }
    *times = t;
    *count = n;
    return DMC_OK;
}

/* ---- baking ----------------------------------------------------------------------- */

static uint32_t max_targets(const dmc_gltf_scene *sc)
{
    uint32_t i, m = 0;
    for (i = 0; i < sc->mesh_count; i++)
        if (mesh_target_count(&sc->meshes[i]) > m)
            m = mesh_target_count(&sc->meshes[i]);
    return m;
}

static size_t joint_total(const dmc_gltf_scene *sc)
{
    size_t n = 0;
    uint32_t i;
    for (i = 0; i < sc->skin_count; i++)
        n += sc->skins[i].joint_count;
    return n;
}

/* Per node: TRS (10), animated-weights flag (1), done flag (1), world
 * matrix (16), weights (max targets); per joint of every skin: 16. */
size_t dmc_gltf_bake_scratch_size(const dmc_gltf_scene *sc)
{
    return (size_t)sc->node_count * (28 + max_targets(sc)) + 16 * joint_total(sc) + 1;
}

typedef struct bake_state {
    const dmc_gltf_scene *sc;
    double *trs, *flags, *world, *weights, *joints;
    uint32_t wstride;
} bake_state;

static const double *world_matrix(bake_state *b, uint32_t n)
{
    double *w = b->world + 16 * (size_t)n;
    if (b->flags[2 * (size_t)n + 1] == 0) {
        const dmc_gltf_node *node = &b->sc->nodes[n];
        double local[16];
        const double *t = b->trs + 10 * (size_t)n;
        if (node->has_matrix)
            memcpy(local, node->matrix, sizeof local);
        else
            dmc_mat4_trs(t, t + 3, t + 7, local);
        /* parent chains were checked to end (no cycles) */
        if (node->parent >= 0)
            dmc_mat4_mul(world_matrix(b, (uint32_t)node->parent), local, w);
        else
            memcpy(w, local, sizeof local);
        b->flags[2 * (size_t)n + 1] = 1;
    }
    return w;
}

static void apply_channels(bake_state *b, const dmc_gltf_clip *c, double time)
{
    uint32_t i;
    for (i = 0; i < c->channel_count; i++) {
        const dmc_gltf_channel *ch = &c->channels[i];
        const dmc_gltf_sampler *s = &c->samplers[ch->sampler];
        double *t = b->trs + 10 * (size_t)ch->node;
        switch (ch->path) {
        case DMC_GLTF_TRANSLATION: dmc_gltf_sample(s, time, 0, t); break;
        case DMC_GLTF_ROTATION: dmc_gltf_sample(s, time, 1, t + 3); break;
        case DMC_GLTF_SCALE: dmc_gltf_sample(s, time, 0, t + 7); break;
        default:
            dmc_gltf_sample(s, time, 0, b->weights + (size_t)b->wstride * ch->node);
            b->flags[2 * (size_t)ch->node] = 1;
            break;
        }
    }
}

/* The morph weights of a mesh node: animated, else the node's, else the
 * mesh's, else zero (glTF 2.0, 3.7.2.2). */
static void node_weights(const bake_state *b, uint32_t n, double *w, uint32_t count)
{
    const dmc_gltf_node *node = &b->sc->nodes[n];
    const dmc_gltf_mesh *m = &b->sc->meshes[node->mesh];
    uint32_t k;
    for (k = 0; k < count; k++)
        w[k] = b->flags[2 * (size_t)n] ? b->weights[(size_t)b->wstride * n + k]
               : node->weight_count   ? node->weights[k]
               : m->weight_count      ? m->weights[k]
                                      : 0.0;
}

static void transform_point(const double *m, const double *p, double *out)
{
    int r;
    for (r = 0; r < 3; r++)
        out[r] = m[r] * p[0] + m[4 + r] * p[1] + m[8 + r] * p[2] + m[12 + r];
}

static void bake_primitive(const bake_state *b, const dmc_gltf_primitive *p, const double *weights,
                           const double *world, const double *joints, float *out)
{
    uint32_t v, k, i;
    for (v = 0; v < p->vertex_count; v++) {
        double base[3], res[3] = {0, 0, 0};
        for (i = 0; i < 3; i++)
            base[i] = p->positions[3 * (size_t)v + i];
        for (k = 0; k < p->target_count; k++)
            if (weights[k] != 0.0)
                for (i = 0; i < 3; i++)
                    base[i] += weights[k] * p->targets[((size_t)k * p->vertex_count + v) * 3 + i];
        if (joints) {
            double sum = 0.0, m[16] = {0};
            const uint32_t *jv = p->joints + (size_t)v * p->influences;
            const float *wv = p->joint_weights + (size_t)v * p->influences;
            for (k = 0; k < p->influences; k++)
                sum += wv[k];
            if (sum > 0) {
                /* the skin matrix: joint matrices blended by the normalised weights */
                for (k = 0; k < p->influences; k++)
                    if (wv[k] != 0.0f)
                        for (i = 0; i < 16; i++)
                            m[i] += (wv[k] / sum) * joints[16 * (size_t)jv[k] + i];
                transform_point(m, base, res);
            } else {
                transform_point(world, base, res); /* unweighted vertex: the node's transform */
            }
        } else {
            transform_point(world, base, res);
        }
        for (i = 0; i < 3; i++)
            out[3 * (size_t)v + i] = (float)res[i];
    }
    (void)b;
}

/* The scratch laid out, the nodes' rest TRS, the clip's channels applied
 * at `time`; world matrices are computed on demand (world_matrix). */
static void bake_setup(const dmc_gltf_scene *sc, uint32_t clip, double time, double *scratch, bake_state *b)
{
    uint32_t n;
    b->sc = sc;
    b->wstride = max_targets(sc);
    b->trs = scratch;
    b->flags = b->trs + 10 * (size_t)sc->node_count;
    b->world = b->flags + 2 * (size_t)sc->node_count;
    b->weights = b->world + 16 * (size_t)sc->node_count;
    b->joints = b->weights + (size_t)b->wstride * sc->node_count;
    for (n = 0; n < sc->node_count; n++) {
        const dmc_gltf_node *node = &sc->nodes[n];
        memcpy(b->trs + 10 * (size_t)n, node->t, 3 * sizeof(double));
        memcpy(b->trs + 10 * (size_t)n + 3, node->r, 4 * sizeof(double));
        memcpy(b->trs + 10 * (size_t)n + 7, node->s, 3 * sizeof(double));
        b->flags[2 * (size_t)n] = b->flags[2 * (size_t)n + 1] = 0;
    }
    if (clip < sc->clip_count)
        apply_channels(b, &sc->clips[clip], time);
}

void dmc_gltf_bake_frame(const dmc_gltf_scene *sc, uint32_t clip, double time, double *scratch, float *out)
{
    bake_state b;
    uint32_t i, j;
    size_t joint_offset = 0;
    double *skin_joints;
    bake_setup(sc, clip, time, scratch, &b);
    /* joint matrices of every skin: joint world matrix x inverse bind matrix */
    for (i = 0; i < sc->skin_count; i++) {
        const dmc_gltf_skin *s = &sc->skins[i];
        for (j = 0; j < s->joint_count; j++)
            dmc_mat4_mul(world_matrix(&b, s->joints[j]), s->inverse_bind + 16 * (size_t)j,
                         b.joints + 16 * (joint_offset + j));
        joint_offset += s->joint_count;
    }
    for (i = 0; i < sc->instance_count; i++) {
        uint32_t node = sc->instances[i];
        const dmc_gltf_mesh *m = &sc->meshes[sc->nodes[node].mesh];
        double w[256], *weights = w;
        uint32_t tc = mesh_target_count(m);
        const double *world = world_matrix(&b, node);
        skin_joints = NULL;
        if (sc->nodes[node].skin >= 0) {
            size_t off = 0;
            int32_t k;
            for (k = 0; k < sc->nodes[node].skin; k++)
                off += sc->skins[k].joint_count;
            skin_joints = b.joints + 16 * off;
        }
        if (tc > 256)
            weights = b.weights + (size_t)b.wstride * node; /* reuse the node's own row */
        node_weights(&b, node, weights, tc);
        for (j = 0; j < m->primitive_count; j++) {
            bake_primitive(&b, &m->primitives[j], weights, world, skin_joints, out);
            out += 3 * (size_t)m->primitives[j].vertex_count;
        }
    }
}

void dmc_gltf_mirrored_instances(const dmc_gltf_scene *sc, uint32_t clip, double time, double *scratch,
                                 uint8_t *mirrored)
{
    bake_state b;
    uint32_t i;
    bake_setup(sc, clip, time, scratch, &b);
    for (i = 0; i < sc->instance_count; i++) {
        /* the node's world matrix, skinned or not: glTF 3.7.2.1 says its
         * determinant sets the winding (and players such as three.js do) */
        const double *m = world_matrix(&b, sc->instances[i]);
        double det = m[0] * (m[5] * m[10] - m[9] * m[6]) - m[4] * (m[1] * m[10] - m[9] * m[2]) +
                     m[8] * (m[1] * m[6] - m[5] * m[2]);
        mirrored[i] = det < 0;
    }
}

/* ---- the public handle ------------------------------------------------------------ */

void dmc_gltf_destroy(dmc_gltf *g)
{
    dmc_alloc a;
    if (!g)
        return;
    a = g->scene.alloc;
    dmc_gltf_scene_free(&g->scene);
    dmc_free(&a, g->texcoords);
    dmc_free(&a, g);
}

uint32_t dmc_gltf_vertex_count(const dmc_gltf *g) { return g ? g->scene.vertex_count : 0; }
uint32_t dmc_gltf_triangle_count(const dmc_gltf *g) { return g ? g->scene.triangle_count : 0; }
const float *dmc_gltf_texcoords(const dmc_gltf *g) { return g ? g->texcoords : NULL; }
uint32_t dmc_gltf_clip_count(const dmc_gltf *g) { return g ? g->scene.clip_count : 0; }
uint32_t dmc_gltf_warning_count(const dmc_gltf *g) { return g ? g->scene.warning_count : 0; }

const char *dmc_gltf_warning(const dmc_gltf *g, uint32_t i)
{
    return g && i < g->scene.warning_count ? g->scene.warnings[i] : NULL;
}

const char *dmc_gltf_clip_name(const dmc_gltf *g, uint32_t clip)
{
    return g && clip < g->scene.clip_count ? g->scene.clips[clip].name : NULL;
}
double dmc_gltf_clip_start(const dmc_gltf *g, uint32_t clip)
{
    return g && clip < g->scene.clip_count ? g->scene.clips[clip].start : 0.0;
}
double dmc_gltf_clip_end(const dmc_gltf *g, uint32_t clip)
{
    return g && clip < g->scene.clip_count ? g->scene.clips[clip].end : 0.0;
}

dmc_status dmc_gltf_find_clip(const dmc_gltf *g, const char *s, uint32_t *clip, dmc_error *err)
{
    uint32_t i;
    char names[300] = "";
    size_t used = 0;
    char *end;
    unsigned long idx;
    if (!g || !s || !clip)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_gltf_find_clip: NULL argument");
    if (g->scene.clip_count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "the file has no animation");
    for (i = 0; i < g->scene.clip_count; i++)
        if (!strcmp(g->scene.clips[i].name, s)) {
            *clip = i;
            return DMC_OK;
        }
    idx = strtoul(s, &end, 10);
    if (*s >= '0' && *s <= '9' && !*end && idx < g->scene.clip_count) {
        *clip = (uint32_t)idx;
        return DMC_OK;
    }
    for (i = 0; i < g->scene.clip_count && used + 40 < sizeof names; i++) {
        int w = snprintf(names + used, sizeof names - used, "%s%u \"%.30s\"", i ? ", " : "", i,
                         g->scene.clips[i].name);
        if (w > 0)
            used += (size_t)w;
    }
    return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "no clip \"%s\"; the clips are %s", s, names);
}

dmc_status dmc_gltf_bake(const dmc_gltf *g, uint32_t clip, double fps, const dmc_allocator *allocator,
                         dmc_animation **out, dmc_error *err)
{
    double *times = NULL, *scratch = NULL;
    uint32_t frames = 0, f, G, t, off = 0;
    dmc_animation *anim = NULL;
    uint32_t *tris = NULL;
    dmc_status st;
    const dmc_gltf_scene *sc;
    if (!out)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_gltf_bake: out is NULL");
    *out = NULL;
    if (!g || !(fps >= 0) || !isfinite(fps))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_gltf_bake: NULL glTF or fps %g", fps);
    sc = &g->scene;
    if (sc->clips_only)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "dmc_gltf_bake: the glTF was opened with DMC_GLTF_CLIPS_ONLY (no meshes read)");
    G = sc->vertex_count;
    st = dmc_gltf_frame_times(sc, clip, fps, &times, &frames, err);
    if (st == DMC_OK)
        st = dmc_animation_create(G, frames, allocator, &anim, err);
    if (st == DMC_OK) {
        scratch = dmc_alloc_array(&sc->alloc, dmc_gltf_bake_scratch_size(sc), sizeof *scratch);
        tris = dmc_alloc_array(&sc->alloc, (size_t)sc->triangle_count * 3, sizeof *tris);
        if (!scratch || !tris)
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for baking");
    }
    if (st == DMC_OK) {
        /* the triangles of every instance, offset by the vertices before
         * it, turned where the node mirrors them (at the first frame:
         * connectivity cannot change in the clip) */
        uint32_t i, j, k = 0;
        uint8_t *mirrored = dmc_alloc_zeroed(&sc->alloc, sc->instance_count, 1);
        if (!mirrored) {
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for baking");
        } else {
            dmc_gltf_mirrored_instances(sc, clip, times[0], scratch, mirrored);
            for (i = 0; i < sc->instance_count; i++) {
                const dmc_gltf_mesh *m = &sc->meshes[sc->nodes[sc->instances[i]].mesh];
                for (j = 0; j < m->primitive_count; j++) {
                    const dmc_gltf_primitive *p = &m->primitives[j];
                    for (t = 0; t < p->triangle_count; t++) {
                        const uint32_t *c = p->triangles + 3 * (size_t)t;
                        tris[k++] = c[0] + off;
                        tris[k++] = c[mirrored[i] ? 2 : 1] + off;
                        tris[k++] = c[mirrored[i] ? 1 : 2] + off;
                    }
                    off += p->vertex_count;
                }
            }
            dmc_free(&sc->alloc, mirrored);
            st = dmc_animation_set_triangles(anim, tris, sc->triangle_count, err);
        }
    }
    for (f = 0; st == DMC_OK && f < frames; f++)
        dmc_gltf_bake_frame(sc, clip, times[f], scratch, dmc_animation_positions(anim) + (size_t)f * G * 3);
    if (st == DMC_OK) {
        dmc_timing timing = {30.0, 0.0, 1.0};
        double duration = times[frames - 1] - times[0];
        timing.fps = fps > 0 ? fps : (frames > 1 && duration > 0 ? (frames - 1) / duration : 30.0);
        timing.start_frame = times[0] * timing.fps;
        st = dmc_animation_set_timing(anim, timing, err);
    }
    if (st == DMC_OK)
        st = dmc_animation_check_finite(anim, err);
    dmc_free(&sc->alloc, times);
    dmc_free(&sc->alloc, scratch);
    dmc_free(&sc->alloc, tris);
    if (st != DMC_OK) {
        dmc_animation_destroy(anim);
        return st;
    }
    *out = anim;
    return DMC_OK;
}
