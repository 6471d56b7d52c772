/*
 * dmc_io.h - what an asset pipeline needs around the codec, in libdmc (not
 * in libdmc_dec): the PC2, MDD and OBJ readers and writers, glTF input and
 * baking, and welding (dmc_encode stores the map back to the welded
 * vertices: dmc_encoder_params.vertex_map).
 *
 * The conventions of dmc.h (errors, memory, lifetimes, ownership, threads,
 * units, layout) hold for every function here.
 */
#ifndef DMC_IO_H
#define DMC_IO_H

#include "dmc.h"

#ifdef __cplusplus
extern "C" {
#endif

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
 * (except glTF output, whose frames are kept until dmc_writer_finish).
 * Formats as dmc_write_animation; the file (every file, for an OBJ
 * sequence) appears under its name only when dmc_writer_finish succeeds
 * after all frame_count frames; otherwise nothing is left behind.
 * triangles (copied) are needed for OBJ output only and may be NULL.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (unknown format, bad pattern, zero
 * counts, bad timing), DMC_ERROR_IO, DMC_ERROR_OUT_OF_MEMORY. */
typedef struct dmc_writer dmc_writer;
dmc_status dmc_writer_create(const char *path, dmc_file_format format, uint32_t vertex_count,
                             uint32_t frame_count, dmc_timing timing, const uint32_t *triangles,
                             uint32_t triangle_count, dmc_writer **out, dmc_error *err);
/* Appends the next frame: vertex_count * 3 floats. Errors: DMC_ERROR_IO,
 * DMC_ERROR_INVALID_ARGUMENT (more frames than announced, or finished). */
dmc_status dmc_writer_frame(dmc_writer *writer, const float *positions, dmc_error *err);
/* Completes and publishes the file(s); DMC_ERROR_INVALID_ARGUMENT if frames
 * are missing or it was called before (then nothing is published), or
 * DMC_ERROR_IO. Only dmc_writer_destroy may follow. */
dmc_status dmc_writer_finish(dmc_writer *writer, dmc_error *err);
/* Frees the writer; what was not published by dmc_writer_finish is
 * removed. Accepts NULL. */
void dmc_writer_destroy(dmc_writer *writer);
/* glTF output only: TEXCOORD_0 for every vertex (vertex_count * 2 floats,
 * copied), written with the mesh. Call before the first frame.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (not glTF, NULL), _OUT_OF_MEMORY. */
dmc_status dmc_writer_set_texcoords(dmc_writer *writer, const float *texcoords, dmc_error *err);
/* .glb output only: on = 1 writes the smaller GLB (dmcdec --compress): the
 * same frames as morph targets with per-frame normals, positions on a
 * grid of 2^14 - 1 steps over the largest extent of all frames, as
 * gltfpack's default (the node's translation and scale restore it; error
 * at most half a step per axis),
 * normals as normalised bytes, every vertex and index view compressed
 * with meshopt, a LINEAR weights animation; it requires
 * KHR_mesh_quantization and EXT_meshopt_compression (three.js with its
 * MeshoptDecoder, Babylon.js, gltfpack's users read it). Call before
 * dmc_writer_finish. Errors: DMC_ERROR_INVALID_ARGUMENT (not .glb, no
 * triangles). */
dmc_status dmc_writer_set_gltf_compression(dmc_writer *writer, int on, dmc_error *err);

/* ------------------------------------------------------------------------ */
/* glTF input (encoder side; libdmc links libtinygltf)                      */
/* ------------------------------------------------------------------------ */

/* A glTF 2.0 scene read for baking: .gltf with external, embedded (data
 * URI) or .glb buffers. Its "glTF vertices" are the vertices of every
 * triangle primitive of every mesh node of the default scene (or the first),
 * in depth-first node order from the scene's roots, primitives in order:
 * the index space of dmc_gltf_bake's output, the --convert PC2 and the
 * vertex map. Points and lines primitives are skipped with a warning
 * (dmc_gltf_warning), as long as a triangle primitive remains. Images are
 * not decoded.
 * Extensions: a file whose extensionsRequired names one dmc does not
 * implement is refused (the glTF specification says a loader must),
 * except those that change no geometry and no animation, which dmc
 * accepts and ignores: KHR_materials_* (anisotropy, clearcoat,
 * diffuse_transmission, dispersion, emissive_strength, ior, iridescence,
 * pbrSpecularGlossiness, sheen, specular, transmission, unlit, variants,
 * volume), KHR_texture_transform, KHR_texture_basisu, EXT_texture_webp,
 * EXT_texture_avif, MSFT_texture_dds, KHR_lights_punctual,
 * EXT_lights_image_based, KHR_xmp_json_ld and KHR_xmp. Extensions that
 * are only used (not required) are ignored. KHR_mesh_quantization,
 * EXT_meshopt_compression (and KHR_meshopt_compression, the same layout;
 * the vertex codec's version 0 only) and KHR_draco_mesh_compression
 * (without morph targets) are decoded (docs/GLTF.md).
 * Errors: DMC_ERROR_IO, DMC_ERROR_FORMAT (not glTF, broken JSON or GLB,
 * an accessor that points outside its buffer or has the wrong type, a
 * primitive mode glTF does not define), DMC_ERROR_BAD_DATA (no mesh node,
 * a skinned mesh on a node without a skin or a skin on a mesh without
 * JOINTS_0, indices out of range, key times not increasing),
 * DMC_ERROR_UNSUPPORTED (a required extension dmc does not implement,
 * named in the message; a meshopt codec version or filter, or a Draco
 * primitive with morph targets, that dmc cannot decode; a scene of
 * only points and lines; sparse accessors are read), DMC_ERROR_TOO_LARGE,
 * DMC_ERROR_OUT_OF_MEMORY. A file with no animation opens (so it can be
 * listed); baking it fails. */
typedef struct dmc_gltf dmc_gltf;
dmc_status dmc_gltf_create(const char *path, const dmc_allocator *allocator, dmc_gltf **out,
                           dmc_error *err);
/* The same from memory: GLB or glTF JSON (told apart by the GLB magic).
 * External buffers are looked up relative to base_dir (NULL: refused).
 * name is used in messages (may be NULL). */
dmc_status dmc_gltf_create_from_memory(const uint8_t *data, size_t size, const char *base_dir,
                                       const char *name, const dmc_allocator *allocator,
                                       dmc_gltf **out, dmc_error *err);
/* Flags for dmc_gltf_create_with_flags. DMC_GLTF_CLIPS_ONLY: read the
 * clips' names and times only, from the JSON (the sampler inputs' min and max, which glTF
 * requires; the key times themselves, through the buffers, only where an
 * accessor lacks them), so that files whose meshes or buffers dmc cannot
 * read (unknown required extensions, meshopt codecs too new) can still
 * be listed. Such a handle has no vertices (counts 0) and cannot be
 * baked. */
#define DMC_GLTF_CLIPS_ONLY 1u
/* dmc_gltf_create and dmc_gltf_create_from_memory with flags (0: the
 * same as they). */
dmc_status dmc_gltf_create_with_flags(const char *path, uint32_t flags, const dmc_allocator *allocator,
                                      dmc_gltf **out, dmc_error *err);
dmc_status dmc_gltf_create_from_memory_with_flags(const uint8_t *data, size_t size, const char *base_dir,
                                                  const char *name, uint32_t flags,
                                                  const dmc_allocator *allocator, dmc_gltf **out,
                                                  dmc_error *err);
void dmc_gltf_destroy(dmc_gltf *gltf);

/* glTF vertices and triangles (over all mesh nodes). Read-only. */
uint32_t dmc_gltf_vertex_count(const dmc_gltf *gltf);
uint32_t dmc_gltf_triangle_count(const dmc_gltf *gltf);
/* What was read but left out, one sentence each naming the file and the
 * element (a points or lines primitive skipped, say): count, and warning
 * i (NULL past the count; borrowed). At most 16 are kept; a 17th says how
 * many more there were. */
uint32_t dmc_gltf_warning_count(const dmc_gltf *gltf);
const char *dmc_gltf_warning(const dmc_gltf *gltf, uint32_t i);
/* TEXCOORD_0 of every glTF vertex (vertex_count * 2 floats, borrowed), or
 * NULL when some primitive has none. */
const float *dmc_gltf_texcoords(const dmc_gltf *gltf);

/* Animation clips: count, name ("" when unnamed; NULL past the count),
 * first and last key time in seconds. */
uint32_t dmc_gltf_clip_count(const dmc_gltf *gltf);
const char *dmc_gltf_clip_name(const dmc_gltf *gltf, uint32_t clip);
double dmc_gltf_clip_start(const dmc_gltf *gltf, uint32_t clip);
double dmc_gltf_clip_end(const dmc_gltf *gltf, uint32_t clip);
/* Finds a clip: a clip whose name is exactly name_or_index first, else
 * the clip of that decimal index (digits only). So a clip named "1" wins
 * over index 1; dmcenc --clip warns when the argument names one clip and
 * indexes another. Errors:
 * DMC_ERROR_BAD_DATA (the file has no animation), DMC_ERROR_INVALID_ARGUMENT
 * (no such clip; the message lists the names). */
dmc_status dmc_gltf_find_clip(const dmc_gltf *gltf, const char *name_or_index, uint32_t *clip,
                              dmc_error *err);

/* Bakes clip `clip` into world-space positions of the glTF vertices (units
 * of the file, metres by convention) with the glTF triangles, counter-
 * clockwise: a mesh node whose world matrix has a negative determinant
 * (a mirror, such as scale -1) at the first frame has its triangles
 * turned (corners 1 and 2 swapped), as glTF says its faces are clockwise.
 * fps > 0: frames at start + i / fps for i = 0 .. ceil((end - start) fps)
 * (to 1e-4 frame), the last one at the clip's end exactly, so that the
 * end pose is in (the timing, uniform, then puts it at most one frame
 * after the end, as gltfpack's resampling does);
 * fps == 0: one frame at every distinct key time (the timing's fps is then
 * (frames - 1) / duration, or 30 for one frame). The timing keeps the
 * clip's start: start_frame = start * fps (seconds = start_frame / fps),
 * sampling 1. Per frame: node TRS from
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

/* Welding: vertices that stay together in every frame become one. glTF
 * splits vertices at UV and normal seams; the codec wants the mesh they
 * belong to (the vertex map keeps the seams). Exporters do not always
 * give the copies equal positions (skin weights rounded differently on
 * each side of a seam), hence the tolerance, a fraction of the diagonal of
 * the box holding every frame: a vertex joins the first earlier welded
 * vertex whose first input vertex is within tolerance x diagonal of it in
 * every frame (never one holding another corner of one of its triangles,
 * unless equal bit for bit; copies equal bit for bit always weld), found
 * through a grid in O(n log n); a welded vertex has the positions of its
 * first input vertex, so none moves by more than the tolerance.
 * tolerance 0: positions equal bit for bit (-0 == 0) in every frame.
 * map[v] (animation's vertex_count entries) gets the welded index of input
 * vertex v; welded vertices are numbered in order of their first input
 * vertex. The welded animation has the input's triangles through map (same
 * order and count; one is degenerate only where two of its corners are
 * equal bit for bit in every frame) and
 * timing. Deterministic. Errors: DMC_ERROR_INVALID_ARGUMENT (NULL,
 * tolerance not in 0..DMC_WELD_TOLERANCE_MAX), DMC_ERROR_OUT_OF_MEMORY. */
#define DMC_WELD_TOLERANCE_DEFAULT 1e-5 /* dmcenc's default */
#define DMC_WELD_TOLERANCE_MAX 1e-2
dmc_status dmc_weld(const dmc_animation *animation, double tolerance, const dmc_allocator *allocator,
                    dmc_animation **welded, uint32_t *map, dmc_error *err);

/* ------------------------------------------------------------------------ */
/* glTF output that keeps the scene (dmcenc model.glb -o model.dmc.glb)     */
/* ------------------------------------------------------------------------ */

/* One clip's .dmc stream for dmc_gltf_write_scene. The caller encodes it
 * from dmc_gltf_bake's frames of `clip` (uniform: fps > 0) with a vertex
 * map in glTF vertex order (dmc_vertex_map_input.keep_order = 1), so that
 * decoded output vertex g is glTF vertex g; the writer checks the stream's
 * vmap chunk for that. The writer fills the last two fields. */
typedef struct dmc_gltf_stream {
    uint32_t clip;            /* the glTF animation whose vertex animation it holds */
    const uint8_t *data;      /* the .dmc bytes (borrowed) */
    size_t size;
    dmc_timing timing;        /* the bake's (fps > 0, start_frame = start x fps) */
    uint32_t frame_count;
    /* out: 1 when the file carries the stream and the clip's channels that
     * only moved the streamed vertices are removed; 0 when the stream is
     * not smaller than the animation data it would replace (a skinned
     * character's keyframes are compact), and the clip keeps its glTF
     * animation */
    int streamed;
    /* out: the bytes the file saves by leaving that animation data out,
     * the stream's own bytes not counted (keyframes, and morph targets
     * that only served streamed clips) */
    uint64_t replaced_bytes;
} dmc_gltf_stream;

/* What dmc_gltf_write_scene wrote. */
#define DMC_GLTF_SCENE_MAX_NOTES 4
typedef struct dmc_gltf_scene_report {
    uint64_t source_bytes;    /* the source file, its external buffers and images */
    uint64_t output_bytes;
    uint32_t note_count;      /* things left as they were, one sentence each */
    char notes[DMC_GLTF_SCENE_MAX_NOTES][240];
} dmc_gltf_scene_report;

/* Writes the glTF at source_path (read again, byte for byte; `gltf` is its
 * dmc_gltf_create handle, for the vertex layout and mirrored nodes) to
 * out_path (GLB when it ends in .glb, else .gltf with one embedded buffer)
 * with everything it had (nodes, meshes, materials, textures, images byte
 * for byte, skins, cameras, extensions, extras, other animations) and, for
 * each stream that is smaller than what it replaces, the stream in a
 * buffer view referenced by the DMC_vertex_animation extension (in
 * extensionsUsed, not extensionsRequired; docs/GLTF_EXTENSION.md). The
 * clip's channels whose only effect is on streamed vertices are removed
 * (an animation left without channels goes), then the morph targets that
 * only those channels used (default weights 0), then the accessors and
 * buffer views nothing references any more (not when the file uses an
 * extension dmc does not know, which could refer to them by index: a
 * note says so). Buffers are merged into one; a GLB also takes the images
 * that were data URIs or external files (same bytes). Written atomically.
 * Errors: DMC_ERROR_INVALID_ARGUMENT (NULL, no stream, fps 0, a clip out
 * of range or twice), DMC_ERROR_MISMATCH (a stream without a vmap chunk in
 * glTF order of the scene's vertex count), DMC_ERROR_IO, DMC_ERROR_FORMAT
 * (the source's JSON, GLB chunks, buffers or URIs are broken),
 * DMC_ERROR_UNSUPPORTED (meshopt-compressed buffer views),
 * DMC_ERROR_TOO_LARGE, DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_gltf_write_scene(const dmc_gltf *gltf, const char *source_path, const char *out_path,
                                dmc_gltf_stream *streams, uint32_t stream_count,
                                dmc_gltf_scene_report *report, dmc_error *err);

/* dmcdec model.dmc.glb -o out.glb (c/io/gltf_scene.cpp, docs/GLTF.md): the
 * scene of a file with DMC_vertex_animation streams (what
 * dmc_gltf_write_scene writes) written back to out_path as a GLB without
 * the extension, each stream's frames morph targets of its target
 * primitives (in their own space at the rest pose, so skins and the other
 * clips still work) driven by LINEAR weights in the stream's clip. plain:
 * float views; else quantised, meshopt-compressed target views
 * (EXT_meshopt_compression and KHR_mesh_quantization required). Errors:
 * DMC_ERROR_INVALID_ARGUMENT (NULL), DMC_ERROR_FORMAT (no streams, broken
 * JSON), DMC_ERROR_BAD_DATA (a stream that does not decode or fit its
 * targets), DMC_ERROR_UNSUPPORTED, DMC_ERROR_TOO_LARGE, DMC_ERROR_IO,
 * DMC_ERROR_OUT_OF_MEMORY. */
dmc_status dmc_gltf_unstream_scene(const char *in_path, const char *out_path, int plain, dmc_error *err);

#ifdef __cplusplus
}
#endif

#endif /* DMC_IO_H */
