/*
 * dmc.h - the public interface of libdmc, a codec for animated triangle
 * meshes with fixed connectivity (vertex animations, point caches).
 *
 * This header is the contract. Conventions that hold for every function:
 *
 * - Errors: functions return a dmc_status. DMC_OK (0) is success; anything
 *   else is an error, and dmc_status_string() names it. Functions that take a
 *   `dmc_error *err` also write a sentence there saying what was wrong with
 *   the input (which file, which field, which value). `err` may be NULL.
 *   On error, output handles are set to NULL and nothing is leaked.
 * - Memory: every object is created with an optional dmc_allocator (NULL means
 *   malloc/free). The allocator is used for all memory the object owns and
 *   must stay valid until the object is destroyed. There is no global state.
 * - Ownership: pointers returned by accessors are borrowed from the object and
 *   valid until it is destroyed or modified. Input arrays are copied unless a
 *   function says otherwise.
 * - Thread safety: distinct objects may be used from distinct threads at the
 *   same time. One object must not be used by two threads at once unless its
 *   function says it is read-only (`const`).
 * - Units: positions are in the animation's own units; the metrics are
 *   dimensionless (relative to edge lengths or to the diameter D).
 * - Layout: positions are frame-major: frame f, vertex v, axis a lives at
 *   index (f * vertex_count + v) * 3 + a. Triangles are three 0-based vertex
 *   indices each, counter-clockwise as given by the input.
 */
#ifndef DMC_H
#define DMC_H

#include <stddef.h>
#include <stdint.h>

#ifdef __cplusplus
extern "C" {
#endif

/* The library's version (semantic versioning of this API) ... */
#define DMC_VERSION_MAJOR 0
#define DMC_VERSION_MINOR 1
#define DMC_VERSION_PATCH 0
#define DMC_VERSION_NUMBER (DMC_VERSION_MAJOR * 10000 + DMC_VERSION_MINOR * 100 + DMC_VERSION_PATCH)
/* ... and of the .dmc format it writes (docs/FORMAT.md, "Versions"): a
 * decoder reads every minor version of its major version. */
#define DMC_FORMAT_VERSION_MAJOR 1
#define DMC_FORMAT_VERSION_MINOR 0

/* DMC_VERSION_NUMBER of the library linked at run time (it may differ from
 * the header compiled against), and the same as "MAJOR.MINOR.PATCH". */
unsigned dmc_version(void);
const char *dmc_version_string(void);

/* ------------------------------------------------------------------------ */
/* Status and errors                                                        */
/* ------------------------------------------------------------------------ */

typedef enum dmc_status {
    DMC_OK = 0,
    DMC_ERROR_INVALID_ARGUMENT = 1, /* a caller error: NULL pointer, bad parameter */
    DMC_ERROR_OUT_OF_MEMORY = 2,    /* the allocator returned NULL */
    DMC_ERROR_IO = 3,               /* a file could not be opened, read or written */
    DMC_ERROR_FORMAT = 4,           /* input bytes are not a valid file of their format */
    DMC_ERROR_TRUNCATED = 5,        /* input ends before its header says it does */
    DMC_ERROR_BAD_DATA = 6,         /* well-formed input with unusable values (NaN, ...) */
    DMC_ERROR_MISMATCH = 7,         /* two inputs disagree (vertex counts, ...) */
    DMC_ERROR_TOO_LARGE = 8,        /* sizes that overflow or exceed the limits */
    DMC_ERROR_UNSUPPORTED = 9       /* valid but not supported (format version, ...) */
} dmc_status;

/* Returns a constant, static, English name of the status, e.g.
 * "DMC_ERROR_FORMAT". Never NULL; unknown values give "DMC_ERROR_UNKNOWN".
 * Thread-safe. */
const char *dmc_status_string(dmc_status status);

/* A status with the message that explains it. Zero-initialise before use
 * (`dmc_error e = {0};`); functions overwrite it on error and leave it alone
 * on success. The message is NUL-terminated UTF-8, at most 511 bytes. */
typedef struct dmc_error {
    dmc_status status;
    char message[512];
} dmc_error;

/* ------------------------------------------------------------------------ */
/* Allocator                                                                */
/* ------------------------------------------------------------------------ */

/* A caller-provided allocator. `alloc` returns size bytes aligned for any
 * type, or NULL on failure (which every function turns into
 * DMC_ERROR_OUT_OF_MEMORY). `free` accepts NULL. `opaque` is passed back
 * unchanged. Both functions must be callable from any thread that uses an
 * object made with this allocator. */
typedef struct dmc_allocator {
    void *(*alloc)(void *opaque, size_t size);
    void (*free)(void *opaque, void *ptr);
    void *opaque;
} dmc_allocator;

/* ------------------------------------------------------------------------ */
/* Animations: positions of V vertices over F frames, plus triangles        */
/* ------------------------------------------------------------------------ */

typedef struct dmc_animation dmc_animation;

/* Limits accepted by every reader and by dmc_animation_create. Inputs beyond
 * them are refused with DMC_ERROR_TOO_LARGE before anything is allocated. */
#define DMC_MAX_VERTICES  (1u << 26)  /* 67 million */
#define DMC_MAX_FRAMES    (1u << 24)
#define DMC_MAX_TRIANGLES (1u << 27)
#define DMC_MAX_POSITIONS ((uint64_t)1 << 32) /* V * F, i.e. 48 GiB of floats */

/* Timing metadata, carried from the input format to the output. */
typedef struct dmc_timing {
    double fps;          /* playback rate in frames per second; > 0 */
    double start_frame;  /* PC2 "start frame" (frames); 0 when unknown */
    double sampling;     /* PC2 "sampling": frames between samples; 1 when unknown */
} dmc_timing;

/* Creates an animation of vertex_count vertices and frame_count frames with
 * all positions zero, no triangles, and timing {30, 0, 1}.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (out is NULL, a count is 0),
 * DMC_ERROR_TOO_LARGE (beyond the DMC_MAX_* limits), DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_animation_create(uint32_t vertex_count, uint32_t frame_count,
                                const dmc_allocator *allocator,
                                dmc_animation **out, dmc_error *err);

/* Destroys the animation and everything it owns. Accepts NULL. */
void dmc_animation_destroy(dmc_animation *animation);

uint32_t dmc_animation_vertex_count(const dmc_animation *animation);
uint32_t dmc_animation_frame_count(const dmc_animation *animation);
uint32_t dmc_animation_triangle_count(const dmc_animation *animation);

/* Positions, frame-major (see the layout note at the top), owned by the
 * animation; vertex_count * frame_count * 3 floats. */
float *dmc_animation_positions(dmc_animation *animation);
const float *dmc_animation_positions_const(const dmc_animation *animation);

/* Triangles, triangle_count * 3 indices, owned by the animation; NULL when
 * the animation has none. */
const uint32_t *dmc_animation_triangles(const dmc_animation *animation);

/* Copies triangle_count triangles in. Every index must be < vertex_count.
 * Errors: DMC_ERROR_INVALID_ARGUMENT, DMC_ERROR_BAD_DATA (index out of range,
 * named in the message), DMC_ERROR_TOO_LARGE, DMC_ERROR_OUT_OF_MEMORY. On
 * error the animation's triangles are unchanged. triangle_count 0 removes
 * them. */
dmc_status dmc_animation_set_triangles(dmc_animation *animation,
                                       const uint32_t *triangles,
                                       uint32_t triangle_count, dmc_error *err);

dmc_timing dmc_animation_timing(const dmc_animation *animation);
/* Errors: DMC_ERROR_INVALID_ARGUMENT when fps <= 0, sampling <= 0 or a field
 * is not finite. */
dmc_status dmc_animation_set_timing(dmc_animation *animation, dmc_timing timing,
                                    dmc_error *err);

/* Checks that every position is finite. Returns DMC_ERROR_BAD_DATA naming the
 * first bad frame, vertex and axis otherwise. Read-only. */
dmc_status dmc_animation_check_finite(const dmc_animation *animation, dmc_error *err);

/* ------------------------------------------------------------------------ */
/* Readers and writers                                                      */
/* ------------------------------------------------------------------------ */

/* File formats understood by the readers and writers.
 * - PC2: Point Cache 2, little endian: "POINTCACHE2\0", int32 version 1,
 *   int32 vertex count, float32 start frame, float32 sampling, int32 frame
 *   count, then frames x vertices x 3 float32. Start frame and sampling are
 *   kept in dmc_timing and written back.
 * - MDD: big endian: int32 frame count, int32 vertex count, frame count
 *   float32 times (seconds), then frames x vertices x 3 float32. A file with
 *   exactly one frame more than its header says (Blender's exporter writes
 *   the rest pose first) is accepted and that first frame is skipped. fps is
 *   taken from the first two times when they increase.
 * - OBJ: `v x y z` and `f` lines (`f 1 2 3`, `1/2/3`, `1//3`, negative
 *   indices); polygons are split as fans from their first corner. An OBJ is
 *   one frame; an OBJ sequence is one file per frame.
 * Readers accept no positions that are NaN or Inf (DMC_ERROR_BAD_DATA). */
typedef enum dmc_file_format {
    DMC_FORMAT_UNKNOWN = 0,
    DMC_FORMAT_PC2 = 1,
    DMC_FORMAT_MDD = 2,
    DMC_FORMAT_OBJ = 3,          /* one OBJ file: one frame with triangles */
    DMC_FORMAT_OBJ_SEQUENCE = 4, /* a directory of OBJs or a printf pattern */
    DMC_FORMAT_GLTF = 5          /* glTF 2.0, .gltf or .glb (see "glTF" below) */
} dmc_file_format;

/* Guesses the format from a path: a directory or a name containing a printf
 * conversion (%d, %04d) is an OBJ sequence, else the extension decides
 * (.pc2, .mdd, .obj, .gltf, .glb, case-insensitive). Returns DMC_FORMAT_UNKNOWN otherwise.
 * Touches the file system only to test whether path is a directory. */
dmc_file_format dmc_guess_format(const char *path);

/* In-memory readers: parse `size` bytes at `data` (not retained). The
 * result has no triangles except for OBJ. Every size in a header is checked
 * against `size` before anything is allocated, so hostile input costs no
 * more memory than its own length justifies. `name` is used in messages
 * only (may be NULL).
 * Errors: DMC_ERROR_FORMAT (wrong magic, unparsable line), DMC_ERROR_TRUNCATED,
 * DMC_ERROR_BAD_DATA (NaN/Inf, zero frames or vertices, index out of range),
 * DMC_ERROR_TOO_LARGE, DMC_ERROR_UNSUPPORTED (PC2 version other than 1),
 * DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_read_pc2_memory(const uint8_t *data, size_t size, const char *name,
                               const dmc_allocator *allocator,
                               dmc_animation **out, dmc_error *err);
dmc_status dmc_read_mdd_memory(const uint8_t *data, size_t size, const char *name,
                               const dmc_allocator *allocator,
                               dmc_animation **out, dmc_error *err);
dmc_status dmc_read_obj_memory(const uint8_t *data, size_t size, const char *name,
                               const dmc_allocator *allocator,
                               dmc_animation **out, dmc_error *err);

/* Reads an animation from a file of the given format (DMC_FORMAT_UNKNOWN:
 * guessed with dmc_guess_format). For an OBJ sequence, `path` is a
 * directory (every *.obj in it, in numeric order of the digits in their
 * names: 1.obj, 2.obj, ..., 10.obj) or a printf pattern such as
 * "frame_%04d.obj" (frames from the first number that exists, 0 or 1, up to
 * the first missing one). The faces come from the first frame; every frame
 * must have the same vertex count. A glTF gives its first clip baked at 30
 * fps in glTF vertex order (dmc_gltf_bake; no welding). Errors as the
 * memory readers, plus DMC_ERROR_IO; messages name the file. */
dmc_status dmc_read_animation(const char *path, dmc_file_format format,
                              const dmc_allocator *allocator,
                              dmc_animation **out, dmc_error *err);

/* Takes the triangles of `mesh` (typically a one-frame OBJ) into
 * `animation`. Errors: DMC_ERROR_MISMATCH when the vertex counts differ,
 * DMC_ERROR_BAD_DATA when mesh has no triangles, and those of
 * dmc_animation_set_triangles. */
dmc_status dmc_animation_take_connectivity(dmc_animation *animation,
                                           const dmc_animation *mesh,
                                           dmc_error *err);

/* Writes the animation. PC2 and MDD carry positions and timing; OBJ writes
 * frame 0 with triangles; glTF (.glb binary, .gltf with the buffer embedded
 * as a data URI) writes frame 0 as the mesh and every frame as a morph
 * target played by a STEP weights animation (docs/BENCHMARKS.md says why); an OBJ sequence writes one OBJ per frame through
 * the printf pattern `path` (one integer conversion, frames numbered from
 * 0). Each file is written to a temporary name beside it and renamed when
 * complete, so a failure leaves no half-written file.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (unknown format, bad pattern),
 * DMC_ERROR_IO, DMC_ERROR_TOO_LARGE (counts beyond the format's int32). */
dmc_status dmc_write_animation(const char *path, dmc_file_format format,
                               const dmc_animation *animation, dmc_error *err);

/* Writes size bytes (an encoded .dmc, say) to path the same way: under a
 * unique temporary name beside it (PATH.XXXXXX.partial), renamed into place
 * when complete, so a failure leaves nothing and two writers of one path
 * never share a file. Errors: DMC_ERROR_INVALID_ARGUMENT (NULL),
 * DMC_ERROR_IO (with the system's reason), DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_write_bytes(const char *path, const void *data, size_t size, dmc_error *err);

/* A writer that takes one frame at a time, so that long animations are
 * written (by dmcdec, for example) without holding every frame in memory
 * (except glTF output, whose frames are kept until dmc_writer_close).
 * Formats as dmc_write_animation; the file (every file, for an OBJ
 * sequence) appears under its name only when dmc_writer_close succeeds
 * after all frame_count frames; otherwise nothing is left behind.
 * triangles (copied) are needed for OBJ output only and may be NULL.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (unknown format, bad pattern, zero
 * counts, bad timing), DMC_ERROR_IO, DMC_ERROR_OUT_OF_MEMORY. */
typedef struct dmc_writer dmc_writer;
dmc_status dmc_writer_open(const char *path, dmc_file_format format, uint32_t vertex_count,
                           uint32_t frame_count, dmc_timing timing, const uint32_t *triangles,
                           uint32_t triangle_count, dmc_writer **out, dmc_error *err);
/* Appends the next frame: vertex_count * 3 floats. Errors: DMC_ERROR_IO,
 * DMC_ERROR_INVALID_ARGUMENT (more frames than announced). */
dmc_status dmc_writer_frame(dmc_writer *writer, const float *positions, dmc_error *err);
/* Finishes and publishes the file(s); DMC_ERROR_INVALID_ARGUMENT if frames
 * are missing (then nothing is published). Frees the writer either way. */
dmc_status dmc_writer_close(dmc_writer *writer, dmc_error *err);
/* Drops everything written so far. Accepts NULL. */
void dmc_writer_abort(dmc_writer *writer);
/* glTF output only: TEXCOORD_0 for every vertex (vertex_count * 2 floats,
 * copied), written with the mesh. Call before the first frame.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (not glTF, NULL), _OUT_OF_MEMORY. */
dmc_status dmc_writer_set_texcoords(dmc_writer *writer, const float *texcoords, dmc_error *err);

/* ------------------------------------------------------------------------ */
/* glTF input (encoder side; libdmc links libtinygltf)                      */
/* ------------------------------------------------------------------------ */

/* A glTF 2.0 scene read for baking: .gltf with external, embedded (data
 * URI) or .glb buffers. Its "glTF vertices" are the vertices of every
 * triangle primitive of every mesh node of the default scene (or the first),
 * in depth-first node order from the scene's roots, primitives in order:
 * the index space of dmc_gltf_bake's output, the --convert PC2 and the
 * vertex map. Images are not decoded.
 * Errors: DMC_ERROR_IO, DMC_ERROR_FORMAT (not glTF, broken JSON or GLB,
 * an accessor that points outside its buffer or has the wrong type),
 * DMC_ERROR_BAD_DATA (no mesh node, a skinned mesh on a node without a skin
 * or a skin on a mesh without JOINTS_0, indices out of range, key times not
 * increasing), DMC_ERROR_UNSUPPORTED (Draco or meshopt compressed buffers,
 * primitives other than triangles; sparse accessors are read), DMC_ERROR_TOO_LARGE,
 * DMC_ERROR_OUT_OF_MEMORY. A file with no animation opens (so it can be
 * listed); baking it fails. */
typedef struct dmc_gltf dmc_gltf;
dmc_status dmc_gltf_open(const char *path, const dmc_allocator *allocator, dmc_gltf **out,
                         dmc_error *err);
/* The same from memory: GLB or glTF JSON (told apart by the GLB magic).
 * External buffers are looked up relative to base_dir (NULL: refused).
 * name is used in messages (may be NULL). */
dmc_status dmc_gltf_open_memory(const uint8_t *data, size_t size, const char *base_dir,
                                const char *name, const dmc_allocator *allocator,
                                dmc_gltf **out, dmc_error *err);
void dmc_gltf_close(dmc_gltf *gltf);

/* glTF vertices and triangles (over all mesh nodes). Read-only. */
uint32_t dmc_gltf_vertex_count(const dmc_gltf *gltf);
uint32_t dmc_gltf_triangle_count(const dmc_gltf *gltf);
/* TEXCOORD_0 of every glTF vertex (vertex_count * 2 floats, borrowed), or
 * NULL when some primitive has none. */
const float *dmc_gltf_texcoords(const dmc_gltf *gltf);

/* Animation clips: count, name ("" when unnamed; NULL past the count),
 * first and last key time in seconds. */
uint32_t dmc_gltf_clip_count(const dmc_gltf *gltf);
const char *dmc_gltf_clip_name(const dmc_gltf *gltf, uint32_t clip);
double dmc_gltf_clip_start(const dmc_gltf *gltf, uint32_t clip);
double dmc_gltf_clip_end(const dmc_gltf *gltf, uint32_t clip);
/* Finds a clip by exact name, else by decimal index. Errors:
 * DMC_ERROR_BAD_DATA (the file has no animation), DMC_ERROR_INVALID_ARGUMENT
 * (no such clip; the message lists the names). */
dmc_status dmc_gltf_find_clip(const dmc_gltf *gltf, const char *name_or_index, uint32_t *clip,
                              dmc_error *err);

/* Bakes clip `clip` into world-space positions of the glTF vertices (units
 * of the file, metres by convention) with the glTF triangles (counter-
 * clockwise). fps > 0: frames at start + i / fps up to the clip's end;
 * fps == 0: one frame at every distinct key time (the timing's fps is then
 * (frames - 1) / duration, or 30 for one frame). Per frame: node TRS from
 * the channels (LINEAR, STEP, CUBICSPLINE; rotations by slerp), morph
 * weights (animated, else the node's, else the mesh's, else 0), skinning
 * by the skin's joint matrices times inverse bind matrices with weights
 * normalised to sum 1 (a skinned node's own transform is ignored, as the
 * glTF specification says), else the node's world matrix.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (clip out of range, fps < 0),
 * DMC_ERROR_BAD_DATA (no animation, NaN result), DMC_ERROR_TOO_LARGE,
 * DMC_ERROR_OUT_OF_MEMORY. Read-only on gltf. */
dmc_status dmc_gltf_bake(const dmc_gltf *gltf, uint32_t clip, double fps,
                         const dmc_allocator *allocator, dmc_animation **out, dmc_error *err);

/* Welding: vertices whose positions are equal (bit for bit) in every frame
 * become one. glTF splits vertices at UV and normal seams; the codec wants
 * the mesh they belong to. map[v] (animation's vertex_count entries) gets
 * the welded index of input vertex v; welded vertices are numbered in order
 * of their first input vertex. The welded animation has the input's
 * triangles through map (same order and count, some maybe degenerate) and
 * timing. Errors: DMC_ERROR_INVALID_ARGUMENT, DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_weld(const dmc_animation *animation, const dmc_allocator *allocator,
                    dmc_animation **welded, uint32_t *map, dmc_error *err);

/* The vertex map of a .dmc file (docs/FORMAT.md, "vmap"): how to go from
 * the decoded (welded) vertices back to an original layout of
 * vertex_count "output" vertices, such as the glTF vertices: the vertices
 * split at UV seams, with their triangles and UVs. */
typedef struct dmc_vertex_map {
    uint32_t vertex_count;      /* output vertices G */
    int original_order;         /* 1: output vertex g is input (glTF) vertex g; 0: the
                                   vertices are in the map's own order (first use by
                                   the decoder's triangles), the input order was not kept */
    const uint32_t *source;     /* G: the decoder-order vertex whose position output vertex g takes */
    const uint32_t *triangles;  /* triangle_count * 3 output-vertex indices; triangle t is
                                   decoder triangle t (dmc_decoder_triangles) with its corners
                                   on output vertices */
    const float *texcoords;     /* G * 2 (u, v), dequantised, or NULL */
} dmc_vertex_map;

/* Adds a vmap chunk to an encoded file: `welded` is the animation that was
 * encoded (dmc_weld's output), map (map_count entries) its input-to-welded
 * map, out_triangles the triangles in input-vertex indices (welded's
 * triangle count, in welded's order: welded's triangles are map of them).
 * texcoords (map_count * 2, or NULL) are quantised to uv_bits (1..24) bits
 * over their range. keep_order stores the input vertex order too (about
 * log2(map_count) bits per vertex more); without it, input vertices equal
 * to another in welded vertex and texcoords (bit for bit; in welded vertex
 * alone without texcoords) become one, and input vertices that no triangle
 * uses and that share their position with another are dropped.
 * The result (free with dmc_buffer_free) is the file with the chunk right
 * after HEAD. Errors: DMC_ERROR_INVALID_ARGUMENT, DMC_ERROR_MISMATCH
 * (map or triangles disagree with welded or the file), DMC_ERROR_BAD_DATA
 * (NaN texcoords), errors of dmc_decoder on `data`, DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_add_vertex_map(const uint8_t *data, size_t size, const dmc_animation *welded,
                              const uint32_t *map, uint32_t map_count,
                              const uint32_t *out_triangles, const float *texcoords,
                              uint32_t uv_bits, int keep_order, const dmc_allocator *allocator,
                              uint8_t **out, size_t *out_size, dmc_error *err);

/* ------------------------------------------------------------------------ */
/* Metrics: STED, KG, vertex errors                                         */
/* ------------------------------------------------------------------------ */

/* STED parameters (docs/METRICS.md and the STED definition it cites). */
typedef struct dmc_sted_params {
    uint32_t width;   /* topological neighbourhood width w, >= 1; default 1 */
    double dt;        /* temporal edge time step, > 0; default 0.0003 */
    uint32_t window;  /* temporal window half-width ws, >= 1; default 5 */
    double c;         /* temporal weight, >= 0; default 9.144e-05 */
    uint32_t threads; /* worker threads, 1..64; default 1. Results do not
                         depend on it (per-frame sums are added in order). */
} dmc_sted_params;

/* Fills the defaults above. */
void dmc_sted_params_default(dmc_sted_params *params);

typedef struct dmc_metric_result {
    double sted;       /* sqrt(sted_spat^2 + c^2 sted_temp^2) */
    double sted_spat;  /* mean deviation of relative edge-length change */
    double sted_temp;  /* mean relative change of temporal edge length */
    double kg;         /* KG error in percent */
    double max_error;  /* largest vertex displacement / D */
    double rms_error;  /* RMS vertex displacement / D */
    double diameter;   /* D: exact diameter of the original's frame 0 */
} dmc_metric_result;

/* Scalar type of a positions array handed to the metric. */
typedef enum dmc_scalar { DMC_FLOAT32 = 0, DMC_FLOAT64 = 1 } dmc_scalar;

/* A metric prepared for one original animation: neighbourhoods, diameter and
 * the original's temporal statistics are computed once, so that evaluating
 * many distorted versions (as a rate-distortion search does) costs only the
 * per-frame work. */
typedef struct dmc_metric dmc_metric;

/* Prepares the metric. `original` holds frame_count * vertex_count * 3
 * values of `type`, frame-major; it is borrowed, not copied, and must stay
 * unchanged until the metric is destroyed. `triangles` (triangle_count * 3
 * indices) is copied into the neighbourhood structure.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (NULL, zero counts, bad parameters),
 * DMC_ERROR_BAD_DATA (triangle index out of range, NaN/Inf in the
 * original), DMC_ERROR_TOO_LARGE, DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_metric_create(const dmc_sted_params *params, uint32_t vertex_count,
                             uint32_t frame_count, const void *original,
                             dmc_scalar type, const uint32_t *triangles,
                             uint32_t triangle_count, const dmc_allocator *allocator,
                             dmc_metric **out, dmc_error *err);

void dmc_metric_destroy(dmc_metric *metric);

/* Evaluates a distorted version with the same layout as the original.
 * Errors: DMC_ERROR_INVALID_ARGUMENT, DMC_ERROR_BAD_DATA (NaN/Inf in
 * `distorted`), DMC_ERROR_OUT_OF_MEMORY. Not safe to call on one metric from
 * two threads at once (it reuses scratch space). */
dmc_status dmc_metric_evaluate(dmc_metric *metric, const void *distorted,
                               dmc_scalar type, dmc_metric_result *result,
                               dmc_error *err);

/* The exact diameter (largest distance between any two points) of
 * point_count points (x, y, z doubles). Expected O(n log n): a k-d tree
 * farthest-point search pruned by the best distance found so far.
 * Returns DMC_OK and writes *diameter (0 for fewer than two points).
 * Errors: DMC_ERROR_INVALID_ARGUMENT, DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_point_diameter(const double *points, uint32_t point_count,
                              const dmc_allocator *allocator, double *diameter,
                              dmc_error *err);

/* ------------------------------------------------------------------------ */
/* Encoding                                                                 */
/* ------------------------------------------------------------------------ */

/* How the per-vertex feature vectors are coded (docs/FORMAT.md, "SEGM"). */
typedef enum dmc_mode {
    DMC_MODE_LAPLACIAN = 0, /* Tutte-Laplacian coordinates, anchors, a sparse solve (the paper's method) */
    DMC_MODE_CODDYC = 1     /* parallelogram prediction along the traversal, closed loop (the baseline) */
} dmc_mode;

/* dmc_encoder_params.geometry_columns: chosen per segment (3 or 4). */
#define DMC_GEOMETRY_COLUMNS_AUTO 0xFFFFFFFFu

/* Encoder parameters (docs/FORMAT.md and README "Choosing parameters"). */
typedef struct dmc_encoder_params {
    uint32_t basis_count;    /* B: PCA basis vectors per segment, >= 0; default 48 */
    double k;                /* k: feature quantisation, step = l / 2^k with l the
                                average edge length; may be negative; default 4 */
    double qb;               /* QB: basis quantisation, step = 2^-QB; default 12 */
    uint32_t anchor_count;   /* N: Laplacian anchors (raised to one per connected
                                component); 0 = automatic (one per component
                                and V / 80 more) */
    uint32_t segment_frames; /* frames per segment; 0 = automatic (at most 400, equal lengths) */
    uint64_t seed;           /* anchor placement seed: it picks each component's
                                first anchor (the others go to the farthest
                                points); default 1 */
    uint32_t anchor_trials;  /* seeds tried (seed, seed + 1, ...): the one whose
                                reconstruction of the first segment is closest
                                is kept; default 4, 1 = just `seed` */
    int keep_order;          /* non-zero: store the vertex permutation so the
                                decoder restores the input's vertex order */
    dmc_mode mode;           /* default DMC_MODE_LAPLACIAN */
    double step_adapt;       /* gamma: each vertex's feature step is scaled by
                                (its mean edge length / l)^gamma, in quarter
                                octaves (STED's spatial part measures edge
                                changes relative to the edge's length); 0 =
                                one step for every vertex; 0..2, or
                                DMC_STEP_ADAPT_AUTO (the default): 1, and 0
                                when dmc_optimise targets KG (KG weighs every
                                vertex alike) */
    double basis_adapt;      /* beta: basis vector j's step is scaled by
                                (W_max / W_j)^(beta / 2), in quarter octaves,
                                W_j what the metric sees of vector j's error
                                (its error reaches the positions through the
                                features of j): with step_adapt > 0 (STED)
                                the sum over the edges of the features'
                                squared difference over the squared edge
                                length, with step_adapt 0 (KG) the square
                                root of j's PCA eigenvalue; 0 = one step
                                (2^-QB) for all; 0..2, default 1 */
    double noise_shaping;    /* Laplacian mode: the fraction of each Laplacian
                                coordinate's rounding error taken off its
                                neighbours coded after it (error diffusion:
                                about 12% lower STED and KG for 3-4% more
                                rate, a better trade than a finer k; the
                                decoder does not see it); 0 = plain
                                rounding; 0..1, default 0.5 */
    uint32_t geometry_columns; /* Laplacian mode: the first C basis vectors'
                                coordinates use the Tutte Laplacian; the
                                decoder rebuilds each segment's first frame
                                from them and codes the others with weights
                                of linear precision on that frame (smaller
                                coordinates on irregular meshes; one more
                                factorisation per segment when decoding);
                                0 = Tutte for all; 0..255, or
                                DMC_GEOMETRY_COLUMNS_AUTO (the default):
                                each segment tries C = 3 and 4 and keeps
                                the better trade of bits against feature
                                error (about twice the quantisation work) */
} dmc_encoder_params;

void dmc_encoder_params_default(dmc_encoder_params *params);

/* What an encoding produced, in bytes. */
typedef struct dmc_encode_stats {
    uint64_t total_bytes;
    uint64_t header_bytes;        /* signature and HEAD chunk */
    uint64_t connectivity_bytes;  /* CONN chunk */
    uint64_t permutation_bytes;   /* PERM chunk (0 without keep_order) */
    uint64_t anchor_bytes;        /* ANCH chunk, the anchor list (0 in Coddyc mode) */
    uint64_t segment_bytes;       /* all SEGM chunks */
    uint64_t mean_basis_bytes;    /* of which mean and basis, estimated from the coder */
    uint32_t segment_count;
    uint32_t anchor_count;        /* after raising to the component count */
    uint32_t basis_count;         /* of the first segment (after clamping) */
    double average_edge_length;   /* l */
} dmc_encode_stats;

/* Encodes an animation with triangles into a .dmc byte stream allocated
 * with `allocator` (free it with dmc_buffer_free and the same allocator).
 * Deterministic: the same input and parameters give the same bytes with
 * the same BLAS build, CPU and BLAS thread count: the PCA's sums follow
 * the BLAS, which picks its kernels by CPU and splits the work by thread
 * count (set OPENBLAS_NUM_THREADS where bytes must repeat across machines;
 * the tests set 1). Decoding is bit-exact everywhere.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (NULL, bad parameters),
 * DMC_ERROR_BAD_DATA (NaN/Inf positions, no triangles), DMC_ERROR_TOO_LARGE,
 * DMC_ERROR_OUT_OF_MEMORY. stats may be NULL. Thread-safe on distinct
 * inputs; the BLAS it calls may use several threads. */
dmc_status dmc_encode(const dmc_animation *animation, const dmc_encoder_params *params,
                      const dmc_allocator *allocator, uint8_t **out, size_t *out_size,
                      dmc_encode_stats *stats, dmc_error *err);

/* The decoder's vertex order for this animation: new_to_old[i] is the
 * input index of the vertex the decoder outputs at index i (files without
 * the stored order decode in this order). new_to_old has vertex_count
 * entries. Cheap: runs only the connectivity coder.
 * Errors: DMC_ERROR_INVALID_ARGUMENT, DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_vertex_order(const dmc_animation *animation, const dmc_allocator *allocator,
                            uint32_t *new_to_old, dmc_error *err);

/* ---- rate-distortion optimisation (principle of equal slopes) ---- */

typedef enum dmc_rd_metric { DMC_RD_STED = 0, DMC_RD_KG = 1 } dmc_rd_metric;
typedef enum dmc_rd_constraint {
    DMC_RD_DISTORTION = 0, /* value: the target STED or KG */
    DMC_RD_RATE = 1,       /* value: the target bits per frame and vertex */
    DMC_RD_SLOPE = 2,      /* value: the target |d distortion / d rate| */
    DMC_RD_PARAMETER = 3   /* the one parameter in `fixed` keeps its starting
                              value; the others take its curve's slope there */
} dmc_rd_constraint;

/* Bits of dmc_rd_target.fixed: parameters the optimiser must not change. */
#define DMC_RD_FIX_K 1u     /* k (dmc_encoder_params.k) */
#define DMC_RD_FIX_QB 2u    /* QB */
#define DMC_RD_FIX_BASIS 4u /* B (basis_count) */

/* dmc_encoder_params.step_adapt: the metric's choice (see there). */
#define DMC_STEP_ADAPT_AUTO (-1.0)

typedef struct dmc_rd_target {
    dmc_rd_metric metric;
    dmc_rd_constraint constraint;
    double value;            /* unused by DMC_RD_PARAMETER */
    uint32_t fixed;          /* DMC_RD_FIX_* bits held at params' values; default 0 */
    uint32_t max_iterations; /* default 8 */
    double tolerance;        /* relative, >= 0: how far above a distortion or rate
                                target the answer may be; default 0.005 */
    /* called after each iteration's centre point (may be NULL) */
    void (*progress)(void *opaque, uint32_t iteration, double rate, double distortion, double k,
                     double qb, uint32_t basis_count);
    void *progress_opaque;
    const dmc_allocator *allocator; /* all the search's memory; NULL: malloc/free */
    uint32_t threads;        /* threads the metric may start for each invocation:
                                0 or 1 = none beyond the caller's; at most 64;
                                the answer is the same for any count; default 0 */
} dmc_rd_target;

typedef struct dmc_rd_result {
    double rate, distortion;  /* of the configuration returned */
    double sted, kg;          /* its STED and KG (distortion is one of them) */
    uint32_t invocations;     /* encode + decode + metric runs */
    int met;                  /* the constraint is met within the tolerance */
} dmc_rd_result;

void dmc_rd_target_default(dmc_rd_target *target);

/* Finds k, QB and B (the other fields of params are kept) by the principle
 * of equal slopes (paper eqs. 8-12): the cheapest configuration whose
 * distortion (or rate) meets the target, the one at the given slope, or,
 * with DMC_RD_PARAMETER, the one whose fixed parameter keeps its value.
 * Parameters in target->fixed are held at their starting values (and not
 * sampled). params holds the starting point on entry and the configuration
 * found on return, with seed set to the anchor seed the search used and
 * anchor_trials to 1, so that dmc_encode(params) writes exactly the file
 * whose rate and distortion result reports. An invocation does not encode
 * a file: connectivity, anchors, the PCA (up to 400 vectors) and the
 * normal matrix's factor are computed once, and each run codes in memory,
 * counts the bytes and rebuilds the decoder's positions for the metric.
 * Memory: about 40 bytes per vertex and frame beyond the animation's own.
 * The search over k, QB and B stops within max(tolerance, 2%) of a
 * distortion or rate target; then k alone (QB where its curve is the
 * steeper, as for KG, or where k is fixed) moves from the best point found
 * (the lowest rate projected to the target along that curve) until the
 * target is met within the tolerance, in up to 4 more invocations.
 * result->met: the target was met within the tolerance (distortion,
 * rate) or the configuration settled (slope, parameter) within
 * max_iterations.
 * params->step_adapt DMC_STEP_ADAPT_AUTO becomes 0 for a KG target and 1
 * for STED (the returned params say which); the same call gives the same
 * answer whatever target->threads is. Memory comes from target->allocator
 * (LAPACK's and BLAS's workspace from their own).
 * Errors: DMC_ERROR_INVALID_ARGUMENT (bad target, every parameter fixed, a
 * parameter constraint without exactly one fixed bit, more than 64
 * threads), DMC_ERROR_BAD_DATA, and those of dmc_encode and the metric.
 * Thread safety: calls on different animations may run in parallel; each
 * call starts up to target->threads - 1 threads of its own, and the BLAS it
 * calls may start more. */
dmc_status dmc_optimise(const dmc_animation *animation, const dmc_rd_target *target,
                        dmc_encoder_params *params, dmc_rd_result *result, dmc_error *err);

/* The same targets by exhaustive search, to check dmc_optimise against: k
 * from params->k - 2 to + 2 in steps of 0.5, QB in {8, 10, 12, 14}, B in
 * {16, 24, 32, 48, 64, 96} (216 invocations); the cheapest point meeting the
 * constraint is returned (params unchanged and result->met 0 if none does).
 * Slope and parameter constraints are refused (DMC_ERROR_INVALID_ARGUMENT);
 * target->fixed is not used. */
dmc_status dmc_optimise_exhaustive(const dmc_animation *animation, const dmc_rd_target *target,
                                   dmc_encoder_params *params, dmc_rd_result *result, dmc_error *err);

/* Frees a buffer returned by dmc_encode. Accepts NULL. */
void dmc_buffer_free(const dmc_allocator *allocator, void *buffer);

/* ------------------------------------------------------------------------ */
/* Decoding                                                                 */
/* ------------------------------------------------------------------------ */

/* The decoder is safe to use on untrusted input: every read is bounds-
 * checked, every chunk's CRC-32 verified, every count checked before it is
 * used to allocate (docs/FORMAT.md, "Limits"). Malformed input gives
 * DMC_ERROR_FORMAT (or _TRUNCATED, _UNSUPPORTED, _TOO_LARGE), never a crash
 * or a hang. It is portable C99 and decodes bit-identically on every
 * platform, WebAssembly included. */
typedef struct dmc_decoder dmc_decoder;

typedef enum dmc_event_type {
    DMC_EVENT_NEED_DATA = 0, /* push more bytes (or finish) */
    DMC_EVENT_HEADER = 1,    /* counts and triangles are known */
    DMC_EVENT_SEGMENT = 2,   /* segment `segment` is decoded */
    DMC_EVENT_END = 3        /* the whole file is decoded */
} dmc_event_type;

typedef struct dmc_event {
    dmc_event_type type;
    uint32_t segment;
} dmc_event;

typedef struct dmc_stream_info {
    uint32_t vertex_count, triangle_count, frame_count, segment_count;
    uint32_t anchor_count;
    double fps, start_frame, sampling;
    int has_original_order; /* the file carries the input's vertex order */
} dmc_stream_info;

/* A decoded segment, in decoder vertex order. Positions of frame f
 * (first_frame <= f < first_frame + frame_count), local t = f - first_frame:
 *   p[v][a] = mean[a F + t] + sum_j features[j V + v] * basis[(a F + t) B + j]
 * (F = frame_count, B = basis_count, V = vertex count; the sum in ascending
 * j, in float), which is what dmc_decoder_frame_positions computes and what
 * a GPU can compute in a vertex shader. Arrays borrowed from the decoder. */
typedef struct dmc_segment_view {
    uint32_t first_frame, frame_count, basis_count;
    const float *mean;     /* 3F */
    const float *basis;    /* 3F x B */
    const float *features; /* B x V */
} dmc_segment_view;

dmc_status dmc_decoder_create(const dmc_allocator *allocator, dmc_decoder **out, dmc_error *err);
void dmc_decoder_destroy(dmc_decoder *decoder);

/* Appends `size` bytes of the file (any split). Bytes are copied; nothing
 * is decoded until dmc_decoder_next. Errors: DMC_ERROR_OUT_OF_MEMORY, and
 * any error an earlier call reported (the first error sticks). */
dmc_status dmc_decoder_push(dmc_decoder *decoder, const uint8_t *data, size_t size,
                            dmc_error *err);
/* Says that no more bytes will come. */
void dmc_decoder_finish(dmc_decoder *decoder);

/* Decodes what the pushed bytes allow and reports the next event. Returns
 * DMC_ERROR_TRUNCATED if finished before the end of the file, and the
 * format errors above; the first error sticks. */
dmc_status dmc_decoder_next(dmc_decoder *decoder, dmc_event *event, dmc_error *err);

/* After DMC_EVENT_HEADER: the counts, and the triangles in decoder vertex
 * order (triangle_count * 3 indices). */
dmc_status dmc_decoder_info(const dmc_decoder *decoder, dmc_stream_info *info);
const uint32_t *dmc_decoder_triangles(const dmc_decoder *decoder);
/* The input index of each decoder-order vertex, or NULL when the file does
 * not carry the original order. */
const uint32_t *dmc_decoder_original_index(const dmc_decoder *decoder);
/* After DMC_EVENT_HEADER: the file's vertex map (arrays borrowed from the
 * decoder), e.g. glTF vertices with UVs; positions of output vertex g are
 * those of decoder-order vertex map->source[g] (dmc_decoder_frame_positions
 * with original_order 0). Returns DMC_ERROR_INVALID_ARGUMENT (and zeroes
 * *map) when the file has no vmap chunk or the header is not decoded yet.
 * dmc_decode ignores the map (it outputs the coded vertices). */
dmc_status dmc_decoder_vertex_map(const dmc_decoder *decoder, dmc_vertex_map *map);

/* A decoded segment (DMC_ERROR_INVALID_ARGUMENT if not decoded or released). */
dmc_status dmc_decoder_segment(const dmc_decoder *decoder, uint32_t segment,
                               dmc_segment_view *view);
/* Drops a decoded segment's arrays, so long files decode in bounded memory. */
void dmc_decoder_release_segment(dmc_decoder *decoder, uint32_t segment);

/* Writes frame `frame` (vertex_count * 3 floats) into out, in decoder
 * order or, with original_order and a file that carries it, in the input's
 * vertex order. The frame's segment must be decoded and not released.
 * Read-only on the decoder: several threads may call it at once. */
dmc_status dmc_decoder_frame_positions(const dmc_decoder *decoder, uint32_t frame,
                                       int original_order, float *out, dmc_error *err);

/* One-shot: decodes a whole file into an animation (input vertex order when
 * the file carries it). */
dmc_status dmc_decode(const uint8_t *data, size_t size, const dmc_allocator *allocator,
                      dmc_animation **out, dmc_error *err);

#ifdef __cplusplus
}
#endif

#endif /* DMC_H */
