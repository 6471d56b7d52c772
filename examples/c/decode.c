/*
 * decode.c - a program on the decoder alone: reads a .dmc and writes its
 * frames as a PC2 point cache, in the file's stored vertex order where it
 * has one (as `dmcdec IN.dmc -o OUT.pc2` does). It links against
 * libdmc_dec, which needs libc and libm only:
 *
 *   cc -std=c99 -Iinclude examples/c/decode.c build/release/lib/libdmc_dec.a -lm -o decode
 *   ./decode IN.dmc OUT.pc2
 *
 * or, installed: cc decode.c $(pkg-config --cflags --libs dmc_dec)
 */
#include "dmc.h"

#include <stdio.h>
#include <stdlib.h>
#include <string.h>

static unsigned char *read_all(const char *path, size_t *size)
{
    FILE *f = fopen(path, "rb");
    unsigned char *data = NULL;
    size_t cap = 0, n = 0;
    if (!f)
        return NULL;
    for (;;) {
        size_t got;
        if (n == cap) {
            unsigned char *grown = realloc(data, cap = cap ? 2 * cap : 65536);
            if (!grown) {
                free(data);
                fclose(f);
                return NULL;
            }
            data = grown;
        }
        got = fread(data + n, 1, cap - n, f);
        n += got;
        if (got == 0)
            break;
    }
    fclose(f);
    *size = n;
    return data;
}

static void put_le32(unsigned char *p, uint32_t v)
{
    p[0] = (unsigned char)v;
    p[1] = (unsigned char)(v >> 8);
    p[2] = (unsigned char)(v >> 16);
    p[3] = (unsigned char)(v >> 24);
}

static uint32_t float_bits(float x)
{
    uint32_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

/* PC2: "POINTCACHE2\0", version 1, vertex count, start frame, sampling,
 * frame count, then little-endian float32 x, y, z per vertex and frame. */
static int write_pc2(const char *path, const dmc_animation *a)
{
    uint32_t V = dmc_animation_vertex_count(a), F = dmc_animation_frame_count(a);
    const float *pos = dmc_animation_positions_const(a);
    dmc_timing t = dmc_animation_timing(a);
    unsigned char header[32], word[4];
    size_t i, n = (size_t)V * F * 3;
    FILE *f = fopen(path, "wb");
    if (!f)
        return 0;
    memcpy(header, "POINTCACHE2", 12);
    put_le32(header + 12, 1);
    put_le32(header + 16, V);
    put_le32(header + 20, float_bits((float)t.start_frame));
    put_le32(header + 24, float_bits((float)t.sampling));
    put_le32(header + 28, F);
    fwrite(header, 1, sizeof header, f);
    for (i = 0; i < n; i++) {
        put_le32(word, float_bits(pos[i]));
        fwrite(word, 1, 4, f);
    }
    return fclose(f) == 0;
}

int main(int argc, char **argv)
{
    dmc_animation *a = NULL;
    dmc_error err = {0};
    unsigned char *bytes;
    size_t size = 0;
    int ok;
    if (argc != 3) {
        fprintf(stderr, "usage: decode IN.dmc OUT.pc2\n");
        return 2;
    }
    bytes = read_all(argv[1], &size);
    if (!bytes) {
        fprintf(stderr, "decode: cannot read %s\n", argv[1]);
        return 1;
    }
    if (dmc_decode(bytes, size, NULL, &a, &err) != DMC_OK) {
        fprintf(stderr, "decode: %s: %s\n", argv[1], err.message);
        free(bytes);
        return 1;
    }
    free(bytes);
    ok = write_pc2(argv[2], a);
    if (!ok)
        fprintf(stderr, "decode: cannot write %s\n", argv[2]);
    else
        printf("%s: %u vertices x %u frames (dmc %s)\n", argv[2], dmc_animation_vertex_count(a),
               dmc_animation_frame_count(a), dmc_version_string());
    dmc_animation_destroy(a);
    return ok ? 0 : 1;
}
