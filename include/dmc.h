/*
 * dmc.h - the codec: a library for animated triangle meshes with fixed
 * connectivity (vertex animations, point caches). This header has the
 * animation object, the encoder with its rate-distortion optimiser, and the
 * decoder; libdmc_dec (the decoder alone, libc and libm) implements its
 * status, allocator, animation and decoding parts, libdmc all of it.
 * Two more headers, for libdmc only: dmc_io.h (files, glTF, welding, the
 * vertex map) and dmc_metric.h (STED, KG).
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
 * - Lifetimes: one vocabulary. A handle is made by dmc_X_create (or
 *   dmc_X_create_from_memory) and released by dmc_X_destroy, which accepts
 *   NULL and never fails; a handle fed in steps has dmc_X_finish to end
 *   them (a decoder's input, a writer's file), and dmc_X_destroy follows
 *   it either way. A byte buffer the
 *   library returns (dmc_encode) is the caller's and is
 *   released with dmc_buffer_free and the allocator it was made with.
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
#define DMC_FORMAT_VERSION_MAJOR 5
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

/* Takes the triangles of `mesh` (typically a one-frame OBJ) into
 * `animation`. Errors: DMC_ERROR_MISMATCH when the vertex counts differ,
 * DMC_ERROR_BAD_DATA when mesh has no triangles, and those of
 * dmc_animation_set_triangles. */
dmc_status dmc_animation_take_connectivity(dmc_animation *animation,
                                           const dmc_animation *mesh,
                                           dmc_error *err);

/* Checks that every position is finite. Returns DMC_ERROR_BAD_DATA naming the
 * first bad frame, vertex and axis otherwise. Read-only. */
dmc_status dmc_animation_check_finite(const dmc_animation *animation, dmc_error *err);

/* ------------------------------------------------------------------------ */
/* Encoding                                                                 */
/* ------------------------------------------------------------------------ */

/* How the per-vertex feature vectors are coded (docs/FORMAT.md, "SEGM"). */
typedef enum dmc_mode {
    DMC_MODE_LAPLACIAN = 0, /* Tutte-Laplacian coordinates, anchors, a sparse solve (the paper's method) */
    DMC_MODE_CODDYC = 1,    /* parallelogram prediction along the traversal, closed loop (the baseline) */
    DMC_MODE_FAMC = 2       /* frame-based animated mesh compression (Mamou et al.; the paper's third
                               method): clusters of affine motion, skinning weights, DCT along time */
} dmc_mode;

/* dmc_encoder_params.geometry_columns: chosen per segment (3 or 4). */
#define DMC_GEOMETRY_COLUMNS_AUTO 0xFFFFFFFFu

/* A vertex map for dmc_encode to store in the file (docs/FORMAT.md,
 * "vmap"; read back with dmc_decoder_vertex_map): how the encoded vertices
 * go back to the vertex_count input vertices they were welded from
 * (dmc_weld), such as a glTF asset's vertices split at UV seams. Arrays are
 * borrowed for the call. */
typedef struct dmc_vertex_map_input {
    uint32_t vertex_count;     /* G input vertices, >= the animation's */
    const uint32_t *map;       /* G: the animation's vertex of input vertex g */
    const uint32_t *triangles; /* the animation's triangle count * 3 input-vertex
                                  indices: the animation's triangles are map of them */
    const float *texcoords;    /* G * 2 (u, v) to store, or NULL */
    uint32_t uv_bits;          /* their quantisation, 1..24 (with texcoords) */
    int keep_order;            /* 1: decoders output the G vertices in input
                                  order (about log2 G bits a vertex more);
                                  0: in an order of their own (first use by
                                  the decoder's triangles), input vertices
                                  equal in animation vertex and texcoords
                                  (bit for bit) become one, and those no
                                  triangle uses that share their animation
                                  vertex with another are dropped */
} dmc_vertex_map_input;
/* dmc_encode refuses a map with DMC_ERROR_INVALID_ARGUMENT (NULL arrays,
 * G out of range, uv_bits), DMC_ERROR_MISMATCH (map or triangles disagree
 * with the animation) or DMC_ERROR_BAD_DATA (texcoords not finite). */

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
    /* FAMC mode (docs/FORMAT.md, "FAMC"): the five step exponents of the
     * paper, each step l 2^-q (l the average edge length; q is coded in
     * whole 256ths of an octave, others are rounded to the nearest), and the
     * segmentation's threshold. Higher q: finer steps, more rate. */
    double famc_first;       /* the first frame's positions; default 4 */
    double famc_translation; /* the global translations' DCT coefficients; default 8 */
    double famc_transform;   /* the clusters' affine transforms' DCT coefficients; default 5 */
    double famc_weight;      /* the skinning weights (step 2^-q, no l); default 5 */
    double famc_residual;    /* the residuals' DCT coefficients; default 4 */
    double famc_threshold;   /* clusters merge while the cheapest merge's squared
                                fit error is at most threshold F l^2 (F the
                                segment's frames): higher, fewer clusters; >= 0,
                                default 3 */
    const dmc_vertex_map_input *vertex_map; /* stored after HEAD, or NULL (the
                                default). dmc_optimise ignores it: it does
                                not depend on k, QB or B, so rates there
                                exclude it */
    uint32_t part_values;    /* progressive streaming (docs/FORMAT.md, "PART"):
                                a segment's SEGM chunk ends after its first
                                basis vector, so that a decoder can show it
                                early, and PART chunks of at least this many
                                coded values (each basis vector brings 3F + V
                                + N; about 2 bits a value at the defaults)
                                and a quarter of the values before them
                                bring the rest, each a refinement; a segment
                                of fewer than twice as many values stays in
                                one chunk. 0 = the default, 16384 (0.2-0.35%
                                more rate on the shared sequences);
                                DMC_PART_VALUES_NONE = each segment in one
                                SEGM chunk, shown once all of it has arrived */
    uint32_t threads;        /* threads the encoder may run at once, the
                                caller's included: 0 or 1 = the caller's
                                alone (the default); more than 64 act as 64.
                                The bytes are the same for any count: each
                                thread writes outputs of its own (a block of
                                vertices of the projection, a basis column
                                of the quantisers and the solves) and every
                                sum keeps its order. With more than one, the
                                allocator is called from those threads */
    uint32_t patch_vertices; /* Laplacian mode: the Laplacian is cut into
                                connected patches of about this many vertices
                                (docs/FORMAT.md "Patches"), solved one by one,
                                so decoding and encoding time and memory grow
                                linearly with the mesh; the seams cost a little
                                rate. 0 = automatic (the default):
                                DMC_PATCH_VERTICES_AUTO on meshes of at least
                                twice as many vertices, else none; else at
                                least 256, and a value >= the vertex count
                                (DMC_PATCH_VERTICES_NONE) cuts nothing */
} dmc_encoder_params;

#define DMC_PART_VALUES_NONE UINT32_MAX
#define DMC_PATCH_VERTICES_AUTO 16384u
#define DMC_PATCH_VERTICES_NONE UINT32_MAX

void dmc_encoder_params_default(dmc_encoder_params *params);

/* What an encoding produced, in bytes. */
typedef struct dmc_encode_stats {
    uint64_t total_bytes;
    uint64_t header_bytes;        /* signature and HEAD chunk */
    uint64_t vertex_map_bytes;    /* vmap chunk (0 without params->vertex_map) */
    uint64_t connectivity_bytes;  /* CONN chunk */
    uint64_t permutation_bytes;   /* PERM chunk (0 without keep_order) */
    uint64_t anchor_bytes;        /* ANCH chunk, the anchor list (0 in Coddyc mode) */
    uint64_t segment_bytes;       /* all SEGM chunks */
    uint64_t mean_basis_bytes;    /* of which mean and basis, estimated from the coder */
    uint32_t segment_count;
    uint32_t anchor_count;        /* after raising to the component count */
    uint32_t basis_count;         /* of the first segment (after clamping) */
    double average_edge_length;   /* l */
    uint32_t cluster_count;       /* FAMC mode: the first segment's clusters (else 0) */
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
/* FAMC mode: its five exponents (dmc_encoder_params.famc_*) */
#define DMC_RD_FIX_FAMC_FIRST 8u
#define DMC_RD_FIX_FAMC_TRANSLATION 16u
#define DMC_RD_FIX_FAMC_TRANSFORM 32u
#define DMC_RD_FIX_FAMC_WEIGHT 64u
#define DMC_RD_FIX_FAMC_RESIDUAL 128u
#define DMC_RD_FIX_FAMC_ALL 248u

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
 * In FAMC mode (params->mode) the search is over its five exponents
 * (famc_first .. famc_residual, returned rounded to the 256ths the stream
 * holds; fixed bits DMC_RD_FIX_FAMC_*, the Laplacian ones refused), each
 * invocation codes every segment with the FAMC encoder, and the polish
 * moves the residuals' exponent (or the transforms'); the progress
 * callback's k and qb are then those two and basis_count 0.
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
 * In FAMC mode: the residuals' exponent from its start - 2 to + 2 in
 * steps of 0.5, the transforms' and the first frame's one octave either
 * side (81 invocations). Slope and parameter constraints are refused (DMC_ERROR_INVALID_ARGUMENT);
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
    DMC_EVENT_SEGMENT = 2,   /* segment `segment` is decoded, all its basis vectors */
    DMC_EVENT_END = 3,       /* the whole file is decoded */
    DMC_EVENT_PREVIEW = 4    /* segment `segment` is showable with some of its basis vectors
                                (dmc_segment_view.basis_count of basis_total); more follow */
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
    uint32_t mode;          /* the coding mode, a dmc_mode */
} dmc_stream_info;

/* A decoded segment, in decoder vertex order: complete, or a preview
 * (DMC_EVENT_PREVIEW) from the basis vectors that have arrived so far,
 * which a later event refines in place. Positions of frame f (first_frame
 * <= f < first_frame + frame_count), local t = f - first_frame:
 *   p[v][a] = mean[a F + t] + sum_j features[j V + v] * basis[(a F + t) S + j]
 * (F = frame_count, j < B = basis_count, S = basis_stride, V = vertex
 * count; the sum in ascending j, in float), which is what
 * dmc_decoder_frame_positions computes and what a GPU can compute in a
 * vertex shader. Once complete, basis_count = basis_total = basis_stride
 * and the positions are those of a decode in one go, bit for bit; a
 * preview's positions are those of its first basis_count vectors (PCA
 * orders them by energy: a coarse version of the segment). Arrays borrowed
 * from the decoder, valid until the next dmc_decoder_next (a preview's
 * arrays move as vectors arrive) or the segment's release. */
typedef struct dmc_segment_view {
    uint32_t first_frame, frame_count, basis_count;
    const float *mean;     /* 3F */
    const float *basis;    /* 3F rows of basis_stride floats, the first basis_count used */
    const float *features; /* basis_count x V */
    uint32_t basis_total;  /* the segment's basis vectors B, when complete */
    uint32_t basis_stride;
    const float *positions; /* FAMC mode: the segment's positions themselves,
                               frame_count frames of V x 3 floats (frame t at
                               t V 3), with mean, basis and features NULL and
                               no basis vectors (FAMC segments arrive whole);
                               NULL in the other modes */
} dmc_segment_view;

dmc_status dmc_decoder_create(const dmc_allocator *allocator, dmc_decoder **out, dmc_error *err);
void dmc_decoder_destroy(dmc_decoder *decoder);

/* Caps the memory the decoder holds (its input buffer, tables, factors and
 * the segments it keeps; each block counted with 16 bytes of bookkeeping;
 * not the decoder object itself, under 1 KB) at `bytes`; 0, the default,
 * is no cap. A block that would pass it is refused before the allocator is
 * asked, and the decoder fails with DMC_ERROR_TOO_LARGE ("the file needs
 * more than the memory limit"; the error sticks), holding no more than the
 * cap. Release segments (dmc_decoder_release_segment) to stay under it on
 * long files. Call before the first dmc_decoder_push, else
 * DMC_ERROR_INVALID_ARGUMENT. */
dmc_status dmc_decoder_set_memory_limit(dmc_decoder *decoder, uint64_t bytes, dmc_error *err);
/* The bytes the decoder holds now and the most it has held, as the cap
 * counts them. Either pointer may be NULL. */
void dmc_decoder_memory(const dmc_decoder *decoder, uint64_t *current, uint64_t *peak);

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

/* After DMC_EVENT_HEADER: the file's vertex map (arrays borrowed from the
 * decoder), e.g. glTF vertices with UVs; positions of output vertex g are
 * those of decoder-order vertex map->source[g] (dmc_decoder_frame_positions
 * with original_order 0). Returns DMC_ERROR_INVALID_ARGUMENT (and zeroes
 * *map) when the file has no vmap chunk or the header is not decoded yet.
 * dmc_decode ignores the map (it outputs the coded vertices). */
dmc_status dmc_decoder_vertex_map(const dmc_decoder *decoder, dmc_vertex_map *map);

/* A decoded segment, or a preview of one (DMC_ERROR_INVALID_ARGUMENT if
 * not decoded or released). */
dmc_status dmc_decoder_segment(const dmc_decoder *decoder, uint32_t segment,
                               dmc_segment_view *view);
/* Drops a complete segment's arrays, so long files decode in bounded
 * memory (a segment still in preview is kept). */
void dmc_decoder_release_segment(dmc_decoder *decoder, uint32_t segment);

/* Writes frame `frame` (vertex_count * 3 floats) into out, in decoder
 * order or, with original_order and a file that carries it, in the input's
 * vertex order. The frame's segment must be decoded (or in preview: the
 * positions of its basis vectors so far) and not released.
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
