/*
 * gltf_bake.h - a glTF scene reduced to what baking needs (nodes, meshes,
 * skins, animation samplers) as plain C arrays, and the baking math:
 * TRS and quaternion interpolation, sampler evaluation (LINEAR, STEP,
 * CUBICSPLINE), morph weights, linear blend skinning.
 *
 * io_gltf.cpp fills a dmc_gltf_scene from tinygltf after checking every
 * accessor, so the baker can trust the indices it holds; the math is in C
 * so that it is unit-tested without a glTF file. Encoder side only.
 */
#ifndef DMC_GLTF_BAKE_H
#define DMC_GLTF_BAKE_H

#include "internal.h"
#include "dmc_io.h"

#ifdef __cplusplus
extern "C" {
#endif

enum { DMC_GLTF_LINEAR = 0, DMC_GLTF_STEP = 1, DMC_GLTF_CUBICSPLINE = 2 };
enum { DMC_GLTF_TRANSLATION = 0, DMC_GLTF_ROTATION = 1, DMC_GLTF_SCALE = 2, DMC_GLTF_WEIGHTS = 3 };

/* One animation sampler: key_count increasing times (seconds) and, per key,
 * `width` values (3 translation/scale, 4 rotation xyzw, the target count
 * for weights); CUBICSPLINE keys hold in-tangent, value, out-tangent. */
typedef struct dmc_gltf_sampler {
    uint32_t key_count, width;
    int interpolation;
    float *times;
    float *values; /* key_count * width (* 3 for CUBICSPLINE) */
} dmc_gltf_sampler;

typedef struct dmc_gltf_channel {
    uint32_t node, path, sampler;
} dmc_gltf_channel;

typedef struct dmc_gltf_clip {
    char *name;                 /* "" when the file gives none */
    uint32_t channel_count, sampler_count;
    dmc_gltf_channel *channels;
    dmc_gltf_sampler *samplers;
    double start, end;          /* the smallest and largest key time */
} dmc_gltf_clip;

typedef struct dmc_gltf_node {
    int32_t parent;             /* -1 for a root */
    int has_matrix;             /* matrix given (then not animated) */
    double matrix[16];          /* column-major, as glTF */
    double t[3], r[4], s[3];    /* rest TRS (r is x, y, z, w) */
    int32_t mesh, skin;         /* -1 when none */
    uint32_t weight_count;      /* node default morph weights, or 0 */
    double *weights;
} dmc_gltf_node;

typedef struct dmc_gltf_primitive {
    uint32_t vertex_count, triangle_count;
    float *positions;           /* vertex_count * 3 */
    uint32_t *triangles;        /* triangle_count * 3, local indices */
    float *texcoords;           /* vertex_count * 2 or NULL (TEXCOORD_0) */
    uint32_t influences;        /* 0 (not skinned), 4 or 8 joints per vertex */
    uint32_t *joints;           /* vertex_count * influences, indices into the skin's joints */
    float *joint_weights;       /* vertex_count * influences */
    uint32_t target_count;      /* morph targets */
    float *targets;             /* target_count * vertex_count * 3 (POSITION displacements) */
} dmc_gltf_primitive;

typedef struct dmc_gltf_mesh {
    uint32_t primitive_count;
    dmc_gltf_primitive *primitives;
    uint32_t weight_count;      /* mesh default morph weights, or 0 */
    double *weights;
} dmc_gltf_mesh;

typedef struct dmc_gltf_skin {
    uint32_t joint_count;
    uint32_t *joints;           /* node indices */
    double *inverse_bind;       /* joint_count * 16, column-major; identity when absent */
} dmc_gltf_skin;

/* The mesh nodes of the scene in depth-first order from its roots: their
 * primitives' vertices, concatenated, are the "glTF vertices". */
typedef struct dmc_gltf_scene {
    dmc_alloc alloc;
    uint32_t node_count, mesh_count, skin_count, clip_count, instance_count;
    dmc_gltf_node *nodes;
    dmc_gltf_mesh *meshes;
    dmc_gltf_skin *skins;
    dmc_gltf_clip *clips;
    uint32_t *instances;        /* node indices */
    uint32_t vertex_count, triangle_count; /* over all instances */
    int has_texcoords;          /* every primitive has TEXCOORD_0 */
    int clips_only;             /* DMC_GLTF_CLIPS_ONLY: clips with names and times, nothing else */
    uint32_t warning_count;     /* at most DMC_GLTF_MAX_WARNINGS */
    char **warnings;
} dmc_gltf_scene;

/* Warnings kept; the last one kept says how many more there were. */
#define DMC_GLTF_MAX_WARNINGS 16

/* The public handle (dmc.h): the scene and the texcoords of all glTF
 * vertices gathered once. */
struct dmc_gltf {
    dmc_gltf_scene scene;
    float *texcoords;           /* vertex_count * 2 or NULL */
};

/* Frees everything the scene owns (and the scene's arrays set to NULL). */
void dmc_gltf_scene_free(dmc_gltf_scene *scene);
/* Fills the scene's totals and checks the cross references (node, mesh,
 * skin and sampler indices, parents without cycles, joint indices below the
 * skin's joint count, weights widths); DMC_ERROR_BAD_DATA naming the first
 * bad one. io_gltf.cpp calls it after filling the arrays. */
dmc_status dmc_gltf_scene_check(dmc_gltf_scene *scene, const char *name, dmc_error *err);

/* ---- math (exposed for the unit tests) ---- */

/* Column-major 4x4: out = a * b (out may alias neither). */
void dmc_mat4_mul(const double *a, const double *b, double *out);
/* Column-major matrix of translation t, rotation quaternion r (x, y, z, w,
 * normalised here) and scale s: T * R * S. */
void dmc_mat4_trs(const double *t, const double *r, const double *s, double *out);
/* Spherical linear interpolation along the shorter arc, normalised result;
 * falls back to normalised linear interpolation for nearly equal inputs. */
void dmc_quat_slerp(const double *a, const double *b, double u, double *out);
/* Evaluates the sampler at time `time` (clamped to its keys) into `width`
 * doubles; `is_rotation` selects slerp and normalisation. */
void dmc_gltf_sample(const dmc_gltf_sampler *s, double time, int is_rotation, double *out);

/* Frame times of a clip: with fps > 0, start + i / fps for i = 0 ..
 * ceil((end - start) fps - 1e-4) (key times are floats: 3.4 s is
 * 3.3999999 s), the last one replaced by end, so the end pose is always
 * sampled; with fps == 0, every key time of the clip's samplers, sorted,
 * times within 1e-6 s of the previous one dropped. Writes the count and a
 * dmc_alloc'd array. */
dmc_status dmc_gltf_frame_times(const dmc_gltf_scene *scene, uint32_t clip, double fps,
                                double **times, uint32_t *count, dmc_error *err);

/* Bakes the world-space positions of every glTF vertex at `time` of the
 * clip into out (vertex_count * 3 floats). scratch: from
 * dmc_gltf_bake_scratch_size() doubles. */
size_t dmc_gltf_bake_scratch_size(const dmc_gltf_scene *scene);
void dmc_gltf_bake_frame(const dmc_gltf_scene *scene, uint32_t clip, double time, double *scratch,
                         float *out);
/* mirrored[i] (instance_count entries) = 1 when mesh instance i's world
 * matrix at `time` of the clip has a negative determinant (its triangles
 * are clockwise), else 0. scratch as for dmc_gltf_bake_frame. */
void dmc_gltf_mirrored_instances(const dmc_gltf_scene *scene, uint32_t clip, double time, double *scratch,
                                 uint8_t *mirrored);

#ifdef __cplusplus
}
#endif

#endif
