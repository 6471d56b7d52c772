/*
 * decode_time.c - native decode times for `make wasm-bench`
 * (wasm/bench/run.sh), measured the way wasm/bench/bench.mjs measures the
 * wasm decoder:
 *
 *   decode_time [--runs N] FILE...
 *
 * prints one line per file: "file bytes decode_ms frames_ms sha256", with
 * decode_ms the best of N runs of push + finish + every event (segments
 * decoded and kept), frames_ms the best of N runs of computing every frame
 * (dmc_decoder_frame_positions in decoder order) after that, and the
 * SHA-256 of those positions (tests/vectors/README.md) to show that the
 * wasm decoder computed the same bits.
 */
#include "dmc.h"
#include "../../tests/vectors/vectors.h"

#include <time.h>

static double now_ms(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec * 1e3 + t.tv_nsec / 1e6;
}

static dmc_decoder *decode_all(const uint8_t *b, size_t n, dmc_error *err)
{
    dmc_decoder *d = NULL;
    dmc_event ev;
    if (dmc_decoder_create(NULL, &d, err) != DMC_OK || dmc_decoder_push(d, b, n, err) != DMC_OK)
        goto fail;
    dmc_decoder_finish(d);
    do {
        if (dmc_decoder_next(d, &ev, err) != DMC_OK)
            goto fail;
    } while (ev.type != DMC_EVENT_END);
    return d;
fail:
    dmc_decoder_destroy(d);
    return NULL;
}

int main(int argc, char **argv)
{
    int runs = 5, i, k;
    for (i = 1; i < argc; i++) {
        FILE *f;
        uint8_t *b;
        long n;
        double best_decode = 1e30, best_frames = 1e30;
        char hex[65] = "";
        if (strcmp(argv[i], "--runs") == 0 && i + 1 < argc) {
            runs = atoi(argv[++i]);
            continue;
        }
        f = fopen(argv[i], "rb");
        if (!f) {
            fprintf(stderr, "decode_time: cannot open %s\n", argv[i]);
            return 1;
        }
        fseek(f, 0, SEEK_END);
        n = ftell(f);
        fseek(f, 0, SEEK_SET);
        b = malloc((size_t)n + 1);
        if (!b || fread(b, 1, (size_t)n, f) != (size_t)n)
            return 1;
        fclose(f);
        for (k = 0; k < runs; k++) {
            dmc_error err = {0};
            dmc_stream_info info;
            dmc_decoder *d;
            double t0 = now_ms(), t1, t2;
            float *frame;
            vec_sha256 s;
            uint32_t fr;
            d = decode_all(b, (size_t)n, &err);
            t1 = now_ms();
            if (!d) {
                fprintf(stderr, "decode_time: %s: %s\n", argv[i], err.message);
                return 1;
            }
            if (t1 - t0 < best_decode)
                best_decode = t1 - t0;
            dmc_decoder_info(d, &info);
            frame = malloc((size_t)info.vertex_count * info.frame_count * 3 * sizeof *frame);
            if (!frame)
                return 1;
            t1 = now_ms();
            for (fr = 0; fr < info.frame_count; fr++)
                dmc_decoder_frame_positions(d, fr, 0, frame + (size_t)fr * info.vertex_count * 3, &err);
            t2 = now_ms();
            if (t2 - t1 < best_frames)
                best_frames = t2 - t1;
            vec_sha256_init(&s);
            vec_sha256_f32le(&s, frame, (size_t)info.vertex_count * info.frame_count * 3);
            vec_sha256_hex(&s, hex);
            free(frame);
            dmc_decoder_destroy(d);
        }
        printf("%s %ld %.3f %.3f %s\n", argv[i], n, best_decode, best_frames, hex);
        free(b);
    }
    return 0;
}
