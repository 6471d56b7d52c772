/*
 * make_corpus - writes the seed corpus of every fuzz target into
 * tests/fuzz/corpus/TARGET/ (run by `make fuzz-corpus`; the result is
 * committed). Seeds are small valid inputs and a few broken ones.
 */
#define _POSIX_C_SOURCE 200809L
#include "dmc.h"
#include "connectivity.h"
#include "dmc_io.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

static const char *root;

static void put(const char *target, const char *name, const void *data, size_t size)
{
    char path[1024];
    FILE *f;
    snprintf(path, sizeof path, "%s/%s", root, target);
    mkdir(path, 0755);
    snprintf(path, sizeof path, "%s/%s/%s", root, target, name);
    f = fopen(path, "wb");
    if (!f || fwrite(data, 1, size, f) != size) {
        perror(path);
        exit(1);
    }
    fclose(f);
}

static dmc_animation *wave(uint32_t nx, uint32_t ny, uint32_t F)
{
    uint32_t V = nx * ny, i, j, f, t = 0;
    uint32_t *tris = malloc((nx - 1) * (ny - 1) * 6 * sizeof *tris);
    dmc_animation *a = NULL;
    dmc_animation_create(V, F, NULL, &a, NULL);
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
    dmc_animation_set_triangles(a, tris, 2 * t, NULL);
    free(tris);
    return a;
}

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

/* Files with a vmap chunk for fuzz_decode: a grid as its own "glTF
 * layout" (identity map) with texture coordinates, or with the order. */
static void vmap_seeds(void)
{
    int keep;
    for (keep = 0; keep < 2; keep++) {
        dmc_animation *a = wave(5, 4, 6);
        uint32_t V = dmc_animation_vertex_count(a), i, *map = malloc(V * sizeof *map);
        float *uv = malloc((size_t)V * 2 * sizeof *uv);
        dmc_encoder_params p;
        dmc_vertex_map_input vm;
        uint8_t *bytes = NULL;
        size_t size = 0;
        char name[32];
        for (i = 0; i < V; i++) {
            map[i] = i;
            uv[2 * i] = dmc_animation_positions(a)[3 * i];
            uv[2 * i + 1] = dmc_animation_positions(a)[3 * i + 1];
        }
        dmc_encoder_params_default(&p);
        p.basis_count = 3;
        p.k = 6;
        vm.vertex_count = V;
        vm.map = map;
        vm.triangles = dmc_animation_triangles(a);
        vm.texcoords = keep ? NULL : uv;
        vm.uv_bits = 8;
        vm.keep_order = keep;
        p.vertex_map = &vm;
        if (dmc_encode(a, &p, NULL, &bytes, &size, NULL, NULL) != DMC_OK)
            exit(1);
        snprintf(name, sizeof name, "vmap_%d.dmc", keep);
        put("fuzz_decode", name, bytes, size);
        dmc_buffer_free(NULL, bytes);
        free(map);
        free(uv);
        dmc_animation_destroy(a);
    }
}

/* What the two triangle seeds below share after their POSITION accessor:
 * the index accessor (view 1), the key times, translations and rotations
 * (views 2-4) and the animation over them. */
#define SEED_KEYS_AND_ANIMATION                                                                                 \
    "{\"bufferView\":1,\"componentType\":5123,\"count\":3,\"type\":\"SCALAR\"},"                             \
    "{\"bufferView\":2,\"componentType\":5126,\"count\":2,\"type\":\"SCALAR\"},"                             \
    "{\"bufferView\":3,\"componentType\":5126,\"count\":2,\"type\":\"VEC3\"},"                               \
    "{\"bufferView\":4,\"componentType\":5126,\"count\":2,\"type\":\"VEC4\"}],"                              \
    "\"animations\":[{\"channels\":[{\"sampler\":0,\"target\":{\"node\":1,\"path\":\"translation\"}},"      \
    "{\"sampler\":1,\"target\":{\"node\":0,\"path\":\"rotation\"}}],"                                       \
    "\"samplers\":[{\"input\":2,\"output\":3},{\"input\":2,\"output\":4,\"interpolation\":\"STEP\"}]}]}"

/* The same triangle with KHR_mesh_quantization: SHORT positions (stride 8,
 * as vertex attributes must be 4-byte aligned), the animation's key
 * times, translations and rotations (`keys`, 16 floats) after them. */
static void quantized_seed(const float *keys)
{
    uint8_t bytes[96] = {0};
    const int16_t pos[9] = {0, 0, 0, 1, 0, 0, 0, 1, 0};
    const uint16_t idx[3] = {0, 1, 2};
    char b64[200], json[4096];
    int i, n;
    for (i = 0; i < 3; i++)
        memcpy(bytes + 8 * i, pos + 3 * i, 6);
    memcpy(bytes + 24, idx, sizeof idx);
    memcpy(bytes + 32, keys, 16 * sizeof *keys);
    base64(bytes, sizeof bytes, b64);
    n = snprintf(json, sizeof json,
                 "{\"asset\":{\"version\":\"2.0\"},\"extensionsUsed\":[\"KHR_mesh_quantization\"],"
                 "\"extensionsRequired\":[\"KHR_mesh_quantization\"],\"scenes\":[{\"nodes\":[0]}],"
                 "\"nodes\":[{\"children\":[1]},{\"mesh\":0,\"translation\":[1,0,0],\"scale\":[0.5,0.5,0.5]}],"
                 "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1}]}],"
                 "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"data:application/octet-stream;base64,%s\"}],"
                 "\"bufferViews\":[{\"buffer\":0,\"byteLength\":24,\"byteStride\":8},"
                 "{\"buffer\":0,\"byteOffset\":24,\"byteLength\":6},"
                 "{\"buffer\":0,\"byteOffset\":32,\"byteLength\":8},{\"buffer\":0,\"byteOffset\":40,\"byteLength\":24},"
                 "{\"buffer\":0,\"byteOffset\":64,\"byteLength\":32}],"
                 "\"accessors\":[{\"bufferView\":0,\"componentType\":5122,\"count\":3,\"type\":\"VEC3\","
                 "\"min\":[0,0,0],\"max\":[1,1,0]},"
                 SEED_KEYS_AND_ANIMATION,
                 sizeof bytes, b64);
    put("fuzz_gltf", "triangle_quantized.gltf", json, (size_t)n);
}

/* glTF seeds for fuzz_gltf: a triangle moved by a LINEAR translation, and
 * turned by a CUBICSPLINE-free rotation under a parent. */
static void gltf_seeds(void)
{
    float blob[9 + 2 + 2 + 6 + 8];
    uint16_t idx[4] = {0, 1, 2, 0};
    uint8_t bytes[sizeof blob + 8];
    char b64[400], json[4096];
    const float data[] = {0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 1, 0, 0, 0, 2, 0, 0, 0, 0, 0, 1, 0, 0, 0.7071068f, 0.7071068f};
    int n;
    memcpy(blob, data, sizeof data);
    memcpy(bytes, blob, 36);
    memcpy(bytes + 36, idx, 8);
    memcpy(bytes + 44, blob + 9, sizeof data - 36);
    base64(bytes, 44 + sizeof data - 36, b64);
    n = snprintf(json, sizeof json,
                 "{\"asset\":{\"version\":\"2.0\"},\"scenes\":[{\"nodes\":[0]}],"
                 "\"nodes\":[{\"children\":[1]},{\"mesh\":0,\"translation\":[1,0,0]}],"
                 "\"meshes\":[{\"primitives\":[{\"attributes\":{\"POSITION\":0},\"indices\":1}]}],"
                 "\"buffers\":[{\"byteLength\":%zu,\"uri\":\"data:application/octet-stream;base64,%s\"}],"
                 "\"bufferViews\":[{\"buffer\":0,\"byteLength\":36},{\"buffer\":0,\"byteOffset\":36,\"byteLength\":6},"
                 "{\"buffer\":0,\"byteOffset\":44,\"byteLength\":8},{\"buffer\":0,\"byteOffset\":52,\"byteLength\":24},"
                 "{\"buffer\":0,\"byteOffset\":76,\"byteLength\":32}],"
                 "\"accessors\":[{\"bufferView\":0,\"componentType\":5126,\"count\":3,\"type\":\"VEC3\"},"
                 SEED_KEYS_AND_ANIMATION,
                 44 + sizeof data - 36, b64);
    put("fuzz_gltf", "triangle.gltf", json, (size_t)n);
    put("fuzz_gltf", "cut.gltf", json, (size_t)n / 2);
    quantized_seed(data + 9);
}

static uint8_t *read_back(const char *path, size_t *n)
{
    FILE *f = fopen(path, "rb");
    uint8_t *d;
    long len;
    fseek(f, 0, SEEK_END);
    len = ftell(f);
    fseek(f, 0, SEEK_SET);
    d = malloc((size_t)len);
    *n = fread(d, 1, (size_t)len, f);
    fclose(f);
    return d;
}

/* A seed of the connectivity target from a triangle list. */
static void connectivity_seed(const char *name, uint32_t V, const uint32_t *tris, uint32_t T)
{
    dmc_alloc alloc;
    dmc_buf buf;
    uint32_t *order = malloc(V * sizeof *order);
    uint8_t *c;
    dmc_alloc_init(&alloc, NULL);
    dmc_buf_init(&buf, &alloc);
    dmc_connectivity_encode(&alloc, V, tris, T, &buf, order, NULL, NULL);
    c = malloc(buf.size + 4);
    c[0] = (uint8_t)((V - 1) >> 8);
    c[1] = (uint8_t)(V - 1);
    c[2] = (uint8_t)(T >> 8);
    c[3] = (uint8_t)T;
    memcpy(c + 4, buf.data, buf.size);
    put("fuzz_connectivity", name, c, buf.size + 4);
    free(c);
    free(order);
    dmc_buf_free(&buf);
}

int main(int argc, char **argv)
{
    struct { uint32_t nx, ny, F, B, seg; int keep; } files[] = {
        {4, 3, 5, 3, 0, 0}, {6, 5, 12, 6, 5, 1}, {5, 4, 1, 0, 0, 0}, {8, 6, 20, 8, 7, 1}, {6, 5, 12, 0, 6, 1},
    };
    size_t k;
    root = argc > 1 ? argv[1] : "tests/fuzz/corpus";
    mkdir(root, 0755);
    for (k = 0; k < sizeof files / sizeof *files; k++) {
        dmc_animation *a = wave(files[k].nx, files[k].ny, files[k].F);
        dmc_encoder_params p;
        uint8_t *bytes = NULL, *pre;
        size_t size = 0;
        char name[64];
        dmc_encoder_params_default(&p);
        p.basis_count = files[k].B;
        p.segment_frames = files[k].seg;
        p.keep_order = files[k].keep;
        p.k = 6;
        /* one seed in each mode at least: 1 Coddyc, 4 FAMC (two segments) */
        p.mode = k == 1 ? DMC_MODE_CODDYC : k == 4 ? DMC_MODE_FAMC : DMC_MODE_LAPLACIAN;
        p.famc_residual = 6;
        if (dmc_encode(a, &p, NULL, &bytes, &size, NULL, NULL) != DMC_OK)
            return 1;
        snprintf(name, sizeof name, "valid_%zu.dmc", k);
        put("fuzz_decode", name, bytes, size);
        snprintf(name, sizeof name, "truncated_%zu.dmc", k);
        put("fuzz_decode", name, bytes, size / 2);
        pre = malloc(size + 4);
        memcpy(pre, "\x07\x1f\x03\x2a", 4); /* chunk sizes for the stream target */
        memcpy(pre + 4, bytes, size);
        snprintf(name, sizeof name, "valid_%zu.bin", k);
        put("fuzz_stream", name, pre, size + 4);
        free(pre);
        /* the readers' seeds, through the library's writers */
        {
            const char *ext[3] = {"pc2", "mdd", "obj"};
            int e;
            for (e = 0; e < 3; e++) {
                char tmp[64], target[32];
                uint8_t *d;
                size_t n;
                snprintf(tmp, sizeof tmp, "/tmp/dmc-corpus-%zu.%s", k, ext[e]);
                dmc_write_animation(tmp, DMC_FORMAT_UNKNOWN, a, NULL);
                d = read_back(tmp, &n);
                snprintf(target, sizeof target, "fuzz_%s", ext[e]);
                snprintf(name, sizeof name, "valid_%zu.%s", k, ext[e]);
                put(target, name, d, n);
                snprintf(name, sizeof name, "cut_%zu.%s", k, ext[e]);
                put(target, name, d, n > 40 ? n - 7 : n / 2);
                free(d);
                remove(tmp);
            }
        }
        /* the connectivity target: counts, then a CONN stream */
        {
            dmc_alloc alloc;
            dmc_buf buf;
            uint32_t V = dmc_animation_vertex_count(a), T = dmc_animation_triangle_count(a);
            uint32_t *order = malloc(V * sizeof *order);
            uint8_t *c;
            dmc_alloc_init(&alloc, NULL);
            dmc_buf_init(&buf, &alloc);
            dmc_connectivity_encode(&alloc, V, dmc_animation_triangles(a), T, &buf, order, NULL, NULL);
            c = malloc(buf.size + 4);
            /* the target reads V = 1 + (b0 b1) % 4096, T = (b2 b3) % 8192 */
            c[0] = (uint8_t)((V - 1) >> 8);
            c[1] = (uint8_t)(V - 1);
            c[2] = (uint8_t)(T >> 8);
            c[3] = (uint8_t)T;
            memcpy(c + 4, buf.data, buf.size);
            snprintf(name, sizeof name, "grid_%zu.bin", k);
            put("fuzz_connectivity", name, c, buf.size + 4);
            free(c);
            free(order);
            dmc_buf_free(&buf);
        }
        dmc_buffer_free(NULL, bytes);
        dmc_animation_destroy(a);
    }
    {
        /* six octahedra, the last five coded as copies of the first */
        const uint32_t octa[] = {0, 1, 2, 0, 2, 3, 0, 3, 4, 0, 4, 1, 5, 2, 1, 5, 3, 2, 5, 4, 3, 5, 1, 4};
        uint32_t tris[6 * 24], i;
        for (i = 0; i < 6 * 24; i++)
            tris[i] = octa[i % 24] + 6 * (i / 24);
        connectivity_seed("copies.bin", 36, tris, 48);
    }
    {
        const char obj[] = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nvt 0 0\nf 1/1 2/1 4/1 3/1\nf -1 -2 -3\n";
        const uint8_t seeds[4][12] = {{0x10, 0x05, 0x20, 0x06, 0x01, 0x41, 0x99, 0x12, 0x7f, 0x80, 0x33, 0x44},
                                      {0x02, 0x01, 0x00, 0x81, 0x07, 0x03, 0xaa, 0x55, 0x00, 0xff, 0x10, 0x20},
                                      {0x25, 0x0b, 0x3b, 0x04, 0x09, 0x66, 0x81, 0x7e, 0x02, 0x30, 0xc0, 0x11},
                                      {0x07, 0x02, 0x05, 0x00, 0x00, 0x00, 0x80, 0x80, 0x80, 0x81, 0x82, 0x83}};
        int s;
        put("fuzz_obj", "quad.obj", obj, sizeof obj - 1);
        for (s = 0; s < 4; s++) {
            char name[32];
            snprintf(name, sizeof name, "seed_%d.bin", s);
            put("fuzz_roundtrip", name, seeds[s], sizeof seeds[s]);
        }
    }
    vmap_seeds();
    gltf_seeds();
    return 0;
}
