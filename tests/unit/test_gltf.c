/*
 * test_gltf.c - glTF in and out: the baking math against hand-computed
 * values, small glTF files written here (node animation with LINEAR, STEP
 * and CUBICSPLINE, hierarchies, every kind of bad input), the shared assets
 * (SimpleSkin and AnimatedMorphCube frames computed independently of the
 * baker, rest pose against bind pose, bounds and symmetry of the
 * characters, welding counts), the vmap chunk through encoder and decoder
 * (also corrupted), the glTF writer read back by the reader, and compressed
 * storage: KHR_mesh_quantization and EXT_meshopt_compression files made here
 * (with libmeshoptimizer's encoder), hostile views and broken Draco
 * primitives (Draco decoding itself: tests/cli/test_gltf_compressed.sh).
 */
#include "testutil.h"

#include <sys/resource.h>

#include <meshoptimizer.h>

#include "gltf_bake.h"
#include "io_gltf.h"

#define PI 3.14159265358979323846

/* ---- helpers ------------------------------------------------------------------------- */

static void base64(const uint8_t *in, size_t n, char *out)
{
    static const char t[] = "ABCDEFGHIJKLMNOPQRSTUVWXYZabcdefghijklmnopqrstuvwxyz0123456789+/";
    size_t i, o = 0;
    for (i = 0; i < n; i += 3) {
        uint32_t v = (uint32_t)in[i] << 16 | (i + 1 < n ? (uint32_t)in[i + 1] << 8 : 0) | (i + 2 < n ? in[i + 2] : 0);
        out[o++] = t[v >> 18 & 63];
        out[o++] = t[v >> 12 & 63];
        out[o++] = i + 1 < n ? t[v >> 6 & 63] : '=';
        out[o++] = i + 2 < n ? t[v & 63] : '=';
    }
    out[o] = 0;
}

/* The test buffer: a triangle, its indices, two key times, translation,
 * CUBICSPLINE and rotation outputs, two later key times (1/24 s and 2 s,
 * CesiumMan's range elsewhere) (offsets in the JSON below). */
static size_t test_blob(uint8_t *b)
{
    static const float late[2] = {1.0f / 24, 2};
    static const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    static const uint16_t idx[4] = {0, 1, 2, 0};
    static const float times[2] = {0, 1};
    static const float trans[6] = {0, 0, 0, 2, 0, 0};
    /* key 0: in, value, out; key 1: in, value, out */
    static const float cubic[18] = {0, 0, 0, 0, 0, 0, 3, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0};
    const float rot[8] = {0, 0, 0, 1, 0, 0, (float)sin(PI / 4), (float)cos(PI / 4)};
    memcpy(b, pos, 36);
    memcpy(b + 36, idx, 8);
    memcpy(b + 44, times, 8);
    memcpy(b + 52, trans, 24);
    memcpy(b + 76, cubic, 72);
    memcpy(b + 148, rot, 32);
    memcpy(b + 180, late, 8);
    return 188;
}

#define ACCESSORS                                                                                                   \
    "[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"                                     \
    "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"},"                                    \
    "{\"bufferView\":2,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\"},"                                    \
    "{\"bufferView\":3,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"},"                                      \
    "{\"bufferView\":4,\"componentType\":5126,\"count\":6,\"type\":\"VEC3\"},"                                      \
    "{\"bufferView\":5,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"}]"
/* ACCESSORS plus joints (6: bytes of the positions, all joint 0 but the
 * last) and weights (7) */
#define SKIN_ACCESSORS                                                                                              \
    "[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"                                     \
    "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"},{\"bufferView\":2,\"componentType\":5126," \
    "\"count\":2,\"type\":\"SCALAR\"},{\"bufferView\":3,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"},"         \
    "{\"bufferView\":4,\"componentType\":5126,\"count\":6,\"type\":\"VEC3\"},"                                      \
    "{\"bufferView\":5,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"},"                                      \
    "{\"bufferView\":0,\"componentType\":5121,\"count\":3,\"type\":\"VEC4\"},"                                      \
    "{\"bufferView\":4,\"componentType\":5126,\"count\":3,\"type\":\"VEC4\"}]"
#define ONE_NODE "[{\"mesh\":0}]"
#define PRIM "{\"attributes\":{\"POSITION\":0},\"indices\":1}"
#define ANIM(path, sampler_out, interp)                                                                              \
    "[{\"name\":\"move\",\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":\"" path "\"}}],"              \
    "\"samplers\":[{\"input\":2,\"output\":" sampler_out ",\"interpolation\":\"" interp "\"}]}]"

/* A glTF JSON document around the test buffer. */
static char *make_gltf(const char *top, const char *nodes, const char *prim, const char *accessors, const char *anims)
{
    uint8_t blob[256];
    char b64[400];
    size_t n = test_blob(blob), cap = 8192;
    char *json = malloc(cap);
    assert_non_null(json);
    base64(blob, n, b64);
    snprintf(json, cap,
             "{\"asset\":{\"version\":\"2.0\"}%s,\"scenes\":[{\"nodes\":[0]}],\"nodes\":%s,"
             "\"meshes\":[{\"primitives\":[%s]}],"
             "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"data:application/octet-stream;base64,%s\"}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,"
             "\"byteLength\":6},{\"buffer\":0,\"byteOffset\":44,\"byteLength\":8},{\"buffer\":0,\"byteOffset\":52,"
             "\"byteLength\":24},{\"buffer\":0,\"byteOffset\":76,\"byteLength\":72},{\"buffer\":0,\"byteOffset\":148,"
             "\"byteLength\":32},{\"buffer\":0,\"byteOffset\":180,\"byteLength\":8}],\"accessors\":%s%s%s}",
             top, nodes, prim, n, b64, accessors, anims ? ",\"animations\":" : "", anims ? anims : "");
    return json;
}

static dmc_status open_json(const char *json, dmc_gltf **g, dmc_error *err)
{
    return dmc_gltf_create_from_memory((const uint8_t *)json, strlen(json), NULL, "test.gltf", NULL, g, err);
}

/* Bakes a JSON glTF at `fps`, asserting success. */
static dmc_animation *bake_json(const char *json, double fps)
{
    dmc_gltf *g = NULL;
    dmc_animation *a = NULL;
    dmc_error err = {0};
    if (open_json(json, &g, &err) != DMC_OK)
        fail_msg("open: %s", err.message);
    if (dmc_gltf_bake(g, 0, fps, NULL, &a, &err) != DMC_OK)
        fail_msg("bake: %s", err.message);
    dmc_gltf_destroy(g);
    return a;
}

static void assert_vec(const float *got, double x, double y, double z, double tol)
{
    if (fabs(got[0] - x) > tol || fabs(got[1] - y) > tol || fabs(got[2] - z) > tol)
        fail_msg("got (%.7g, %.7g, %.7g), want (%.7g, %.7g, %.7g)", got[0], got[1], got[2], x, y, z);
}

static dmc_gltf *open_shared(const char *rel)
{
    char path[4200];
    dmc_gltf *g = NULL;
    dmc_error err = {0};
    shared_path(path, sizeof path, rel);
    if (dmc_gltf_create(path, NULL, &g, &err) != DMC_OK)
        fail_msg("%s", err.message);
    return g;
}

/* An accessor's count is checked against the bytes that hold it before
 * anything is allocated for it: 2^28 elements claimed in a 36-byte buffer
 * view, or 2^27 without a buffer view in a file of 188 buffer bytes, are
 * refused without the gigabytes they claim (the peak RSS grows by less than
 * 64 MB; this test runs first, so the peak is its own). */
static void test_counts_before_allocation(void **state)
{
    static const char *past_view =
        "[{\"bufferView\":0,\"componentType\":5126,\"count\":268435456,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}]";
    static const char *no_view =
        "[{\"componentType\":5126,\"count\":134217728,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}]";
    struct rusage before, after;
    dmc_gltf *g = NULL;
    dmc_error err = {0};
    char *json;
    (void)state;
    getrusage(RUSAGE_SELF, &before);
    json = make_gltf("", ONE_NODE, PRIM, past_view, NULL);
    assert_int_equal(open_json(json, &g, &err), DMC_ERROR_FORMAT);
    assert_non_null(strstr(err.message, "accessor 0 (268435456 elements at byte 0) runs past its buffer view"));
    assert_null(g);
    free(json);
    json = make_gltf("", ONE_NODE, PRIM, no_view, NULL);
    assert_int_equal(open_json(json, &g, &err), DMC_ERROR_TOO_LARGE);
    assert_non_null(strstr(err.message, "without a buffer view, more than the file's"));
    free(json);
    getrusage(RUSAGE_SELF, &after);
    print_message("peak RSS %ld KB -> %ld KB\n", before.ru_maxrss, after.ru_maxrss);
    assert_true(after.ru_maxrss - before.ru_maxrss < 64 * 1024);
}

/* ---- math ------------------------------------------------------------------------------- */

static void test_slerp(void **state)
{
    double a[4] = {0, 0, 0, 1}, b[4] = {0, 0, sin(PI / 4), cos(PI / 4)}, nb[4], q[4];
    int i;
    (void)state;
    /* a fifth of the way from 0 to 90 degrees about z is 18 degrees */
    dmc_quat_slerp(a, b, 0.2, q);
    assert_true(fabs(q[2] - sin(PI / 20)) < 1e-12 && fabs(q[3] - cos(PI / 20)) < 1e-12);
    /* -b is the same rotation: the shorter arc gives the same result up to sign */
    for (i = 0; i < 4; i++)
        nb[i] = -b[i];
    dmc_quat_slerp(a, nb, 0.2, q);
    assert_true(fabs(fabs(q[2]) - sin(PI / 20)) < 1e-12 && fabs(fabs(q[3]) - cos(PI / 20)) < 1e-12);
    assert_true(q[2] * q[3] > 0);
}

static void test_trs(void **state)
{
    double t[3] = {1, 2, 3}, r[4] = {0, 0, sin(PI / 4), cos(PI / 4)}, s[3] = {2, 3, 4}, m[16], p[4] = {1, 1, 1, 1};
    double out[3];
    int i;
    (void)state;
    dmc_mat4_trs(t, r, s, m);
    /* S: (2, 3, 4); R (90 degrees about z): (-3, 2, 4); T: (-2, 4, 7) */
    for (i = 0; i < 3; i++)
        out[i] = m[i] * p[0] + m[4 + i] * p[1] + m[8 + i] * p[2] + m[12 + i];
    assert_true(fabs(out[0] + 2) < 1e-12 && fabs(out[1] - 4) < 1e-12 && fabs(out[2] - 7) < 1e-12);
}

static void test_samplers(void **state)
{
    float times[2] = {0, 1}, lin[6] = {0, 0, 0, 2, 4, 6};
    float cubic[18] = {0, 0, 0, 0, 0, 0, 3, 0, 0, 0, 0, 0, 1, 0, 0, 0, 0, 0};
    dmc_gltf_sampler s = {2, 3, DMC_GLTF_LINEAR, times, lin};
    double v[3];
    (void)state;
    dmc_gltf_sample(&s, 0.25, 0, v);
    assert_true(fabs(v[0] - 0.5) < 1e-12 && fabs(v[1] - 1) < 1e-12 && fabs(v[2] - 1.5) < 1e-12);
    dmc_gltf_sample(&s, -1, 0, v); /* clamped to the first key */
    assert_true(v[0] == 0);
    dmc_gltf_sample(&s, 7, 0, v); /* and the last */
    assert_true(v[0] == 2);
    s.interpolation = DMC_GLTF_STEP;
    dmc_gltf_sample(&s, 0.99, 0, v);
    assert_true(v[0] == 0);
    dmc_gltf_sample(&s, 1.0, 0, v);
    assert_true(v[0] == 2);
    /* Hermite from 0 (out-tangent 3) to 1 (in-tangent 0), interval 1:
     * p(1/2) = (1/8) * 3 + 1/2 = 0.875; p(1/4) = (9/64) * 3 + 5/32 */
    s.interpolation = DMC_GLTF_CUBICSPLINE;
    s.values = cubic;
    dmc_gltf_sample(&s, 0.5, 0, v);
    assert_true(fabs(v[0] - 0.875) < 1e-12);
    dmc_gltf_sample(&s, 0.25, 0, v);
    assert_true(fabs(v[0] - (27.0 / 64 + 5.0 / 32)) < 1e-12);
    dmc_gltf_sample(&s, 1.5, 0, v); /* after the end: the last value, not a tangent */
    assert_true(v[0] == 1);
}

/* ---- small files --------------------------------------------------------------------- */

static void test_translation_interpolations(void **state)
{
    static const char *interp[3] = {"LINEAR", "STEP", "CUBICSPLINE"};
    int k;
    (void)state;
    for (k = 0; k < 3; k++) {
        char anim[512];
        char *json;
        dmc_animation *a;
        const float *p;
        snprintf(anim, sizeof anim,
                 "[{\"name\":\"move\",\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":\"translation\"}}],"
                 "\"samplers\":[{\"input\":2,\"output\":%d,\"interpolation\":\"%s\"}]}]",
                 k == 2 ? 4 : 3, interp[k]);
        json = make_gltf("", ONE_NODE, PRIM, ACCESSORS, anim);
        a = bake_json(json, 4); /* frames at 0, 0.25, 0.5, 0.75, 1 */
        assert_int_equal(dmc_animation_frame_count(a), 5);
        assert_int_equal(dmc_animation_vertex_count(a), 3);
        assert_int_equal(dmc_animation_triangle_count(a), 1);
        p = dmc_animation_positions_const(a);
        /* vertex 1 is (1, 0, 0) plus the translation at t = 0.5 */
        if (k == 0)
            assert_vec(p + 2 * 9 + 3, 2, 0, 0, 1e-6);       /* 0 + (2 - 0) / 2 */
        else if (k == 1)
            assert_vec(p + 2 * 9 + 3, 1, 0, 0, 1e-6);       /* still key 0 */
        else
            assert_vec(p + 2 * 9 + 3, 1.875, 0, 0, 1e-6);   /* the Hermite value 0.875 */
        assert_vec(p + 4 * 9 + 3, k == 2 ? 2 : 3, 0, 0, 1e-6); /* the last key */
        dmc_animation_destroy(a);
        free(json);
    }
}

static void test_hierarchy_and_keys(void **state)
{
    /* a parent turning about z from 0 to 90 degrees, a child moved by 1 in x */
    const char *nodes = "[{\"children\":[1]},{\"mesh\":0,\"translation\":[1,0,0]}]";
    char *json = make_gltf("", nodes, PRIM, ACCESSORS, ANIM("rotation", "5", "LINEAR"));
    dmc_animation *a = bake_json(json, 0); /* --fps keys: the two key times */
    const float *p = dmc_animation_positions_const(a);
    (void)state;
    assert_int_equal(dmc_animation_frame_count(a), 2);
    assert_vec(p, 1, 0, 0, 1e-6);         /* t = 0: only the translation */
    assert_vec(p + 9, 0, 1, 0, 1e-6);     /* t = 1: (1, 0, 0) turned 90 degrees */
    assert_vec(p + 9 + 3, 0, 2, 0, 1e-6);
    assert_vec(p + 9 + 6, -1, 1, 0, 1e-6);
    assert_rel_close(dmc_animation_timing(a).fps, 1.0, 1e-9); /* (2 - 1) frames / 1 s */
    dmc_animation_destroy(a);
    free(json);
}

static void test_fps_frames(void **state)
{
    char *json = make_gltf("", ONE_NODE, PRIM, ACCESSORS, ANIM("translation", "3", "LINEAR"));
    dmc_animation *a = bake_json(json, 30);
    (void)state;
    assert_int_equal(dmc_animation_frame_count(a), 31); /* 0, 1/30, ..., 1 */
    assert_rel_close(dmc_animation_timing(a).fps, 30, 1e-12);
    dmc_animation_destroy(a);
    free(json);
}

/* Every kind of bad input: an error naming the reason, no crash. */
static void expect_open_error(const char *json, dmc_status want, const char *reason)
{
    dmc_gltf *g = NULL;
    dmc_error err = {0};
    dmc_status st = open_json(json, &g, &err);
    if (g)
        fail_msg("opened, but should fail with \"%s\"", reason);
    if (st != want || !strstr(err.message, reason))
        fail_msg("got %s \"%s\", want %s with \"%s\"", dmc_status_string(st), err.message, dmc_status_string(want),
                 reason);
}

/* The same with the whole message. */
static void expect_open_message(const char *json, dmc_status want, const char *message)
{
    dmc_gltf *g = NULL;
    dmc_error err = {0};
    dmc_status st = open_json(json, &g, &err);
    if (g)
        fail_msg("opened, but should fail with \"%s\"", message);
    if (st != want || strcmp(err.message, message))
        fail_msg("got %s \"%s\", want %s \"%s\"", dmc_status_string(st), err.message, dmc_status_string(want),
                 message);
}

static void test_bad_inputs(void **state)
{
    static const char *broken_count =
        "[{\"bufferView\":0,\"componentType\":5126,\"count\":30,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}]";
    static const char *missing_view =
        "[{\"bufferView\":9,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}]";
    static const char *wrong_type =
        "[{\"bufferView\":0,\"componentType\":5126,\"count\":9,\"type\":\"SCALAR\"},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}]";
    static const char *sparse =
        "[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"sparse\":{\"count\":5,"
        "\"indices\":{\"bufferView\":1,\"componentType\":5123},\"values\":{\"bufferView\":0}}},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}]";
    static const char *sparse_order =
        "[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"sparse\":{\"count\":2,"
        "\"indices\":{\"bufferView\":5,\"byteOffset\":14,\"componentType\":5121},\"values\":{\"bufferView\":0}}},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}]";
    static const char *big_index =
        "[{\"bufferView\":0,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"}]";
    static const char *decreasing =
        "[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"},"
        "{\"bufferView\":3,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\",\"byteOffset\":12},"
        "{\"bufferView\":3,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"}]";
    char *json;
    dmc_gltf *g = NULL;
    dmc_animation *a = NULL;
    dmc_error err = {0};
    (void)state;

    /* no mesh node */
    json = make_gltf("", "[{}]", PRIM, ACCESSORS, NULL);
    expect_open_error(json, DMC_ERROR_BAD_DATA, "no mesh node");
    free(json);
    /* a skin that does not exist, and joints on a node without a skin */
    json = make_gltf("", "[{\"mesh\":0,\"skin\":3}]", PRIM, ACCESSORS, NULL);
    expect_open_error(json, DMC_ERROR_BAD_DATA, "skin 3, which does not exist");
    free(json);
    json = make_gltf("", ONE_NODE, "{\"attributes\":{\"POSITION\":0,\"JOINTS_0\":5},\"indices\":1}", ACCESSORS,
                     NULL);
    expect_open_error(json, DMC_ERROR_FORMAT, "JOINTS_0 without WEIGHTS_0");
    free(json);
    json = make_gltf("", ONE_NODE, "{\"attributes\":{\"POSITION\":0,\"JOINTS_0\":6,\"WEIGHTS_0\":7},\"indices\":1}",
                     SKIN_ACCESSORS, NULL);
    expect_open_error(json, DMC_ERROR_BAD_DATA, "but the node has no skin");
    free(json);
    json = make_gltf(",\"skins\":[{\"joints\":[0]}]", "[{\"mesh\":0,\"skin\":0}]", PRIM, ACCESSORS, NULL);
    expect_open_error(json, DMC_ERROR_BAD_DATA, "has no JOINTS_0/WEIGHTS_0");
    free(json);
    /* Draco primitives (their decoding: tests/cli/test_gltf_compressed.sh) */
    json = make_gltf(",\"extensionsUsed\":[\"KHR_draco_mesh_compression\"],\"extensionsRequired\":[\"KHR_draco_mesh_compression\"]",
                     ONE_NODE, "{\"attributes\":{\"POSITION\":0},\"indices\":1,\"extensions\":{\"KHR_draco_mesh_compression\":"
                     "{\"bufferView\":0,\"attributes\":{\"POSITION\":0}}}}", ACCESSORS, NULL);
    expect_open_error(json, DMC_ERROR_BAD_DATA, "mesh 0 primitive 0 (Draco): Draco cannot decode its 36 bytes: ");
    free(json);
    json = make_gltf("", ONE_NODE, "{\"attributes\":{\"POSITION\":0},\"extensions\":{\"KHR_draco_mesh_compression\":"
                     "{\"attributes\":{\"POSITION\":0}}}}", ACCESSORS, NULL);
    expect_open_error(json, DMC_ERROR_FORMAT, "mesh 0 primitive 0 (Draco): its extension has no bufferView or no attributes");
    free(json);
    json = make_gltf("", ONE_NODE, "{\"attributes\":{\"POSITION\":0},\"indices\":9,\"extensions\":{\"KHR_draco_mesh_compression\":"
                     "{\"bufferView\":0,\"attributes\":{\"POSITION\":0}}}}", ACCESSORS, NULL);
    expect_open_error(json, DMC_ERROR_FORMAT, "mesh 0 primitive 0 (Draco): its indices accessor does not exist");
    free(json);
    json = make_gltf("", ONE_NODE, "{\"attributes\":{\"POSITION\":0},\"targets\":[{\"POSITION\":0}],\"extensions\":"
                     "{\"KHR_draco_mesh_compression\":{\"bufferView\":0,\"attributes\":{\"POSITION\":0}}}}", ACCESSORS, NULL);
    expect_open_error(json, DMC_ERROR_UNSUPPORTED, "has morph targets, which Draco does not compress");
    free(json);
    /* a declared point count the compressed bytes cannot pay for */
    json = make_gltf("", ONE_NODE, "{\"attributes\":{\"POSITION\":6},\"extensions\":{\"KHR_draco_mesh_compression\":"
                     "{\"bufferView\":0,\"attributes\":{\"POSITION\":0}}}}",
                     "[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
                     "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"},"
                     "{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
                     "{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
                     "{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
                     "{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
                     "{\"componentType\":5126,\"count\":100000,\"type\":\"VEC3\"}]", NULL);
    expect_open_error(json, DMC_ERROR_TOO_LARGE, "100000 points and 0 indices from 36 compressed bytes");
    free(json);
    /* broken accessors */
    json = make_gltf("", ONE_NODE, PRIM, broken_count, NULL);
    expect_open_error(json, DMC_ERROR_FORMAT, "runs past its buffer view");
    free(json);
    json = make_gltf("", ONE_NODE, PRIM, missing_view, NULL);
    expect_open_error(json, DMC_ERROR_FORMAT, "buffer view 9 does not exist");
    free(json);
    json = make_gltf("", ONE_NODE, PRIM, wrong_type, NULL);
    expect_open_error(json, DMC_ERROR_FORMAT, "not allowed here");
    free(json);
    json = make_gltf("", ONE_NODE, PRIM, sparse, NULL);
    expect_open_error(json, DMC_ERROR_FORMAT, "sparse count 5");
    free(json);
    json = make_gltf("", ONE_NODE, PRIM, sparse_order, NULL); /* indices (128, 63): not increasing */
    expect_open_error(json, DMC_ERROR_FORMAT, "out of order");
    free(json);
    json = make_gltf("", ONE_NODE, PRIM, big_index, NULL);
    expect_open_error(json, DMC_ERROR_BAD_DATA, "beyond its 2 vertices");
    free(json);
    /* only lines: nothing to code (with triangles beside them, they are
     * skipped: test_points_and_lines) */
    json = make_gltf("", ONE_NODE, "{\"attributes\":{\"POSITION\":0},\"indices\":1,\"mode\":1}", ACCESSORS, NULL);
    expect_open_message(json, DMC_ERROR_UNSUPPORTED,
                        "test.gltf: the scene's meshes have only points and lines (1 primitive); dmc codes triangle "
                        "meshes");
    free(json);
    json = make_gltf("", ONE_NODE, "{\"attributes\":{\"POSITION\":0},\"indices\":1,\"mode\":9}", ACCESSORS, NULL);
    expect_open_message(json, DMC_ERROR_FORMAT, "test.gltf: mesh 0 primitive 0 has mode 9, which glTF does not define");
    free(json);
    json = make_gltf("", ONE_NODE, "{\"attributes\":{\"NORMAL\":0},\"indices\":1}", ACCESSORS, NULL);
    expect_open_error(json, DMC_ERROR_FORMAT, "no POSITION");
    free(json);
    /* key times that go backwards: (2, 0) from the translation buffer */
    json = make_gltf("", ONE_NODE, PRIM, decreasing,
                     "[{\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":\"translation\"}}],"
                     "\"samplers\":[{\"input\":2,\"output\":3}]}]");
    expect_open_error(json, DMC_ERROR_BAD_DATA, "decreases");
    free(json);
    /* a sampler whose width does not fit its target */
    json = make_gltf("", ONE_NODE, PRIM, ACCESSORS, ANIM("rotation", "3", "LINEAR"));
    expect_open_error(json, DMC_ERROR_BAD_DATA, "the target needs 4");
    free(json);
    /* not JSON, truncated JSON, garbage, a truncated GLB header */
    expect_open_error("this is not glTF", DMC_ERROR_FORMAT, "not glTF");
    json = make_gltf("", ONE_NODE, PRIM, ACCESSORS, NULL);
    json[strlen(json) / 2] = 0;
    expect_open_error(json, DMC_ERROR_FORMAT, "not glTF");
    free(json);
    expect_open_error("glTF\x02\x00\x00\x00\xff\x00\x00\x00\x10\x00\x00\x00JSON{}", DMC_ERROR_FORMAT, "test.gltf");
    /* no animation: opens (to be listed), baking says why it cannot */
    json = make_gltf("", ONE_NODE, PRIM, ACCESSORS, NULL);
    assert_int_equal(open_json(json, &g, &err), DMC_OK);
    assert_int_equal(dmc_gltf_clip_count(g), 0);
    assert_int_equal(dmc_gltf_bake(g, 0, 30, NULL, &a, &err), DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "no animation"));
    assert_null(a);
    assert_int_equal(dmc_gltf_find_clip(g, "0", &(uint32_t){0}, &err), DMC_ERROR_BAD_DATA);
    dmc_gltf_destroy(g);
    free(json);
}

/* A sparse POSITION accessor without a buffer view: zeros, then the
 * triangle's positions substituted at indices 1 and 2 (from the index
 * buffer's 1, 2) from position offsets 0 and 12. */
static void test_sparse_accessor(void **state)
{
    static const char *acc =
        "[{\"componentType\":5126,\"count\":3,\"type\":\"VEC3\",\"sparse\":{\"count\":2,"
        "\"indices\":{\"bufferView\":1,\"byteOffset\":2,\"componentType\":5123},\"values\":{\"bufferView\":0,"
        "\"byteOffset\":12}}},"
        "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"},"
        "{\"bufferView\":2,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\"},"
        "{\"bufferView\":3,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"}]";
    char *json = make_gltf("", ONE_NODE, PRIM, acc, ANIM("translation", "3", "LINEAR"));
    dmc_animation *a = bake_json(json, 0);
    const float *p = dmc_animation_positions_const(a);
    (void)state;
    assert_vec(p, 0, 0, 0, 0);
    assert_vec(p + 3, 1, 0, 0, 0);
    assert_vec(p + 6, 0, 1, 0, 0);
    dmc_animation_destroy(a);
    free(json);
}

static void test_find_clip(void **state)
{
    char *json = make_gltf("", ONE_NODE, PRIM, ACCESSORS, ANIM("translation", "3", "LINEAR"));
    dmc_gltf *g = NULL;
    dmc_error err = {0};
    uint32_t c = 9;
    (void)state;
    assert_int_equal(open_json(json, &g, &err), DMC_OK);
    assert_int_equal(dmc_gltf_find_clip(g, "move", &c, &err), DMC_OK);
    assert_int_equal(c, 0);
    assert_int_equal(dmc_gltf_find_clip(g, "0", &c, &err), DMC_OK);
    assert_int_equal(dmc_gltf_find_clip(g, "walk", &c, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "0 \"move\""));
    assert_int_equal(dmc_gltf_find_clip(g, "1", &c, &err), DMC_ERROR_INVALID_ARGUMENT);
    dmc_gltf_destroy(g);
    free(json);
}

/* Truncations and byte flips of a valid glTF and GLB: never a crash. */
static void test_corrupted_files(void **state)
{
    char *json = make_gltf("", ONE_NODE, PRIM, ACCESSORS, ANIM("translation", "3", "LINEAR"));
    size_t n = strlen(json), i;
    char path[4200];
    uint8_t *glb;
    FILE *f;
    long size;
    (void)state;
    for (i = 0; i < n; i += 7) {
        dmc_gltf *g = NULL;
        dmc_error err = {0};
        char *copy = malloc(n + 1);
        memcpy(copy, json, n + 1);
        copy[i] ^= 0x21;
        if (dmc_gltf_create_from_memory((const uint8_t *)copy, n, NULL, "x", NULL, &g, &err) != DMC_OK)
            assert_true(err.message[0] != 0 && g == NULL);
        dmc_gltf_destroy(g);
        if (dmc_gltf_create_from_memory((const uint8_t *)json, i, NULL, "x", NULL, &g, &err) != DMC_OK)
            assert_true(err.message[0] != 0);
        dmc_gltf_destroy(g);
        free(copy);
    }
    free(json);
    /* every truncation of Fox.glb's first 4 KiB and of its last bytes */
    shared_path(path, sizeof path, "gltf/Fox.glb");
    f = fopen(path, "rb");
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    size = ftell(f);
    fseek(f, 0, SEEK_SET);
    glb = malloc((size_t)size);
    assert_int_equal(fread(glb, 1, (size_t)size, f), (size_t)size);
    fclose(f);
    for (i = 0; i < (size_t)size; i += i < 4096 ? 61 : 997) {
        dmc_gltf *g = NULL;
        dmc_error err = {0};
        dmc_status st = dmc_gltf_create_from_memory(glb, i, NULL, "Fox.glb", NULL, &g, &err);
        assert_int_not_equal(st, DMC_OK);
        assert_true(err.message[0] != 0);
        dmc_gltf_destroy(g);
    }
    for (i = 20; i < 4096; i += 13) {
        dmc_gltf *g = NULL;
        dmc_error err = {0};
        glb[i] ^= 0x5a;
        if (dmc_gltf_create_from_memory(glb, (size_t)size, NULL, "Fox.glb", NULL, &g, &err) == DMC_OK) {
            dmc_animation *a = NULL;
            if (dmc_gltf_bake(g, 0, 30, NULL, &a, &err) != DMC_OK)
                assert_true(err.message[0] != 0);
            dmc_animation_destroy(a);
        }
        dmc_gltf_destroy(g);
        glb[i] ^= 0x5a;
    }
    free(glb);
}

/* ---- extensions, points and lines, mirrors, clip timing, listing --------------------- */

static dmc_gltf *open_ok(const char *json)
{
    dmc_gltf *g = NULL;
    dmc_error err = {0};
    if (open_json(json, &g, &err) != DMC_OK)
        fail_msg("open: %s", err.message);
    return g;
}

/* extensionsRequired: a name dmc does not implement is refused with that
 * name (glTF 2.0 3.12: a loader must); the ones that change no geometry or
 * animation are read as if absent; names only in extensionsUsed are
 * ignored. */
static void test_required_extensions(void **state)
{
    static const char *accepted[] = {
        ",\"extensionsUsed\":[\"KHR_materials_unlit\",\"KHR_texture_transform\"],"
        "\"extensionsRequired\":[\"KHR_materials_unlit\",\"KHR_texture_transform\"]",
        ",\"extensionsRequired\":[\"KHR_lights_punctual\",\"KHR_materials_variants\",\"EXT_texture_webp\","
        "\"KHR_xmp_json_ld\",\"KHR_materials_pbrSpecularGlossiness\"]",
        ",\"extensionsUsed\":[\"EXT_mesh_gpu_instancing\",\"VENDOR_unknown\"]",
    };
    size_t k;
    char *json;
    (void)state;
    for (k = 0; k < sizeof accepted / sizeof accepted[0]; k++) {
        dmc_gltf *g;
        json = make_gltf(accepted[k], ONE_NODE, PRIM, ACCESSORS, NULL);
        g = open_ok(json);
        assert_int_equal(dmc_gltf_vertex_count(g), 3);
        assert_int_equal(dmc_gltf_warning_count(g), 0);
        dmc_gltf_destroy(g);
        free(json);
    }
    json = make_gltf(",\"extensionsUsed\":[\"EXT_mesh_gpu_instancing\"],\"extensionsRequired\":[\"EXT_mesh_gpu_instancing\"]",
                     ONE_NODE, PRIM, ACCESSORS, NULL);
    expect_open_message(json, DMC_ERROR_UNSUPPORTED,
                        "test.gltf: requires the glTF extension EXT_mesh_gpu_instancing, which dmc does not implement");
    free(json);
    json = make_gltf(",\"extensionsRequired\":[\"KHR_materials_unlit\",\"KHR_animation_pointer\",\"VENDOR_x\"]",
                     ONE_NODE, PRIM, ACCESSORS, NULL);
    expect_open_message(json, DMC_ERROR_UNSUPPORTED,
                        "test.gltf: requires the glTF extensions KHR_animation_pointer, VENDOR_x, which dmc does not "
                        "implement");
    free(json);
    /* the storage extensions are known (test_quantized, test_meshopt) */
    json = make_gltf(",\"extensionsUsed\":[\"KHR_mesh_quantization\"],\"extensionsRequired\":[\"KHR_mesh_quantization\","
                     "\"EXT_meshopt_compression\",\"KHR_meshopt_compression\",\"KHR_draco_mesh_compression\"]",
                     ONE_NODE, PRIM, ACCESSORS, NULL);
    dmc_gltf_destroy(open_ok(json));
    free(json);
    json = make_gltf(",\"extensionsRequired\":[3]", ONE_NODE, PRIM, ACCESSORS, NULL);
    expect_open_message(json, DMC_ERROR_FORMAT, "test.gltf: extensionsRequired holds something other than a name");
    free(json);
}

/* Points and lines beside triangles are skipped, each with a warning; a
 * mesh node with nothing else is no mesh node (its weights channel moves
 * nothing). At most 16 warnings are kept, the last counting the rest. */
static void test_points_and_lines(void **state)
{
    /* mesh 0: the triangle, lines and points on its vertices; mesh 1 (on
     * node 1, a child of node 0): points with a morph target and default
     * weights (the mesh's and the node's), which the clip animates */
    static const char *prims =
        PRIM ",{\"attributes\":{\"POSITION\":0},\"indices\":1,\"mode\":1},{\"attributes\":{\"POSITION\":0},\"mode\":0}"
             "]},{\"weights\":[0.5],\"primitives\":[{\"attributes\":{\"POSITION\":0},\"mode\":0,\"targets\":[{\"POSITION\":0}]}";
    static const char *anim =
        "[{\"name\":\"w\",\"channels\":[{\"sampler\":0,\"target\":{\"node\":1,\"path\":\"weights\"}}],"
        "\"samplers\":[{\"input\":2,\"output\":2}]}]";
    char many[4096], *json;
    dmc_gltf *g;
    dmc_animation *a = NULL;
    dmc_error err = {0};
    size_t used, k;
    (void)state;
    json = make_gltf("", "[{\"mesh\":0,\"children\":[1]},{\"mesh\":1,\"weights\":[0.25]}]", prims, ACCESSORS, anim);
    g = open_ok(json);
    assert_int_equal(dmc_gltf_vertex_count(g), 3);
    assert_int_equal(dmc_gltf_triangle_count(g), 1);
    assert_int_equal(g->scene.instance_count, 1);
    assert_int_equal(dmc_gltf_warning_count(g), 3);
    assert_string_equal(dmc_gltf_warning(g, 0), "test.gltf: mesh 0 primitive 1 is lines (mode 1): skipped, dmc codes triangles");
    assert_string_equal(dmc_gltf_warning(g, 1), "test.gltf: mesh 0 primitive 2 is points (mode 0): skipped, dmc codes triangles");
    assert_string_equal(dmc_gltf_warning(g, 2), "test.gltf: mesh 1 primitive 0 is points (mode 0): skipped, dmc codes triangles");
    assert_null(dmc_gltf_warning(g, 3));
    assert_int_equal(dmc_gltf_bake(g, 0, 30, NULL, &a, &err), DMC_OK);
    assert_int_equal(dmc_animation_vertex_count(a), 3);
    dmc_animation_destroy(a);
    dmc_gltf_destroy(g);
    free(json);
    /* a triangle and 20 line strips: 15 warnings and "5 more" */
    used = (size_t)snprintf(many, sizeof many, "%s", PRIM);
    for (k = 0; k < 20; k++)
        used += (size_t)snprintf(many + used, sizeof many - used, ",{\"attributes\":{\"POSITION\":0},\"mode\":3}");
    json = make_gltf("", ONE_NODE, many, ACCESSORS, NULL);
    g = open_ok(json);
    assert_int_equal(dmc_gltf_warning_count(g), 16);
    assert_string_equal(dmc_gltf_warning(g, 14),
                        "test.gltf: mesh 0 primitive 15 is a line strip (mode 3): skipped, dmc codes triangles");
    assert_string_equal(dmc_gltf_warning(g, 15), "5 more warnings not shown");
    dmc_gltf_destroy(g);
    free(json);
}

/* A mesh node whose world matrix mirrors (negative determinant) has
 * clockwise triangles (glTF 3.7.2.1): the baked ones are turned, so the
 * face keeps the normal the mirror gives it (M^-T n of the source's +z). */
static void test_mirrored_winding(void **state)
{
    static const struct { const char *nodes; int flipped; double normal_z; } cases[] = {
        {"[{\"mesh\":0,\"scale\":[-1,1,1]}]", 1, 1},
        {"[{\"mesh\":0,\"scale\":[-1,-1,1]}]", 0, 1},
        {"[{\"mesh\":0,\"matrix\":[1,0,0,0,0,1,0,0,0,0,-1,0,0,0,0,1]}]", 1, -1},
        {"[{\"children\":[1],\"scale\":[1,1,-1]},{\"mesh\":0}]", 1, -1},
        {"[{\"children\":[1],\"scale\":[1,1,-1]},{\"mesh\":0,\"scale\":[1,-1,1]}]", 0, -1},
        {"[{\"mesh\":0,\"scale\":[2,3,4]}]", 0, 1},
    };
    size_t k;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++) {
        char *json = make_gltf("", cases[k].nodes, PRIM, ACCESSORS, ANIM("translation", "3", "LINEAR"));
        dmc_animation *a = bake_json(json, 2);
        const uint32_t *t = dmc_animation_triangles(a);
        const float *p = dmc_animation_positions_const(a);
        const float *p0 = p + 3 * t[0], *p1 = p + 3 * t[1], *p2 = p + 3 * t[2];
        double e1[3] = {p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2]}, e2[3] = {p2[0] - p0[0], p2[1] - p0[1], p2[2] - p0[2]};
        double nz = e1[0] * e2[1] - e1[1] * e2[0];
        assert_int_equal(t[0], 0);
        assert_int_equal(t[1], cases[k].flipped ? 2 : 1);
        assert_int_equal(t[2], cases[k].flipped ? 1 : 2);
        if (!(nz * cases[k].normal_z > 0))
            fail_msg("case %zu: the face's normal z is %g, want the sign of %g", k, nz, cases[k].normal_z);
        dmc_animation_destroy(a);
        free(json);
    }
}

/* ACCESSORS and a 7th, key times 1/24 s and 2 s (CesiumMan's range in
 * other copies of it) */
#define LATE_ACCESSORS                                                                                              \
    "[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"                                     \
    "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"},"                                    \
    "{\"bufferView\":2,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\"},"                                    \
    "{\"bufferView\":3,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"},"                                      \
    "{\"bufferView\":4,\"componentType\":5126,\"count\":6,\"type\":\"VEC3\"},"                                      \
    "{\"bufferView\":5,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"},"                                      \
    "{\"bufferView\":6,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\"}]"
#define LATE_ANIM                                                                                                   \
    "[{\"name\":\"late\",\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":\"translation\"}}],"           \
    "\"samplers\":[{\"input\":6,\"output\":3}]}]"

/* Frames from the clip's start to its end pose: i = 0 .. ceil((end -
 * start) fps), the last one at the end exactly; the timing keeps the
 * start. */
static void test_clip_timing(void **state)
{
    const double start = 1.0f / 24; /* the key time, a float */
    char *json = make_gltf("", ONE_NODE, PRIM, LATE_ACCESSORS, LATE_ANIM);
    dmc_animation *a = bake_json(json, 30);
    const float *p = dmc_animation_positions_const(a);
    dmc_timing tm = dmc_animation_timing(a);
    double u;
    (void)state;
    /* (2 - 1/24) x 30 = 58.75: 60 frames (rounding down gave 59, the last
     * at 1.975 s, short of the end pose) */
    assert_int_equal(dmc_animation_frame_count(a), 60);
    assert_true(tm.fps == 30 && tm.sampling == 1);
    assert_true(tm.start_frame == start * 30); /* 1.25 frames: 1/24 s */
    assert_vec(p + 3, 1, 0, 0, 0);                  /* vertex 1 at the start pose */
    assert_vec(p + 59 * 9 + 3, 3, 0, 0, 0);         /* and at the end pose, exactly */
    u = (start + 58 / 30.0 - start) / (2 - start);  /* frame 58 at 1/24 + 58/30 s */
    assert_vec(p + 58 * 9 + 3, 1 + 2 * u, 0, 0, 1e-6);
    dmc_animation_destroy(a);
    /* one frame per key: 2, at 1/(2 - 1/24) fps from 1/24 s */
    a = bake_json(json, 0);
    tm = dmc_animation_timing(a);
    assert_int_equal(dmc_animation_frame_count(a), 2);
    assert_rel_close(tm.fps, 1 / (2 - start), 1e-12);
    assert_rel_close(tm.start_frame / tm.fps, start, 1e-12);
    dmc_animation_destroy(a);
    free(json);
    /* 0 .. 1 s at 3.5 fps: 0, 2/7, 4/7, 6/7 and 1 s (was 4 frames, to 6/7 s) */
    json = make_gltf("", ONE_NODE, PRIM, ACCESSORS, ANIM("translation", "3", "LINEAR"));
    a = bake_json(json, 3.5);
    p = dmc_animation_positions_const(a);
    assert_int_equal(dmc_animation_frame_count(a), 5);
    assert_vec(p + 3 * 9 + 3, 1 + 2 * 6 / 7.0, 0, 0, 1e-6);
    assert_vec(p + 4 * 9 + 3, 3, 0, 0, 0);
    dmc_animation_destroy(a);
    free(json);
}

/* Fox's clips end between frames at 30 fps: the last frame is the end pose
 * (the pose at the clip's end, bit for bit). Survey: 3.4167 s, 104 frames
 * (was 103, to 3.4 s); Walk 0.7083 s, 23 (was 22); Run 1.1583 s, 36 (was 35). */
static void test_end_pose(void **state)
{
    static const uint32_t frames[3] = {104, 23, 36};
    dmc_gltf *g = open_shared("gltf/Fox.glb");
    const dmc_gltf_scene *sc = &g->scene;
    double *scratch = malloc(dmc_gltf_bake_scratch_size(sc) * sizeof *scratch);
    float *end = malloc((size_t)sc->vertex_count * 3 * sizeof *end);
    uint32_t c;
    (void)state;
    for (c = 0; c < 3; c++) {
        dmc_animation *a = NULL;
        dmc_error err = {0};
        uint32_t F;
        assert_int_equal(dmc_gltf_bake(g, c, 30, NULL, &a, &err), DMC_OK);
        F = dmc_animation_frame_count(a);
        assert_int_equal(F, frames[c]);
        dmc_gltf_bake_frame(sc, c, dmc_gltf_clip_end(g, c), scratch, end);
        assert_memory_equal(dmc_animation_positions_const(a) + (size_t)(F - 1) * sc->vertex_count * 3, end,
                            (size_t)sc->vertex_count * 3 * sizeof *end);
        dmc_animation_destroy(a);
    }
    free(scratch);
    free(end);
    dmc_gltf_destroy(g);
}

/* The GLB writer puts frame f at (start_frame + f sampling) / fps: a clip
 * from 1/24 s reads back from 1/24 s, with the same frames. */
static void test_write_start_time(void **state)
{
    char *json = make_gltf("", ONE_NODE, PRIM, LATE_ACCESSORS, LATE_ANIM);
    dmc_animation *a = bake_json(json, 30), *b = NULL;
    dmc_gltf *back = NULL;
    dmc_error err = {0};
    char dir[64], path[128];
    uint32_t i, n = 60 * 9;
    (void)state;
    make_temp_dir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/late.glb", dir);
    assert_int_equal(dmc_gltf_write_file_timed(path, 1, 3, 60, dmc_animation_timing(a), dmc_animation_positions_const(a),
                                               dmc_animation_triangles(a), 1, NULL, &err),
                     DMC_OK);
    assert_int_equal(dmc_gltf_create(path, NULL, &back, &err), DMC_OK);
    assert_true(dmc_gltf_clip_start(back, 0) == 1.0f / 24);
    /* the uniform timing puts the end pose a quarter frame after 2 s */
    assert_rel_close(dmc_gltf_clip_end(back, 0), 1.0f / 24 + 59 / 30.0, 1e-6);
    assert_int_equal(dmc_gltf_bake(back, 0, 30, NULL, &b, &err), DMC_OK);
    assert_int_equal(dmc_animation_frame_count(b), 60);
    assert_true(dmc_animation_timing(b).start_frame == dmc_animation_timing(a).start_frame);
    for (i = 0; i < n; i++)
        assert_true(fabs(dmc_animation_positions_const(b)[i] - dmc_animation_positions_const(a)[i]) < 1e-6);
    dmc_animation_destroy(b);
    /* dmc_gltf_write_file: from 0 */
    assert_int_equal(dmc_gltf_write_file(path, 1, 3, 60, 30, dmc_animation_positions_const(a), dmc_animation_triangles(a),
                                         1, NULL, &err),
                     DMC_OK);
    dmc_gltf_destroy(back);
    assert_int_equal(dmc_gltf_create(path, NULL, &back, &err), DMC_OK);
    assert_true(dmc_gltf_clip_start(back, 0) == 0);
    dmc_gltf_destroy(back);
    dmc_animation_destroy(a);
    free(json);
    remove_tree(dir);
}

static dmc_status open_clips(const char *json, dmc_gltf **g, dmc_error *err)
{
    return dmc_gltf_create_from_memory_with_flags((const uint8_t *)json, strlen(json), NULL, "test.gltf", DMC_GLTF_CLIPS_ONLY, NULL,
                                                  g, err);
}

/* DMC_GLTF_CLIPS_ONLY lists files whose meshes dmc cannot read: from the
 * JSON alone (the inputs' min and max), or the key times where those are
 * missing. */
static void test_clips_only(void **state)
{
    /* Draco and meshopt, a buffer that is nowhere: only the JSON is read */
    static const char *compressed =
        "{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"KHR_draco_mesh_compression\",\"EXT_meshopt_compression\"],"
        "\"extensionsRequired\":[\"KHR_draco_mesh_compression\",\"EXT_meshopt_compression\"],"
        "\"buffers\":[{\"byteLength\":100}],\"bufferViews\":[{\"buffer\":0,\"byteLength\":100}],"
        "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\",\"min\":[0.5],\"max\":[1.5]},"
        "{\"bufferView\":0,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"},"
        "{\"bufferView\":0,\"componentType\":5126,\"count\":4,\"type\":\"SCALAR\",\"min\":[0.25],\"max\":[3]}],"
        "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":1},\"extensions\":{\"KHR_draco_mesh_compression\":"
        "{\"bufferView\":0,\"attributes\":{\"POSITION\":0}}}}]}],\"nodes\":[{\"mesh\":0}],\"scenes\":[{\"nodes\":[0]}],"
        "\"animations\":[{\"name\":\"1\",\"samplers\":[{\"input\":0,\"output\":1},{\"input\":2,\"output\":1}],"
        "\"channels\":[]},{\"name\":\"Walk\",\"samplers\":[{\"input\":0,\"output\":1}],\"channels\":[]},"
        "{\"channels\":[],\"samplers\":[]}]}";
    dmc_gltf *g = NULL;
    dmc_animation *a = NULL;
    dmc_error err = {0};
    uint32_t c = 9;
    char *json;
    (void)state;
    expect_open_error(compressed, DMC_ERROR_FORMAT, "test.gltf: not a readable glTF: ");
    assert_int_equal(open_clips(compressed, &g, &err), DMC_OK);
    assert_int_equal(dmc_gltf_clip_count(g), 3);
    assert_string_equal(dmc_gltf_clip_name(g, 0), "1");
    assert_true(dmc_gltf_clip_start(g, 0) == 0.25 && dmc_gltf_clip_end(g, 0) == 3);
    assert_string_equal(dmc_gltf_clip_name(g, 1), "Walk");
    assert_true(dmc_gltf_clip_start(g, 1) == 0.5 && dmc_gltf_clip_end(g, 1) == 1.5);
    assert_string_equal(dmc_gltf_clip_name(g, 2), "");
    assert_true(dmc_gltf_clip_start(g, 2) == 0 && dmc_gltf_clip_end(g, 2) == 0);
    assert_int_equal(dmc_gltf_vertex_count(g), 0);
    assert_int_equal(dmc_gltf_warning_count(g), 0);
    /* a clip named "1" wins over index 1 (dmcenc --clip warns) */
    assert_int_equal(dmc_gltf_find_clip(g, "1", &c, &err), DMC_OK);
    assert_int_equal(c, 0);
    assert_int_equal(dmc_gltf_find_clip(g, "Walk", &c, &err), DMC_OK);
    assert_int_equal(c, 1);
    assert_int_equal(dmc_gltf_find_clip(g, "2", &c, &err), DMC_OK);
    assert_int_equal(c, 2);
    assert_int_equal(dmc_gltf_bake(g, 0, 30, NULL, &a, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_string_equal(err.message, "dmc_gltf_bake: the glTF was opened with DMC_GLTF_CLIPS_ONLY (no meshes read)");
    assert_null(a);
    dmc_gltf_destroy(g);
    /* an unknown required extension, inputs without min and max: the key
     * times through the buffer */
    json = make_gltf(",\"extensionsRequired\":[\"VENDOR_x\"]", ONE_NODE, PRIM, LATE_ACCESSORS, LATE_ANIM);
    expect_open_error(json, DMC_ERROR_UNSUPPORTED, "VENDOR_x");
    assert_int_equal(open_clips(json, &g, &err), DMC_OK);
    assert_int_equal(dmc_gltf_clip_count(g), 1);
    assert_string_equal(dmc_gltf_clip_name(g, 0), "late");
    assert_true(dmc_gltf_clip_start(g, 0) == 1.0f / 24 && dmc_gltf_clip_end(g, 0) == 2);
    dmc_gltf_destroy(g);
    free(json);
    /* no min and max, and no buffer to read the times from */
    json = malloc(strlen(compressed) + 1);
    strcpy(json, compressed);
    memcpy(strstr(json, "\"min\":[0.5]"), "\"nim\"", 5);
    assert_int_equal(open_clips(json, &g, &err), DMC_ERROR_FORMAT);
    assert_non_null(strstr(err.message, "test.gltf: not a readable glTF: "));
    assert_null(g);
    free(json);
    /* broken JSON: a message naming the element */
    assert_int_equal(open_clips("{\"asset\":{\"version\":\"2.0\"},\"animations\":{}}", &g, &err), DMC_ERROR_FORMAT);
    assert_string_equal(err.message, "test.gltf: \"animations\" is not an array");
    assert_int_equal(open_clips("{\"asset\":{\"version\":\"2.0\"},\"animations\":[{\"samplers\":[{\"input\":3}]}]}", &g,
                                &err),
                     DMC_ERROR_FORMAT);
    assert_string_equal(err.message, "test.gltf: animation 0 sampler 0: its input is not an accessor");
    assert_int_equal(open_clips("{\"asset\":{\"version\":\"2.0\"},\"accessors\":[{\"min\":[2],\"max\":[1]}],"
                                "\"animations\":[{\"samplers\":[{\"input\":0}]}]}", &g, &err),
                     DMC_ERROR_BAD_DATA);
    assert_string_equal(err.message, "test.gltf: animation 0 sampler 0: accessor 0's min 2 and max 1 are no time range");
    assert_int_equal(dmc_gltf_create_from_memory_with_flags((const uint8_t *)compressed, strlen(compressed), NULL, "x", 2, NULL, &g,
                                                            &err),
                     DMC_ERROR_INVALID_ARGUMENT);
    assert_null(g);
}

/* ---- compressed and quantised storage ------------------------------------------------ */

/* Replaces the first `from` in the malloc'd string *s with `to`. */
static void replace_once(char **s, const char *from, const char *to)
{
    char *at = strstr(*s, from), *out;
    size_t n = strlen(*s) - strlen(from) + strlen(to) + 1, k;
    if (!at)
        fail_msg("\"%s\" is not in the document", from);
    out = malloc(n);
    assert_non_null(out);
    k = (size_t)(at - *s);
    memcpy(out, *s, k);
    strcpy(out + k, to);
    strcat(out, at + strlen(from));
    free(*s);
    *s = out;
}

/* A GLB of a JSON chunk (padded with spaces) and a BIN chunk (zeros). */
static uint8_t *make_glb(const char *json, const uint8_t *bin, size_t bin_size, size_t *size)
{
    size_t j = (strlen(json) + 3) & ~(size_t)3, b = (bin_size + 3) & ~(size_t)3, n = 12 + 8 + j + 8 + b;
    uint8_t *g = calloc(1, n);
    assert_non_null(g);
    memcpy(g, "glTF", 4);
    dmc_store_le32(g + 4, 2);
    dmc_store_le32(g + 8, (uint32_t)n);
    dmc_store_le32(g + 12, (uint32_t)j);
    dmc_store_le32(g + 16, 0x4E4F534Au);
    memset(g + 20, ' ', j);
    memcpy(g + 20, json, strlen(json));
    dmc_store_le32(g + 20 + j, (uint32_t)b);
    dmc_store_le32(g + 24 + j, 0x004E4942u);
    memcpy(g + 28 + j, bin, bin_size);
    *size = n;
    return g;
}

/* KHR_mesh_quantization: a triangle as SHORT positions (0 0 0, 100 0 0,
 * 0 100 0, stride 8) under a node of scale 0.01 and translation (1, 2, 3);
 * a morph target of normalised BYTE deltas (127: 1.0, -128: -1.0, as
 * max(c / 127, -1)), weight 0 to 1 over a second; TEXCOORD_0 as
 * normalised UNSIGNED_SHORT with the material's KHR_texture_transform
 * (offset 0.5 0.25, scale 2 4), which a quantised UV needs. */
static void test_quantized(void **state)
{
    uint8_t blob[96] = {0};
    static const int16_t pos[12] = {0, 0, 0, 0, 100, 0, 0, 0, 0, 100, 0, 0};
    static const int8_t delta[12] = {0, 0, 0, 0, 127, 0, 0, 0, 0, -128, 0, 0};
    static const uint16_t uv[6] = {0, 0, 65535, 0, 0, 32768};
    static const uint16_t idx[4] = {0, 1, 2, 0};
    static const float times[2] = {0, 1}, weights[2] = {0, 1};
    char b64[200], *json = malloc(8192);
    dmc_gltf *g = NULL;
    dmc_animation *a = NULL;
    dmc_error err = {0};
    const float *p, *t;
    (void)state;
    assert_non_null(json);
    memcpy(blob, pos, 24);
    memcpy(blob + 24, delta, 12);
    memcpy(blob + 36, uv, 12);
    memcpy(blob + 48, idx, 8);
    memcpy(blob + 56, times, 8);
    memcpy(blob + 64, weights, 8);
    base64(blob, 72, b64);
    snprintf(json, 8192,
             "{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"KHR_mesh_quantization\",\"KHR_texture_transform\"],"
             "\"extensionsRequired\":[\"KHR_mesh_quantization\"],\"scenes\":[{\"nodes\":[0]}],"
             "\"nodes\":[{\"mesh\":0,\"translation\":[1,2,3],\"scale\":[0.01,0.01,0.01]}],"
             "\"materials\":[{\"pbrMetallicRoughness\":{\"baseColorTexture\":{\"index\":0,\"extensions\":"
             "{\"KHR_texture_transform\":{\"offset\":[0.5,0.25],\"scale\":[2,4]}}}}}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":2},\"indices\":3,\"material\":0,"
             "\"targets\":[{\"POSITION\":1}]}],\"weights\":[0]}],"
             "\"buffers\":[{\"byteLength\":72,\"uri\":\"data:application/octet-stream;base64,%s\"}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteLength\":24,\"byteStride\":8},{\"buffer\":0,\"byteOffset\":24,"
             "\"byteLength\":12,\"byteStride\":4},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":12,\"byteStride\":4},"
             "{\"buffer\":0,\"byteOffset\":48,\"byteLength\":6},{\"buffer\":0,\"byteOffset\":56,\"byteLength\":16}],"
             "\"accessors\":[{\"bufferView\":0,\"componentType\":5122,\"count\":3,\"type\":\"VEC3\"},"
             "{\"bufferView\":1,\"componentType\":5120,\"normalized\":true,\"count\":3,\"type\":\"VEC3\"},"
             "{\"bufferView\":2,\"componentType\":5123,\"normalized\":true,\"count\":3,\"type\":\"VEC2\"},"
             "{\"bufferView\":3,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"},"
             "{\"bufferView\":4,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\",\"min\":[0],\"max\":[1]},"
             "{\"bufferView\":4,\"byteOffset\":8,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\"}],"
             "\"animations\":[{\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":\"weights\"}}],"
             "\"samplers\":[{\"input\":4,\"output\":5}]}]}",
             b64);
    if (open_json(json, &g, &err) != DMC_OK)
        fail_msg("open: %s", err.message);
    t = dmc_gltf_texcoords(g);
    assert_non_null(t);
    assert_true(fabs(t[0] - 0.5) < 1e-6 && fabs(t[1] - 0.25) < 1e-6);
    assert_true(fabs(t[2] - 2.5) < 1e-6 && fabs(t[3] - 0.25) < 1e-6);
    assert_true(fabs(t[4] - 0.5) < 1e-6 && fabs(t[5] - (0.25 + 4 * 32768.0 / 65535)) < 1e-6);
    assert_int_equal(dmc_gltf_bake(g, 0, 1, NULL, &a, &err), DMC_OK);
    assert_int_equal(dmc_animation_frame_count(a), 2);
    p = dmc_animation_positions_const(a);
    assert_vec(p, 1, 2, 3, 1e-6);
    assert_vec(p + 3, 2, 2, 3, 1e-6);
    assert_vec(p + 6, 1, 3, 3, 1e-6);
    assert_vec(p + 9, 1, 2, 3, 1e-6);
    assert_vec(p + 12, 2.01, 2, 3, 1e-6); /* 100 + 127 / 127 */
    assert_vec(p + 15, 1, 2.99, 3, 1e-6); /* 100 + max(-128 / 127, -1) */
    dmc_animation_destroy(a);
    dmc_gltf_destroy(g);
    free(json);
}

/* The meshopt test file: a triangle (float positions, ATTRIBUTES; indices,
 * TRIANGLES or INDICES), key times 0 and 1, a rotation from identity to 90
 * degrees about z (QUATERNION filter, 16 bits) and a translation from 0 to
 * (2, 0, 0) (EXPONENTIAL filter), all compressed in buffer 0; the views
 * lie in buffer 1, the fallback, which has no data. */
typedef struct meshopt_file {
    uint8_t bin[1024];
    size_t bin_size;
    char json[6000];
} meshopt_file;

static void make_meshopt_file(meshopt_file *mf, int sequence, int glb)
{
    static const float pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0}, times[2] = {0, 1};
    static const float trans[6] = {0, 0, 0, 2, 0, 0};
    static const unsigned int idx[3] = {0, 1, 2};
    const float rot[8] = {0, 0, 0, 1, 0, 0, (float)sin(PI / 4), (float)cos(PI / 4)};
    uint8_t quat[16], exps[24];
    size_t off[6], len[5], i;
    char b64[1500], uri[1600];
    meshopt_encodeFilterQuat(quat, 2, 8, 16, rot);
    meshopt_encodeFilterExp(exps, 2, 12, 24, trans);
    mf->bin_size = 0;
    for (i = 0; i < 5; i++) {
        uint8_t *o = mf->bin + mf->bin_size;
        size_t cap = sizeof mf->bin - mf->bin_size;
        off[i] = mf->bin_size;
        len[i] = i == 0   ? meshopt_encodeVertexBuffer(o, cap, pos, 3, 12)
                 : i == 1 ? (sequence ? meshopt_encodeIndexSequence(o, cap, idx, 3) : meshopt_encodeIndexBuffer(o, cap, idx, 3))
                 : i == 2 ? meshopt_encodeVertexBuffer(o, cap, times, 2, 4)
                 : i == 3 ? meshopt_encodeVertexBuffer(o, cap, quat, 2, 8)
                          : meshopt_encodeVertexBuffer(o, cap, exps, 2, 12);
        assert_true(len[i] > 0);
        mf->bin_size += (len[i] + 3) & ~(size_t)3;
    }
    off[5] = mf->bin_size;
    base64(mf->bin, mf->bin_size, b64);
    snprintf(uri, sizeof uri, ",\"uri\":\"data:application/octet-stream;base64,%s\"", b64);
#define MO(i, mode, stride, count, filter)                                                                          \
    "\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,"             \
    "\"byteStride\":" #stride ",\"count\":" #count ",\"mode\":\"" mode "\"" filter "}}"
    snprintf(mf->json, sizeof mf->json,
             "{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"EXT_meshopt_compression\"],"
             "\"extensionsRequired\":[\"EXT_meshopt_compression\"],\"scenes\":[{\"nodes\":[0]}],\"nodes\":[{\"mesh\":0}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1}]}],"
             "\"buffers\":[{\"byteLength\":%zu%s},{\"byteLength\":96,\"extensions\":{\"EXT_meshopt_compression\":"
             "{\"fallback\":true}}}],"
             "\"bufferViews\":[{\"buffer\":1,\"byteLength\":36,\"byteStride\":12," MO(0, "ATTRIBUTES", 12, 3, "") "},"
             "{\"buffer\":1,\"byteOffset\":36,\"byteLength\":6,%s},"
             "{\"buffer\":1,\"byteOffset\":44,\"byteLength\":8," MO(2, "ATTRIBUTES", 4, 2, "") "},"
             "{\"buffer\":1,\"byteOffset\":52,\"byteLength\":16," MO(3, "ATTRIBUTES", 8, 2, ",\"filter\":\"QUATERNION\"") "},"
             "{\"buffer\":1,\"byteOffset\":68,\"byteLength\":24," MO(4, "ATTRIBUTES", 12, 2, ",\"filter\":\"EXPONENTIAL\"") "}],"
             "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
             "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"},"
             "{\"bufferView\":2,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\",\"min\":[0],\"max\":[1]},"
             "{\"bufferView\":3,\"componentType\":5122,\"normalized\":true,\"count\":2,\"type\":\"VEC4\"},"
             "{\"bufferView\":4,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"}],"
             "\"animations\":[{\"name\":\"spin\",\"channels\":[{\"sampler\":0,\"target\":{\"node\":0,\"path\":\"rotation\"}},"
             "{\"sampler\":1,\"target\":{\"node\":0,\"path\":\"translation\"}}],"
             "\"samplers\":[{\"input\":2,\"output\":3},{\"input\":2,\"output\":4}]}]}",
             mf->bin_size, glb ? "" : uri, off[0], len[0],
             sequence ? "\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,"
                        "\"byteStride\":2,\"count\":3,\"mode\":\"INDICES\"}}"
                      : "\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu,"
                        "\"byteStride\":2,\"count\":3,\"mode\":\"TRIANGLES\"}}",
             off[2], len[2], off[3], len[3], off[4], len[4]);
#undef MO
    /* the index view's offsets went in as a format of their own */
    {
        char idxs[64], *json = malloc(strlen(mf->json) + 1);
        assert_non_null(json);
        strcpy(json, mf->json);
        snprintf(idxs, sizeof idxs, "\"byteOffset\":%zu,\"byteLength\":%zu,\"byteStride\":2", off[1], len[1]);
        replace_once(&json, "\"byteOffset\":%zu,\"byteLength\":%zu,\"byteStride\":2", idxs);
        assert_true(strlen(json) < sizeof mf->json);
        strcpy(mf->json, json);
        free(json);
    }
}

static dmc_status open_meshopt(const meshopt_file *mf, const char *json, int glb, uint32_t flags, dmc_gltf **g,
                               dmc_error *err)
{
    dmc_status st;
    size_t size = 0;
    uint8_t *bytes;
    if (!glb)
        return dmc_gltf_create_from_memory_with_flags((const uint8_t *)json, strlen(json), NULL, "test.gltf", flags,
                                                      NULL, g, err);
    bytes = make_glb(json, mf->bin, mf->bin_size, &size);
    st = dmc_gltf_create_from_memory_with_flags(bytes, size, NULL, "test.glb", flags, NULL, g, err);
    free(bytes);
    return st;
}

/* EXT_meshopt_compression: buffer views decoded with libmeshoptimizer
 * (made by its encoder here), in .gltf and GLB, the fallback buffer never
 * read; then hostile views refused by name, before any allocation. */
static void test_meshopt(void **state)
{
    meshopt_file *mf = malloc(sizeof *mf);
    int sequence, glb;
    (void)state;
    assert_non_null(mf);
    for (sequence = 0; sequence < 2; sequence++)
        for (glb = 0; glb < 2; glb++) {
            dmc_gltf *g = NULL;
            dmc_animation *a = NULL;
            dmc_error err = {0};
            const float *p;
            make_meshopt_file(mf, sequence, glb);
            if (open_meshopt(mf, mf->json, glb, 0, &g, &err) != DMC_OK)
                fail_msg("open (%s, %s): %s", sequence ? "INDICES" : "TRIANGLES", glb ? "GLB" : "gltf", err.message);
            assert_int_equal(dmc_gltf_vertex_count(g), 3);
            assert_int_equal(dmc_gltf_triangle_count(g), 1);
            assert_int_equal(dmc_gltf_bake(g, 0, 2, NULL, &a, &err), DMC_OK);
            assert_int_equal(dmc_animation_frame_count(a), 3);
            p = dmc_animation_positions_const(a);
            /* 16-bit quaternion components: within 1e-4 */
            assert_vec(p + 3, 1, 0, 0, 1e-4);
            assert_vec(p + 9 + 3, 1 + cos(PI / 4), sin(PI / 4), 0, 1e-4);
            assert_vec(p + 18, 2, 0, 0, 1e-5);
            assert_vec(p + 18 + 3, 2, 1, 0, 1e-4);
            assert_vec(p + 18 + 6, 1, 0, 0, 1e-4);
            dmc_animation_destroy(a);
            dmc_gltf_destroy(g);
            g = NULL;
            assert_int_equal(open_meshopt(mf, mf->json, glb, DMC_GLTF_CLIPS_ONLY, &g, &err), DMC_OK);
            assert_string_equal(dmc_gltf_clip_name(g, 0), "spin");
            dmc_gltf_destroy(g);
            g = NULL;
            {
                /* key times without min and max: listed from the decoded view */
                char *json = malloc(strlen(mf->json) + 1);
                assert_non_null(json);
                strcpy(json, mf->json);
                replace_once(&json, ",\"min\":[0],\"max\":[1]", "");
                if (open_meshopt(mf, json, glb, DMC_GLTF_CLIPS_ONLY, &g, &err) != DMC_OK)
                    fail_msg("clips: %s", err.message);
                assert_true(dmc_gltf_clip_start(g, 0) == 0 && dmc_gltf_clip_end(g, 0) == 1);
                dmc_gltf_destroy(g);
                free(json);
            }
        }
    {
        /* hostile views */
        static const struct {
            const char *from, *to;
            dmc_status st;
            const char *message;
        } cases[] = {
            {"\"byteStride\":12,\"count\":3,", "\"byteStride\":12,\"count\":2,", DMC_ERROR_FORMAT,
             "test.glb: buffer view 0 (EXT_meshopt_compression): 2 elements of 12 bytes do not fill its byteLength 36"},
            {"{\"buffer\":1,\"byteLength\":36,\"byteStride\":12,\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,",
             "{\"buffer\":1,\"byteLength\":36000000,\"byteStride\":12,\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,",
             DMC_ERROR_FORMAT, "do not fill its byteLength 36000000"},
            {"\"mode\":\"TRIANGLES\"", "\"mode\":\"TRIANGLE\"", DMC_ERROR_FORMAT,
             "test.glb: buffer view 1 (EXT_meshopt_compression): mode \"TRIANGLE\" is not ATTRIBUTES, TRIANGLES or INDICES"},
            {"\"filter\":\"QUATERNION\"", "\"filter\":\"COLOR\"", DMC_ERROR_UNSUPPORTED,
             "test.glb: buffer view 3 (EXT_meshopt_compression): filter \"COLOR\" is not one dmc decodes"},
            {"\"filter\":\"EXPONENTIAL\"", "\"filter\":\"OCTAHEDRAL\"", DMC_ERROR_FORMAT,
             "buffer view 4 (EXT_meshopt_compression): filter OCTAHEDRAL does not go with mode ATTRIBUTES and byteStride 12"},
            {"\"byteStride\":2,\"count\":3,", "\"byteStride\":3,\"count\":3,", DMC_ERROR_FORMAT,
             "byteStride 3 is not allowed in mode TRIANGLES"},
            {"\"buffer\":0,\"byteOffset\":0,", "\"buffer\":2,\"byteOffset\":0,", DMC_ERROR_FORMAT,
             "buffer view 0 (EXT_meshopt_compression): buffer 2 does not exist"},
            {"\"buffer\":0,\"byteOffset\":0,", "\"buffer\":0,\"byteOffset\":1000,", DMC_ERROR_FORMAT,
             "lie outside buffer 0 of"},
            {"\"buffer\":0,\"byteOffset\":0,", "\"byteOffset\":0,", DMC_ERROR_FORMAT,
             "buffer, byteLength, byteStride, count or mode is missing"},
            {"\"buffer\":0,\"byteOffset\":0,", "\"buffer\":-1,\"byteOffset\":0,", DMC_ERROR_FORMAT,
             "\"buffer\" is not a byte count or index"},
            /* a view into the fallback without the extension: its data is not there */
            {"{\"buffer\":1,\"byteOffset\":44,\"byteLength\":8,\"extensions\"", "{\"buffer\":1,\"byteOffset\":44,\"byteLength\":8,\"x\"",
             DMC_ERROR_FORMAT, "buffer view 2 (8 bytes at 44) lies outside its buffer of 3 bytes"},
        };
        size_t i;
        make_meshopt_file(mf, 0, 1);
        for (i = 0; i < sizeof cases / sizeof cases[0]; i++) {
            char *json = malloc(strlen(mf->json) + 1);
            dmc_gltf *g = NULL;
            dmc_error err = {0};
            dmc_status st;
            assert_non_null(json);
            strcpy(json, mf->json);
            replace_once(&json, cases[i].from, cases[i].to);
            st = open_meshopt(mf, json, 1, 0, &g, &err);
            if (st != cases[i].st || !strstr(err.message, cases[i].message))
                fail_msg("case %zu: status %d \"%s\", want %d \"%s\"", i, st, err.message, cases[i].st, cases[i].message);
            assert_null(g);
            free(json);
        }
    }
    {
        /* 64 decoded bytes a compressed byte at most: 2^28 positions from
         * the 11 bytes of the positions are refused before allocation */
        char *json = malloc(strlen(mf->json) + 1), big[160];
        dmc_gltf *g = NULL;
        dmc_error err = {0};
        struct rusage before, after;
        getrusage(RUSAGE_SELF, &before);
        assert_non_null(json);
        strcpy(json, mf->json);
        snprintf(big, sizeof big, "{\"buffer\":1,\"byteLength\":%llu,\"byteStride\":12,\"extensions\":{\"EXT_meshopt_compression\":"
                 "{\"buffer\":0,", 12ull << 28);
        replace_once(&json, "{\"buffer\":1,\"byteLength\":36,\"byteStride\":12,\"extensions\":{\"EXT_meshopt_compression\":{\"buffer\":0,", big);
        replace_once(&json, "\"byteStride\":12,\"count\":3,", "\"byteStride\":12,\"count\":268435456,");
        assert_int_equal(open_meshopt(mf, json, 1, 0, &g, &err), DMC_ERROR_TOO_LARGE);
        assert_non_null(strstr(err.message, "3221225472 decoded bytes from "));
        getrusage(RUSAGE_SELF, &after);
        assert_true(after.ru_maxrss - before.ru_maxrss < 64 * 1024);
        free(json);
    }
    {
        /* every corruption of the compressed bytes: an error or a triangle,
         * never a crash (ASan builds check the reads) */
        size_t i;
        make_meshopt_file(mf, 0, 1);
        for (i = 0; i < mf->bin_size; i++) {
            dmc_gltf *g = NULL;
            dmc_error err = {0};
            dmc_status st;
            mf->bin[i] ^= 0xA5;
            st = open_meshopt(mf, mf->json, 1, 0, &g, &err);
            assert_true((st == DMC_OK) == (g != NULL));
            dmc_gltf_destroy(g);
            mf->bin[i] ^= 0xA5;
        }
        mf->bin[0] = 0xA1; /* the vertex codec's version 1 */
        {
            dmc_gltf *g = NULL;
            dmc_error err = {0};
            assert_int_equal(open_meshopt(mf, mf->json, 1, 0, &g, &err), DMC_ERROR_UNSUPPORTED);
            assert_non_null(strstr(err.message, "encoded with version 1 of meshopt's vertex codec"));
        }
    }
    free(mf);
}

/* ---- the shared assets ----------------------------------------------------------------- */

/* SimpleSkin: joint 1 (node 1, at (0, 1, 0)) is still, joint 2 (its child)
 * turns about z; both inverse bind matrices are a translation by
 * (-0.5, -1, 0). A vertex p with weights (w0, w1) goes to
 * w0 (p - (0.5, 0, 0)) + w1 ((0, 1, 0) + Rz(a) (p - (0.5, 1, 0))). */
static void simple_skin_expect(double x, double y, double w1, double angle, double *out)
{
    double w0 = 1 - w1, dx = x - 0.5, dy = y - 1;
    out[0] = w0 * (x - 0.5) + w1 * (cos(angle) * dx - sin(angle) * dy);
    out[1] = w0 * y + w1 * (1 + sin(angle) * dx + cos(angle) * dy);
}

static void test_simple_skin(void **state)
{
    static const double w1[10] = {0, 0, 0.25, 0.25, 0.5, 0.5, 0.75, 0.75, 1, 1};
    dmc_gltf *g = open_shared("gltf/SimpleSkin.gltf");
    dmc_animation *a = NULL;
    dmc_error err = {0};
    const float *p;
    uint32_t v;
    /* the keys' angles: 2 atan2(z, w) of (0, 0, 0.383, 0.924) and (0, 0, 0.707, 0.707) */
    double a1 = 2 * atan2(0.383, 0.924), a2 = PI / 2;
    struct { uint32_t frame; double angle; } cases[4];
    int c;
    (void)state;
    cases[0].frame = 0;  cases[0].angle = 0;          /* rest pose */
    cases[1].frame = 3;  cases[1].angle = 0.2 * a1;   /* t = 0.1: a fifth of key 1, by slerp */
    cases[2].frame = 15; cases[2].angle = a1;         /* t = 0.5: key 1 */
    cases[3].frame = 30; cases[3].angle = a2;         /* t = 1: key 2 */
    assert_int_equal(dmc_gltf_bake(g, 0, 30, NULL, &a, &err), DMC_OK);
    assert_int_equal(dmc_animation_vertex_count(a), 10);
    assert_int_equal(dmc_animation_frame_count(a), 166); /* 5.5 s at 30 fps */
    p = dmc_animation_positions_const(a);
    for (c = 0; c < 4; c++)
        for (v = 0; v < 10; v++) {
            double e[2];
            simple_skin_expect(v % 2, 0.5 * (v / 2), w1[v], cases[c].angle, e);
            assert_vec(p + ((size_t)cases[c].frame * 10 + v) * 3, e[0], e[1], 0, 2e-6);
        }
    dmc_animation_destroy(a);
    dmc_gltf_destroy(g);
}

/* AnimatedMorphCube: positions = base + w0 target0 + w1 target1, then the
 * node's scale 100 and rotation (0, 0.7071067, -0.7071068, 0). The arrays
 * are read straight from the .bin at the offsets its JSON gives (bufferViews
 * 2, 4, 7, 10, 11), and the weights interpolated here. */
static void read_floats(const uint8_t *bin, size_t off, size_t n, double *out)
{
    size_t i;
    for (i = 0; i < n; i++) {
        float f;
        memcpy(&f, bin + off + 4 * i, 4);
        out[i] = f;
    }
}

static void test_morph_cube(void **state)
{
    char path[4200];
    uint8_t bin[4284];
    double base[72], t0[72], t1[72], times[127], w[254], q[4] = {0, 0.7071067, -0.7071068, 0}, r[16];
    double zero[3] = {0, 0, 0}, s[3] = {100, 100, 100};
    dmc_gltf *g = open_shared("gltf/AnimatedMorphCube.gltf");
    dmc_animation *a = NULL;
    dmc_error err = {0};
    FILE *f;
    uint32_t frames[4] = {0, 17, 40, 111}, k, v;
    (void)state;
    shared_path(path, sizeof path, "gltf/AnimatedMorphCube.bin");
    f = fopen(path, "rb");
    assert_non_null(f);
    assert_int_equal(fread(bin, 1, sizeof bin, f), sizeof bin);
    fclose(f);
    read_floats(bin, 672, 72, base);
    read_floats(bin, 1248, 72, t0);
    read_floats(bin, 2112, 72, t1);
    read_floats(bin, 2760, 127, times);
    read_floats(bin, 3268, 254, w);
    dmc_mat4_trs(zero, q, s, r);
    assert_int_equal(dmc_gltf_bake(g, 0, 30, NULL, &a, &err), DMC_OK);
    assert_int_equal(dmc_animation_vertex_count(a), 24);
    for (k = 0; k < 4; k++) {
        double t = frames[k] / 30.0, u, ww[2];
        uint32_t i = 0;
        while (i + 2 < 127 && times[i + 1] <= t)
            i++;
        u = (t - times[i]) / (times[i + 1] - times[i]);
        if (u > 1)
            u = 1;
        ww[0] = w[2 * i] + (w[2 * i + 2] - w[2 * i]) * u;
        ww[1] = w[2 * i + 1] + (w[2 * i + 3] - w[2 * i + 1]) * u;
        for (v = 0; v < 24; v++) {
            double p[3], o[3];
            int j;
            for (j = 0; j < 3; j++)
                p[j] = base[3 * v + j] + ww[0] * t0[3 * v + j] + ww[1] * t1[3 * v + j];
            for (j = 0; j < 3; j++)
                o[j] = r[j] * p[0] + r[4 + j] * p[1] + r[8 + j] * p[2];
            assert_vec(dmc_animation_positions_const(a) + ((size_t)frames[k] * 24 + v) * 3, o[0], o[1], o[2], 1e-5);
        }
    }
    dmc_animation_destroy(a);
    dmc_gltf_destroy(g);
}

/* The world matrix of node n from its own TRS and its parents'. */
static void node_world(const dmc_gltf_scene *sc, uint32_t n, double *m)
{
    double local[16], parent[16];
    const dmc_gltf_node *node = &sc->nodes[n];
    if (node->has_matrix)
        memcpy(local, node->matrix, sizeof local);
    else
        dmc_mat4_trs(node->t, node->r, node->s, local);
    if (node->parent < 0) {
        memcpy(m, local, sizeof local);
        return;
    }
    node_world(sc, (uint32_t)node->parent, parent);
    dmc_mat4_mul(parent, local, m);
}

/* The characters' rest pose (no clip applied) against their bind pose (the
 * raw positions placed by the mesh node): equal when the inverse bind
 * matrices invert the rest pose's joint matrices, which both files do. */
static void test_rest_pose_is_bind_pose(void **state)
{
    static const char *files[2] = {"gltf/Fox.glb", "gltf/CesiumMan.glb"};
    int k;
    (void)state;
    for (k = 0; k < 2; k++) {
        dmc_gltf *g = open_shared(files[k]);
        const dmc_gltf_scene *sc = &g->scene;
        const dmc_gltf_primitive *pr = &sc->meshes[sc->nodes[sc->instances[0]].mesh].primitives[0];
        double *scratch = malloc(dmc_gltf_bake_scratch_size(sc) * sizeof *scratch), worst = 0, extent = 0;
        float *out = malloc((size_t)sc->vertex_count * 3 * sizeof *out);
        double m[16];
        uint32_t i, j;
        node_world(sc, sc->instances[0], m);
        dmc_gltf_bake_frame(sc, sc->clip_count, 0.0, scratch, out); /* no clip: the nodes' own TRS */
        for (i = 0; i < pr->vertex_count; i++)
            for (j = 0; j < 3; j++) {
                const float *p = pr->positions + 3 * (size_t)i;
                double want = m[j] * p[0] + m[4 + j] * p[1] + m[8 + j] * p[2] + m[12 + j];
                worst = fmax(worst, fabs(out[3 * i + j] - want));
                extent = fmax(extent, fabs(want));
            }
        print_message("%s: rest pose differs from the bind pose by %.3g (extent %.3g)\n", files[k], worst, extent);
        assert_true(worst < 1e-4 * extent);
        free(scratch);
        free(out);
        dmc_gltf_destroy(g);
    }
}

/* Bounds and symmetry: every frame of every clip is finite and keeps the
 * character's size (a walk does not shrink or explode), and the bind pose is
 * mirror-symmetric: Fox about x = 0 (to 0.2 units of 88: its mesh is not
 * exactly symmetric), CesiumMan (Z-up in its mesh) about y = 0. */
static void test_characters(void **state)
{
    static const char *files[2] = {"gltf/Fox.glb", "gltf/CesiumMan.glb"};
    static const int axis[2] = {0, 1};
    static const double tol[2] = {0.005, 1e-5};
    int k;
    (void)state;
    for (k = 0; k < 2; k++) {
        dmc_gltf *g = open_shared(files[k]);
        uint32_t c, f, v, V = dmc_gltf_vertex_count(g);
        for (c = 0; c < dmc_gltf_clip_count(g); c++) {
            dmc_animation *a = NULL;
            dmc_error err = {0};
            double ext0 = 0;
            assert_int_equal(dmc_gltf_bake(g, c, 30, NULL, &a, &err), DMC_OK);
            assert_int_equal(dmc_animation_check_finite(a, &err), DMC_OK);
            for (f = 0; f < dmc_animation_frame_count(a); f++) {
                const float *p = dmc_animation_positions_const(a) + (size_t)f * V * 3;
                double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, ext;
                int j;
                for (v = 0; v < V; v++)
                    for (j = 0; j < 3; j++) {
                        lo[j] = fmin(lo[j], p[3 * v + j]);
                        hi[j] = fmax(hi[j], p[3 * v + j]);
                    }
                ext = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) +
                           (hi[2] - lo[2]) * (hi[2] - lo[2]));
                if (f == 0)
                    ext0 = ext;
                assert_true(ext > 0.6 * ext0 && ext < 1.6 * ext0);
            }
            dmc_animation_destroy(a);
        }
        {
            /* mirror symmetry of the bind pose: each vertex's mirror image
             * (x -> -x) is another vertex, to 1% of the extent */
            const dmc_gltf_scene *sc = &g->scene;
            const dmc_gltf_primitive *pr = &sc->meshes[sc->nodes[sc->instances[0]].mesh].primitives[0];
            double ext = 0, worst = 0;
            uint32_t u;
            for (v = 0; v < pr->vertex_count * 3; v++)
                ext = fmax(ext, fabs(pr->positions[v]));
            for (v = 0; v < pr->vertex_count; v += 7) {
                double best = HUGE_VAL;
                const float *p = pr->positions + 3 * (size_t)v;
                for (u = 0; u < pr->vertex_count; u++) {
                    const float *q = pr->positions + 3 * (size_t)u;
                    double d = 0;
                    int j;
                    for (j = 0; j < 3; j++)
                        d += fabs(p[j] - (j == axis[k] ? -q[j] : q[j]));
                    best = fmin(best, d);
                }
                worst = fmax(worst, best);
            }
            print_message("%s: mirror asymmetry %.3g of extent %.3g\n", files[k], worst, ext);
            assert_true(worst < tol[k] * ext);
        }
        dmc_gltf_destroy(g);
    }
}

/* Welded counts of the shared assets, bit-exact and at the default
 * tolerance: the same (their seam copies are bit-equal, and the tolerance
 * welds nothing else), so every glTF vertex is exactly where its welded
 * vertex is, in every frame. */
static void test_weld_counts(void **state)
{
    static const struct { const char *file; uint32_t gltf, welded; } cases[] = {
        {"gltf/Fox.glb", 1728, 290},
        {"gltf/AnimatedMorphCube.gltf", 24, 8},
        {"gltf/SimpleSkin.gltf", 10, 10},
        {"gltf/CesiumMan.glb", 3273, 2338},
        {"gltf/MorphStressTest.gltf", 1528, 1224},
    };
    size_t k;
    int t;
    (void)state;
    for (k = 0; k < sizeof cases / sizeof cases[0]; k++)
        for (t = 0; t < 2; t++) {
            dmc_gltf *g = open_shared(cases[k].file);
            dmc_animation *a = NULL, *w = NULL;
            dmc_error err = {0};
            uint32_t *map, v, f;
            assert_int_equal(dmc_gltf_bake(g, 0, 30, NULL, &a, &err), DMC_OK);
            assert_int_equal(dmc_animation_vertex_count(a), cases[k].gltf);
            map = malloc(cases[k].gltf * sizeof *map);
            assert_int_equal(dmc_weld(a, t ? DMC_WELD_TOLERANCE_DEFAULT : 0, NULL, &w, map, &err), DMC_OK);
            assert_int_equal(dmc_animation_vertex_count(w), cases[k].welded);
            assert_int_equal(dmc_animation_triangle_count(w), dmc_animation_triangle_count(a));
            for (f = 0; f < dmc_animation_frame_count(a); f++)
                for (v = 0; v < cases[k].gltf; v++)
                    assert_memory_equal(dmc_animation_positions_const(a) + ((size_t)f * cases[k].gltf + v) * 3,
                                        dmc_animation_positions_const(w) + ((size_t)f * cases[k].welded + map[v]) * 3,
                                        12);
            free(map);
            dmc_animation_destroy(a);
            dmc_animation_destroy(w);
            dmc_gltf_destroy(g);
        }
}

static void test_weld_needs_every_frame(void **state)
{
    int t;
    (void)state;
    for (t = 0; t < 2; t++) {
        /* vertices 0 and 2 meet in frame 0 only; 1 and 3 in both frames */
        dmc_animation *a = NULL, *w = NULL;
        dmc_error err = {0};
        uint32_t map[4], tris[6] = {0, 1, 2, 2, 1, 3};
        float *p;
        assert_int_equal(dmc_animation_create(4, 2, NULL, &a, &err), DMC_OK);
        p = dmc_animation_positions(a);
        p[3] = 1;           /* v1 (1, 0, 0) */
        p[9] = 1;           /* v3 (1, 0, 0); v0 and v2 at the origin */
        p[12 + 3] = 1;      /* frame 1: v1, v3 at (1, 0, 0), v2 moves, -0 at v0 */
        p[12 + 9] = 1;
        p[12 + 6] = 0.5f;
        p[12 + 1] = -0.0f;
        assert_int_equal(dmc_animation_set_triangles(a, tris, 2, &err), DMC_OK);
        assert_int_equal(dmc_weld(a, t ? DMC_WELD_TOLERANCE_DEFAULT : 0, NULL, &w, map, &err), DMC_OK);
        assert_int_equal(dmc_animation_vertex_count(w), 3);
        assert_int_equal(map[0], 0);
        assert_int_equal(map[1], 1);
        assert_int_equal(map[2], 2);
        assert_int_equal(map[3], 1);
        assert_int_equal(dmc_animation_triangles(w)[5], 1);
        dmc_animation_destroy(a);
        dmc_animation_destroy(w);
    }
}

/* V vertices over F frames (pos: F x V x 3), T triangles, welded at tol:
 * the welded count, the map in map. */
static uint32_t weld_count(uint32_t V, uint32_t F, const float *pos, const uint32_t *tris, uint32_t T, double tol,
                           uint32_t *map)
{
    dmc_animation *a = NULL, *w = NULL;
    dmc_error err = {0};
    uint32_t W;
    assert_int_equal(dmc_animation_create(V, F, NULL, &a, &err), DMC_OK);
    memcpy(dmc_animation_positions(a), pos, (size_t)V * F * 3 * sizeof *pos);
    if (T)
        assert_int_equal(dmc_animation_set_triangles(a, tris, T, &err), DMC_OK);
    if (dmc_weld(a, tol, NULL, &w, map, &err) != DMC_OK)
        fail_msg("%s", err.message);
    W = dmc_animation_vertex_count(w);
    dmc_animation_destroy(a);
    dmc_animation_destroy(w);
    return W;
}

/* The tolerance (a fraction of the diagonal over all frames): copies a
 * float rounding apart weld; vertices a tolerance apart in one frame, two
 * corners of one triangle and a chain of close vertices do not collapse. */
static void test_weld_tolerance(void **state)
{
    const double D = DMC_WELD_TOLERANCE_DEFAULT;
    /* a quad split at a seam: v3 is v1's copy, one float step away in
     * frame 1 (1.00000012 instead of 1), as skin weights rounded
     * differently give */
    float quad[2][4][3] = {{{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}}, {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}, {1, 0, 0}}};
    uint32_t quad_tris[6] = {0, 1, 2, 2, 3, 0}, map[9], i;
    float sliver[2][3][3] = {{{0, 0, 0}, {1, 0, 0}, {1, 1e-6f, 0}}, {{0, 0, 0}, {1, 0, 0}, {1, 1e-6f, 0}}};
    uint32_t sliver_tri[3] = {0, 1, 2};
    float chain[9][3] = {{0}}, apart[2][4][3];
    dmc_animation *a = NULL, *w = NULL;
    dmc_error err = {0};
    (void)state;
    quad[1][3][0] = nextafterf(1, 2);
    assert_int_equal(weld_count(4, 2, &quad[0][0][0], quad_tris, 2, 0, map), 4);
    assert_int_equal(weld_count(4, 2, &quad[0][0][0], quad_tris, 2, D, map), 3);
    assert_int_equal(map[3], 1);
    /* the same copy a hundredth of the diagonal away in frame 1 */
    memcpy(apart, quad, sizeof apart);
    apart[1][3][0] = 1.014f;
    assert_int_equal(weld_count(4, 2, &apart[0][0][0], quad_tris, 2, D, map), 4);
    assert_int_equal(weld_count(4, 2, &apart[0][0][0], quad_tris, 2, 0.01, map), 3);
    /* a sliver: corners 1 and 2 within the tolerance in every frame stay
     * apart (no edge collapses), but weld without the triangle */
    assert_int_equal(weld_count(3, 2, &sliver[0][0][0], sliver_tri, 1, D, map), 3);
    assert_int_equal(weld_count(3, 2, &sliver[0][0][0], NULL, 0, D, map), 2);
    /* bit-equal corners of one triangle weld, as without a tolerance */
    sliver[0][2][1] = sliver[1][2][1] = 0;
    assert_int_equal(weld_count(3, 2, &sliver[0][0][0], sliver_tri, 1, D, map), 2);
    /* a chain 0.6 tolerance apart (diagonal 1 from the ninth vertex): each
     * vertex joins a first vertex within the tolerance, so pairs, not one */
    for (i = 0; i < 8; i++)
        chain[i][0] = (float)(i * 0.6e-5);
    chain[8][0] = 1;
    assert_int_equal(weld_count(9, 1, &chain[0][0], NULL, 0, D, map), 5);
    for (i = 0; i < 9; i++)
        assert_int_equal(map[i], i / 2);
    /* tolerances out of range */
    assert_int_equal(dmc_animation_create(4, 2, NULL, &a, &err), DMC_OK);
    assert_int_equal(dmc_weld(a, -1, NULL, &w, map, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_string_equal(err.message, "dmc_weld: tolerance -1 is not in 0..0.01");
    assert_int_equal(dmc_weld(a, 0.02, NULL, &w, map, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_int_equal(dmc_weld(a, NAN, NULL, &w, map, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_null(w);
    /* every vertex at one point: one vertex, whatever the tolerance */
    assert_int_equal(dmc_weld(a, D, NULL, &w, map, &err), DMC_OK);
    assert_int_equal(dmc_animation_vertex_count(w), 1);
    dmc_animation_destroy(w);
    dmc_animation_destroy(a);
}

/* ---- the vertex map through encoder and decoder ------------------------------------------ */

typedef struct encoded {
    uint8_t *bytes;
    size_t size;
    dmc_animation *baked, *welded;
    uint32_t *map;
} encoded;

static void map_input(const dmc_gltf *g, const encoded *e, int keep_order, uint32_t uv_bits,
                      dmc_vertex_map_input *vm)
{
    vm->vertex_count = dmc_animation_vertex_count(e->baked);
    vm->map = e->map;
    vm->triangles = dmc_animation_triangles(e->baked);
    vm->texcoords = uv_bits ? dmc_gltf_texcoords(g) : NULL;
    vm->uv_bits = uv_bits;
    vm->keep_order = keep_order;
}

static void encode_with_map(dmc_gltf *g, uint32_t clip, int keep_order, uint32_t uv_bits, double tolerance, encoded *e)
{
    dmc_error err = {0};
    dmc_encoder_params p;
    dmc_vertex_map_input vm;
    dmc_encode_stats plain_stats, stats;
    uint8_t *plain = NULL;
    size_t plain_size = 0, head;
    dmc_encoder_params_default(&p);
    p.basis_count = 16;
    p.anchor_trials = 1;
    assert_int_equal(dmc_gltf_bake(g, clip, 30, NULL, &e->baked, &err), DMC_OK);
    e->map = malloc(dmc_animation_vertex_count(e->baked) * sizeof *e->map);
    assert_int_equal(dmc_weld(e->baked, tolerance, NULL, &e->welded, e->map, &err), DMC_OK);
    assert_int_equal(dmc_encode(e->welded, &p, NULL, &plain, &plain_size, &plain_stats, &err), DMC_OK);
    assert_int_equal(plain_stats.vertex_map_bytes, 0);
    map_input(g, e, keep_order, uv_bits, &vm);
    p.vertex_map = &vm;
    if (dmc_encode(e->welded, &p, NULL, &e->bytes, &e->size, &stats, &err) != DMC_OK)
        fail_msg("%s", err.message);
    /* the geometry is untouched: the file without its vmap chunk (right
     * after HEAD) is the plain one, byte for byte */
    head = (size_t)stats.header_bytes;
    assert_true(stats.vertex_map_bytes > 12);
    assert_int_equal(e->size, plain_size + stats.vertex_map_bytes);
    assert_int_equal(stats.total_bytes, e->size);
    assert_int_equal(stats.connectivity_bytes, plain_stats.connectivity_bytes);
    assert_memory_equal(e->bytes, plain, head);
    assert_memory_equal(e->bytes + head + stats.vertex_map_bytes, plain + head, plain_size - head);
    dmc_buffer_free(NULL, plain);
}

static void free_encoded(encoded *e)
{
    dmc_buffer_free(NULL, e->bytes);
    dmc_animation_destroy(e->baked);
    dmc_animation_destroy(e->welded);
    free(e->map);
}

static dmc_decoder *decode_all(const uint8_t *data, size_t size)
{
    dmc_decoder *d = NULL;
    dmc_error err = {0};
    dmc_event ev = {DMC_EVENT_NEED_DATA, 0};
    assert_int_equal(dmc_decoder_create(NULL, &d, &err), DMC_OK);
    assert_int_equal(dmc_decoder_push(d, data, size, &err), DMC_OK);
    dmc_decoder_finish(d);
    while (ev.type != DMC_EVENT_END)
        if (dmc_decoder_next(d, &ev, &err) != DMC_OK)
            fail_msg("%s", err.message);
    return d;
}

static void test_vertex_map_round_trip(void **state)
{
    dmc_gltf *g = open_shared("gltf/Fox.glb");
    int keep;
    (void)state;
    for (keep = 0; keep < 2; keep++) {
        encoded e;
        dmc_decoder *d;
        dmc_vertex_map vm;
        dmc_stream_info info;
        const uint32_t *dec;
        const float *uv = dmc_gltf_texcoords(g);
        float *frame;
        uint32_t G = dmc_gltf_vertex_count(g), i, f;
        size_t c;
        double worst = 0;
        encode_with_map(g, 1, keep, 12, DMC_WELD_TOLERANCE_DEFAULT, &e);
        d = decode_all(e.bytes, e.size);
        assert_int_equal(dmc_decoder_info(d, &info), DMC_OK);
        assert_int_equal(info.vertex_count, 290);
        assert_int_equal(dmc_decoder_vertex_map(d, &vm), DMC_OK);
        assert_int_equal(vm.original_order, keep);
        /* with the order: every glTF vertex; without: the 434 distinct (position, UV) pairs */
        assert_int_equal(vm.vertex_count, keep ? G : 434);
        dec = dmc_decoder_triangles(d);
        for (c = 0; c < (size_t)info.triangle_count * 3; c++) {
            assert_true(vm.triangles[c] < vm.vertex_count);
            assert_int_equal(vm.source[vm.triangles[c]], dec[c]);
        }
        assert_non_null(vm.texcoords);
        frame = malloc(290 * 3 * sizeof *frame);
        for (f = 0; f < info.frame_count; f += 5) {
            const float *ref = dmc_animation_positions_const(e.baked) + (size_t)f * G * 3;
            dmc_error err = {0};
            assert_int_equal(dmc_decoder_frame_positions(d, f, 0, frame, &err), DMC_OK);
            if (keep) /* glTF vertex g is output vertex g: close to the baked one */
                for (i = 0; i < G; i++) {
                    int a;
                    for (a = 0; a < 3; a++)
                        worst = fmax(worst, fabs(frame[3 * vm.source[i] + a] - ref[3 * i + a]));
                }
        }
        if (!keep) {
            /* each merged output vertex is a glTF vertex: one welded to its
             * source, with its UV (12 bits: within 1/8190) */
            uint32_t *new_to_old = malloc(290 * sizeof *new_to_old);
            dmc_error err = {0};
            assert_int_equal(dmc_vertex_order(e.welded, NULL, new_to_old, &err), DMC_OK);
            for (i = 0; i < vm.vertex_count; i++) {
                uint32_t g2;
                int found = 0;
                for (g2 = 0; g2 < G && !found; g2++)
                    found = e.map[g2] == new_to_old[vm.source[i]] && fabs(vm.texcoords[2 * i] - uv[2 * g2]) < 1.3e-4 &&
                            fabs(vm.texcoords[2 * i + 1] - uv[2 * g2 + 1]) < 1.3e-4;
                if (!found)
                    fail_msg("output vertex %u (source %u, uv %g %g) is no glTF vertex", i, vm.source[i],
                             vm.texcoords[2 * i], vm.texcoords[2 * i + 1]);
            }
            free(new_to_old);
        }
        if (keep) {
            print_message("Fox Walk, 16 basis vectors: worst glTF vertex error %.3g\n", worst);
            assert_true(worst < 5.0); /* Fox is 165 units tall */
            for (i = 0; i < G; i++) /* 12-bit UVs over [0, 1]: within 1/8190 */
                assert_true(fabs(vm.texcoords[2 * i] - uv[2 * i]) < 1.3e-4 &&
                            fabs(vm.texcoords[2 * i + 1] - uv[2 * i + 1]) < 1.3e-4);
        }
        free(frame);
        dmc_decoder_destroy(d);
        /* dmc_decode ignores the map: the coded vertices */
        {
            dmc_animation *a = NULL;
            dmc_error err = {0};
            assert_int_equal(dmc_decode(e.bytes, e.size, NULL, &a, &err), DMC_OK);
            assert_int_equal(dmc_animation_vertex_count(a), 290);
            dmc_animation_destroy(a);
        }
        free_encoded(&e);
    }
    dmc_gltf_destroy(g);
}

/* A skinned grid split at a UV seam whose two copies of each seam vertex
 * have their skin weights rounded differently: 8 decimals on the left, 7
 * on the right, as Blender exported RiggedSimple (0.01582682 against
 * 0.0158268). SEAM_NX x SEAM_NY vertices over [0, 1] x [0, 2] (grid
 * vertex (i, j) is glTF vertex j SEAM_NX + i), column SEAM_COL doubled
 * (the right-hand copy of (SEAM_COL, j) is glTF vertex SEAM_NX SEAM_NY +
 * j, with another UV); joint 2 (at y = 1) bends 60 degrees about x over 1 s. */
#define SEAM_NX 9
#define SEAM_NY 9
#define SEAM_COL 4
enum { SEAM_G = SEAM_NX * SEAM_NY, SEAM_V = SEAM_G + SEAM_NY, SEAM_T = (SEAM_NX - 1) * (SEAM_NY - 1) * 2 };

static uint32_t seam_vertex(uint32_t i, uint32_t j, int right_of_seam)
{
    return i == SEAM_COL && right_of_seam ? SEAM_G + j : j * SEAM_NX + i;
}

static char *seam_gltf(void)
{
    static float pos[SEAM_V * 3], uv[SEAM_V * 2], wts[SEAM_V * 4], misc[2 + 8 + 32];
    static uint8_t joints[SEAM_V * 4], blob[8192];
    static uint16_t idx[SEAM_T * 3];
    static char b64[11000];
    size_t off[9], n = 0, k, cap = 20000;
    uint32_t i, j, t = 0;
    char *json = malloc(cap);
    assert_non_null(json);
    for (j = 0; j < SEAM_NY; j++)
        for (i = 0; i <= SEAM_NX; i++) {
            /* i == SEAM_NX: the right-hand copy of (SEAM_COL, j) */
            uint32_t v = i < SEAM_NX ? j * SEAM_NX + i : SEAM_G + j, c = i < SEAM_NX ? i : SEAM_COL;
            double x = c / (SEAM_NX - 1.0), y = 2.0 * j / (SEAM_NY - 1), tt = j / (SEAM_NY - 1.0);
            double w1 = 0.0158268213 + 0.95 * tt * tt, scale = i < SEAM_NX ? 1e8 : 1e7;
            w1 = floor(w1 * scale + 0.5) / scale;
            pos[3 * v] = (float)x;
            pos[3 * v + 1] = (float)y;
            pos[3 * v + 2] = 0;
            uv[2 * v] = (float)(i < SEAM_NX ? x : x + 0.25);
            uv[2 * v + 1] = (float)(y / 2);
            joints[4 * v] = 0;
            joints[4 * v + 1] = 1;
            joints[4 * v + 2] = joints[4 * v + 3] = 0;
            wts[4 * v] = (float)(floor((1 - w1) * scale + 0.5) / scale);
            wts[4 * v + 1] = (float)w1;
            wts[4 * v + 2] = wts[4 * v + 3] = 0;
        }
    for (j = 0; j + 1 < SEAM_NY; j++)
        for (i = 0; i + 1 < SEAM_NX; i++) {
            int right = i == SEAM_COL; /* the cell right of the seam uses the copies */
            uint32_t a = seam_vertex(i, j, right), b = seam_vertex(i + 1, j, right), c = seam_vertex(i + 1, j + 1, right),
                     d = seam_vertex(i, j + 1, right);
            idx[t++] = (uint16_t)a, idx[t++] = (uint16_t)b, idx[t++] = (uint16_t)c;
            idx[t++] = (uint16_t)a, idx[t++] = (uint16_t)c, idx[t++] = (uint16_t)d;
        }
    /* key times 0, 1; rotations identity and 60 degrees about x; inverse
     * bind matrices: identity, translation (0, -1, 0) */
    memset(misc, 0, sizeof misc);
    misc[1] = 1;
    misc[2 + 3] = 1;
    misc[2 + 4] = (float)sin(PI / 6);
    misc[2 + 7] = (float)cos(PI / 6);
    for (k = 0; k < 4; k++)
        misc[10 + 5 * k] = misc[26 + 5 * k] = 1;
    misc[26 + 13] = -1;
#define SEAM_PUT(p, bytes) (off[n++] = (size_t)(cur - blob), memcpy(cur, p, bytes), cur += (bytes))
    {
        uint8_t *cur = blob;
        SEAM_PUT(pos, sizeof pos);
        SEAM_PUT(uv, sizeof uv);
        SEAM_PUT(joints, sizeof joints);
        SEAM_PUT(wts, sizeof wts);
        SEAM_PUT(idx, sizeof idx);
        SEAM_PUT(misc, 8);
        SEAM_PUT(misc + 2, 32);
        SEAM_PUT(misc + 10, 128);
        off[n] = (size_t)(cur - blob);
    }
#undef SEAM_PUT
    base64(blob, off[n], b64);
    snprintf(json, cap,
             "{\"asset\":{\"version\":\"2.0\"},\"scenes\":[{\"nodes\":[0,1]}],"
             "\"nodes\":[{\"mesh\":0,\"skin\":0},{\"children\":[2]},{\"translation\":[0,1,0]}],"
             "\"skins\":[{\"joints\":[1,2],\"inverseBindMatrices\":7}],"
             "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0,\"TEXCOORD_0\":1,\"JOINTS_0\":2,"
             "\"WEIGHTS_0\":3},\"indices\":4}]}],"
             "\"animations\":[{\"name\":\"bend\",\"channels\":[{\"sampler\":0,\"target\":{\"node\":2,\"path\":\"rotation\"}}],"
             "\"samplers\":[{\"input\":5,\"output\":6}]}],"
             "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"data:application/octet-stream;base64,%s\"}],"
             "\"bufferViews\":[{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,"
             "\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,"
             "\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,"
             "\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,\"byteLength\":%zu},{\"buffer\":0,\"byteOffset\":%zu,"
             "\"byteLength\":%zu}],"
             "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":%d,\"type\":\"VEC3\"},"
             "{\"bufferView\":1,\"componentType\":5126,\"count\":%d,\"type\":\"VEC2\"},"
             "{\"bufferView\":2,\"componentType\":5121,\"count\":%d,\"type\":\"VEC4\"},"
             "{\"bufferView\":3,\"componentType\":5126,\"count\":%d,\"type\":\"VEC4\"},"
             "{\"bufferView\":4,\"componentType\":5123,\"count\":%d,\"type\":\"SCALAR\"},"
             "{\"bufferView\":5,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\",\"min\":[0],\"max\":[1]},"
             "{\"bufferView\":6,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"},"
             "{\"bufferView\":7,\"componentType\":5126,\"count\":2,\"type\":\"MAT4\"}]}",
             off[n], b64, off[0], off[1] - off[0], off[1], off[2] - off[1], off[2], off[3] - off[2], off[3],
             off[4] - off[3], off[4], off[5] - off[4], off[5], off[6] - off[5], off[6], off[7] - off[6], off[7],
             off[8] - off[7], SEAM_V, SEAM_V, SEAM_V, SEAM_V, SEAM_T * 3);
    return json;
}

/* The crack along the seam: the largest distance, over all frames, between
 * the decoded positions of the two copies of a seam vertex, relative to
 * the diagonal of the baked frames' box. Coded apart (bit-exact welding:
 * the copies differ by a float rounding in the bent frames) they open a
 * crack; welded at the default tolerance they are one coded vertex, and
 * the crack is 0. */
static void test_seam_crack(void **state)
{
    char *json = seam_gltf();
    dmc_gltf *g = open_ok(json);
    double crack[2], source = 0;
    int k;
    (void)state;
    assert_int_equal(dmc_gltf_vertex_count(g), SEAM_V);
    for (k = 0; k < 2; k++) {
        encoded e;
        dmc_decoder *d;
        dmc_vertex_map vm;
        dmc_stream_info info;
        float *frame = malloc(SEAM_V * 3 * sizeof *frame);
        const float *baked;
        double lo[3] = {HUGE_VAL, HUGE_VAL, HUGE_VAL}, hi[3] = {-HUGE_VAL, -HUGE_VAL, -HUGE_VAL}, diag;
        uint32_t f, j, F, v;
        encode_with_map(g, 0, 1, 12, k ? DMC_WELD_TOLERANCE_DEFAULT : 0, &e);
        F = dmc_animation_frame_count(e.baked);
        assert_int_equal(F, 31);
        baked = dmc_animation_positions_const(e.baked);
        for (v = 0; v < SEAM_V * F; v++)
            for (j = 0; j < 3; j++) {
                lo[j] = fmin(lo[j], baked[3 * v + j]);
                hi[j] = fmax(hi[j], baked[3 * v + j]);
            }
        diag = sqrt((hi[0] - lo[0]) * (hi[0] - lo[0]) + (hi[1] - lo[1]) * (hi[1] - lo[1]) + (hi[2] - lo[2]) * (hi[2] - lo[2]));
        /* bit-exact welding leaves copies apart; the tolerance welds the grid */
        /* bit-exact, only one of the 9 seam pairs (a row whose weights
         * round alike to 7 and 8 decimals) welds (89); the tolerance welds
         * them all (81) */
        assert_int_equal(dmc_animation_vertex_count(e.welded), k ? SEAM_G : SEAM_V - 1);
        print_message("seam grid, tolerance %g: %u glTF vertices welded to %u\n", k ? DMC_WELD_TOLERANCE_DEFAULT : 0.0,
                      SEAM_V, dmc_animation_vertex_count(e.welded));
        d = decode_all(e.bytes, e.size);
        assert_int_equal(dmc_decoder_info(d, &info), DMC_OK);
        assert_int_equal(dmc_decoder_vertex_map(d, &vm), DMC_OK);
        assert_int_equal(vm.vertex_count, SEAM_V); /* glTF order: output vertex g is glTF vertex g */
        crack[k] = 0;
        for (f = 0; f < F; f++) {
            dmc_error err = {0};
            assert_int_equal(dmc_decoder_frame_positions(d, f, 0, frame, &err), DMC_OK);
            for (j = 0; j < SEAM_NY; j++) {
                const float *l = frame + 3 * vm.source[j * SEAM_NX + SEAM_COL], *r = frame + 3 * vm.source[SEAM_G + j];
                const float *bl = baked + 3 * ((size_t)f * SEAM_V + j * SEAM_NX + SEAM_COL),
                            *br = baked + 3 * ((size_t)f * SEAM_V + SEAM_G + j);
                crack[k] = fmax(crack[k], sqrt((l[0] - r[0]) * (l[0] - r[0]) + (l[1] - r[1]) * (l[1] - r[1]) +
                                               (l[2] - r[2]) * (l[2] - r[2])) / diag);
                source = fmax(source, sqrt((bl[0] - br[0]) * (bl[0] - br[0]) + (bl[1] - br[1]) * (bl[1] - br[1]) +
                                           (bl[2] - br[2]) * (bl[2] - br[2])) / diag);
            }
        }
        free(frame);
        dmc_decoder_destroy(d);
        free_encoded(&e);
    }
    print_message("seam crack: %.3g of the diagonal in the baked frames; decoded %.3g coded apart, %.3g welded\n",
                  source, crack[0], crack[1]);
    assert_true(source > 0 && source < 1e-6);
    assert_true(crack[0] > 1e-3); /* measured 0.00559 (0.56% of the diagonal) at -b 16 */
    assert_true(crack[1] == 0);
    dmc_gltf_destroy(g);
    free(json);
}

/* Every truncation and many byte changes of a file with a vmap chunk: an
 * error naming the problem (or a clean decode), never a crash; corrupted
 * vmap payloads (CRC recomputed) give "vmap" errors. */
static void fix_crc(uint8_t *file, size_t off, uint32_t len)
{
    /* CRC-32 as FORMAT.md defines it, written here independently */
    uint32_t crc = 0xFFFFFFFFu, k;
    size_t i;
    for (i = off; i < off + 8 + len; i++) {
        crc ^= file[i];
        for (k = 0; k < 8; k++)
            crc = crc & 1 ? (crc >> 1) ^ 0xEDB88320u : crc >> 1;
    }
    crc ^= 0xFFFFFFFFu;
    file[off + 8 + len] = (uint8_t)crc;
    file[off + 9 + len] = (uint8_t)(crc >> 8);
    file[off + 10 + len] = (uint8_t)(crc >> 16);
    file[off + 11 + len] = (uint8_t)(crc >> 24);
}

static void test_vertex_map_hostile(void **state)
{
    dmc_gltf *g = open_shared("gltf/AnimatedMorphCube.gltf");
    encoded e;
    size_t off = 8, i, vmap_off = 0;
    uint32_t len = 0;
    int vmap_errors = 0, b;
    (void)state;
    encode_with_map(g, 0, 1, 0, DMC_WELD_TOLERANCE_DEFAULT, &e);
    while (off + 8 <= e.size) {
        len = (uint32_t)e.bytes[off + 4] | (uint32_t)e.bytes[off + 5] << 8 | (uint32_t)e.bytes[off + 6] << 16 |
              (uint32_t)e.bytes[off + 7] << 24;
        if (!memcmp(e.bytes + off, "vmap", 4)) {
            vmap_off = off;
            break;
        }
        off += len + 12;
    }
    assert_true(vmap_off > 0);
    for (i = 0; i < e.size; i++) {
        dmc_animation *a = NULL;
        dmc_error err = {0};
        if (dmc_decode(e.bytes, i, NULL, &a, &err) == DMC_OK)
            fail_msg("a truncation to %zu bytes decoded", i);
        assert_true(err.message[0] != 0);
    }
    for (i = vmap_off + 8; i < vmap_off + 8 + len; i++)
        for (b = 0; b < 8; b += 3) {
            dmc_decoder *d = NULL;
            dmc_error err = {0};
            dmc_event ev = {DMC_EVENT_NEED_DATA, 0};
            dmc_status st = DMC_OK;
            uint8_t *copy = malloc(e.size);
            memcpy(copy, e.bytes, e.size);
            copy[i] ^= (uint8_t)(1u << b);
            fix_crc(copy, vmap_off, len);
            dmc_decoder_create(NULL, &d, &err);
            dmc_decoder_push(d, copy, e.size, &err);
            dmc_decoder_finish(d);
            while (st == DMC_OK && ev.type != DMC_EVENT_END)
                st = dmc_decoder_next(d, &ev, &err);
            if (st != DMC_OK) {
                assert_int_equal(st, DMC_ERROR_FORMAT);
                assert_non_null(strstr(err.message, "vmap"));
                vmap_errors++;
            } else {
                dmc_vertex_map vm;
                size_t c;
                assert_int_equal(dmc_decoder_vertex_map(d, &vm), DMC_OK);
                for (c = 0; c < 36; c++)
                    assert_true(vm.triangles[c] < vm.vertex_count && vm.source[vm.triangles[c]] < 8);
            }
            dmc_decoder_destroy(d);
            free(copy);
        }
    print_message("%d of %u vmap corruptions refused\n", vmap_errors, len * 3);
    assert_true(vmap_errors > 0);
    free_encoded(&e);
    dmc_gltf_destroy(g);
}

static void test_vertex_map_mismatch(void **state)
{
    dmc_gltf *g = open_shared("gltf/SimpleSkin.gltf");
    encoded e;
    uint8_t *out = NULL;
    size_t n = 0;
    dmc_error err = {0};
    dmc_encoder_params p;
    dmc_vertex_map_input vm;
    uint32_t bad[24], bad_map[10], i;
    float uv[20];
    (void)state;
    encode_with_map(g, 0, 0, 0, DMC_WELD_TOLERANCE_DEFAULT, &e);
    assert_int_equal(dmc_animation_vertex_count(e.baked), 10);
    dmc_encoder_params_default(&p);
    p.basis_count = 16;
    p.anchor_trials = 1;
    p.vertex_map = &vm;
    /* triangles that do not go with the map */
    memcpy(bad, dmc_animation_triangles(e.baked), sizeof bad);
    bad[0] = bad[1];
    map_input(g, &e, 0, 0, &vm);
    vm.triangles = bad;
    assert_int_equal(dmc_encode(e.welded, &p, NULL, &out, &n, NULL, &err), DMC_ERROR_MISMATCH);
    assert_non_null(strstr(err.message, "corner 0 of the input triangles"));
    assert_null(out);
    /* a map entry past the encoded vertices */
    memcpy(bad_map, e.map, sizeof bad_map);
    bad_map[3] = dmc_animation_vertex_count(e.welded);
    map_input(g, &e, 0, 0, &vm);
    vm.map = bad_map;
    assert_int_equal(dmc_encode(e.welded, &p, NULL, &out, &n, NULL, &err), DMC_ERROR_MISMATCH);
    assert_non_null(strstr(err.message, "input vertex 3 maps to"));
    /* texcoords not finite, and texcoords without a bit count */
    for (i = 0; i < 20; i++)
        uv[i] = (float)i;
    uv[7] = NAN;
    map_input(g, &e, 0, 0, &vm);
    vm.texcoords = uv;
    vm.uv_bits = 8;
    assert_int_equal(dmc_encode(e.welded, &p, NULL, &out, &n, NULL, &err), DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "texture coordinate of vertex 3"));
    vm.uv_bits = 0;
    assert_int_equal(dmc_encode(e.welded, &p, NULL, &out, &n, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "uv_bits 0"));
    /* fewer input vertices than encoded ones */
    map_input(g, &e, 0, 0, &vm);
    vm.vertex_count = dmc_animation_vertex_count(e.welded) - 1;
    assert_int_equal(dmc_encode(e.welded, &p, NULL, &out, &n, NULL, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_null(out);
    free_encoded(&e);
    dmc_gltf_destroy(g);
}

/* ---- writing glTF ------------------------------------------------------------------------ */

static void test_write_read_back(void **state)
{
    dmc_gltf *g = open_shared("gltf/CesiumMan.glb"), *back = NULL;
    dmc_animation *a = NULL, *b = NULL;
    dmc_writer *w = NULL;
    dmc_error err = {0};
    char dir[64], path[128];
    uint32_t f, F, V, i;
    (void)state;
    make_temp_dir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/out.glb", dir);
    assert_int_equal(dmc_gltf_bake(g, 0, 15, NULL, &a, &err), DMC_OK);
    V = dmc_animation_vertex_count(a);
    F = dmc_animation_frame_count(a);
    assert_int_equal(dmc_writer_create(path, DMC_FORMAT_UNKNOWN, V, F, dmc_animation_timing(a), dmc_animation_triangles(a),
                                       dmc_animation_triangle_count(a), &w, &err),
                     DMC_OK);
    assert_int_equal(dmc_writer_set_texcoords(w, dmc_gltf_texcoords(g), &err), DMC_OK);
    for (f = 0; f < F; f++)
        assert_int_equal(dmc_writer_frame(w, dmc_animation_positions_const(a) + (size_t)f * V * 3, &err), DMC_OK);
    assert_int_equal(dmc_writer_finish(w, &err), DMC_OK);
    dmc_writer_destroy(w);
    /* read back: one clip of F keys, the same frames and UVs */
    assert_int_equal(dmc_gltf_create(path, NULL, &back, &err), DMC_OK);
    assert_int_equal(dmc_gltf_clip_count(back), 1);
    assert_int_equal(dmc_gltf_vertex_count(back), V);
    assert_int_equal(dmc_gltf_bake(back, 0, 0, NULL, &b, &err), DMC_OK);
    assert_int_equal(dmc_animation_frame_count(b), F);
    assert_memory_equal(dmc_animation_triangles(b), dmc_animation_triangles(a),
                        dmc_animation_triangle_count(a) * 3 * sizeof(uint32_t));
    for (i = 0; i < V * F * 3; i++)
        assert_true(fabs(dmc_animation_positions_const(b)[i] - dmc_animation_positions_const(a)[i]) < 1e-5);
    assert_memory_equal(dmc_gltf_texcoords(back), dmc_gltf_texcoords(g), V * 2 * sizeof(float));
    /* the same at the file's fps: key f is frame f */
    dmc_animation_destroy(b);
    assert_int_equal(dmc_gltf_bake(back, 0, 15, NULL, &b, &err), DMC_OK);
    assert_int_equal(dmc_animation_frame_count(b), F);
    for (i = 0; i < V * F * 3; i++)
        assert_true(fabs(dmc_animation_positions_const(b)[i] - dmc_animation_positions_const(a)[i]) < 1e-5);
    /* the writer keeps the animation's start: frames from start_frame 3 at
     * 15 fps come back as a clip from 0.2 s */
    {
        dmc_timing t = dmc_animation_timing(a);
        dmc_gltf *late = NULL;
        t.start_frame = 3.0;
        assert_int_equal(dmc_writer_create(path, DMC_FORMAT_UNKNOWN, V, F, t, dmc_animation_triangles(a),
                                           dmc_animation_triangle_count(a), &w, &err),
                         DMC_OK);
        for (f = 0; f < F; f++)
            assert_int_equal(dmc_writer_frame(w, dmc_animation_positions_const(a) + (size_t)f * V * 3, &err), DMC_OK);
        assert_int_equal(dmc_writer_finish(w, &err), DMC_OK);
        dmc_writer_destroy(w);
        assert_int_equal(dmc_gltf_create(path, NULL, &late, &err), DMC_OK);
        assert_true(fabs(dmc_gltf_clip_start(late, 0) - 3.0 / t.fps) < 1e-6);
        assert_true(fabs(dmc_gltf_clip_end(late, 0) - (3.0 + (F - 1) * t.sampling) / t.fps) < 1e-6);
        dmc_gltf_destroy(late);
    }
    dmc_animation_destroy(a);
    dmc_animation_destroy(b);
    dmc_gltf_destroy(g);
    dmc_gltf_destroy(back);
    remove_tree(dir);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_counts_before_allocation),
        cmocka_unit_test(test_slerp),
        cmocka_unit_test(test_trs),
        cmocka_unit_test(test_samplers),
        cmocka_unit_test(test_translation_interpolations),
        cmocka_unit_test(test_hierarchy_and_keys),
        cmocka_unit_test(test_fps_frames),
        cmocka_unit_test(test_bad_inputs),
        cmocka_unit_test(test_find_clip),
        cmocka_unit_test(test_required_extensions),
        cmocka_unit_test(test_points_and_lines),
        cmocka_unit_test(test_mirrored_winding),
        cmocka_unit_test(test_clip_timing),
        cmocka_unit_test(test_end_pose),
        cmocka_unit_test(test_write_start_time),
        cmocka_unit_test(test_clips_only),
        cmocka_unit_test(test_quantized),
        cmocka_unit_test(test_meshopt),
        cmocka_unit_test(test_sparse_accessor),
        cmocka_unit_test(test_weld_needs_every_frame),
        cmocka_unit_test(test_weld_tolerance),
        cmocka_unit_test(test_corrupted_files),
        cmocka_unit_test(test_simple_skin),
        cmocka_unit_test(test_morph_cube),
        cmocka_unit_test(test_rest_pose_is_bind_pose),
        cmocka_unit_test(test_characters),
        cmocka_unit_test(test_weld_counts),
        cmocka_unit_test(test_vertex_map_round_trip),
        cmocka_unit_test(test_seam_crack),
        cmocka_unit_test(test_vertex_map_hostile),
        cmocka_unit_test(test_vertex_map_mismatch),
        cmocka_unit_test(test_write_read_back),
    };
    return cmocka_run_group_tests_name("gltf", tests, NULL, NULL);
}
