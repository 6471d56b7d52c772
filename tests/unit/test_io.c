/*
 * test_io.c - PC2, MDD and OBJ readers and writers: round trips, every
 * documented kind of bad input, and the shared sequences.
 */
#include "testutil.h"

#include <dirent.h>

#include <sys/stat.h>

static dmc_animation *make_anim(uint32_t V, uint32_t F)
{
    dmc_animation *a = NULL;
    dmc_error err = {0};
    float *p;
    size_t i;
    assert_int_equal(dmc_animation_create(V, F, NULL, &a, &err), DMC_OK);
    p = dmc_animation_positions(a);
    for (i = 0; i < (size_t)V * F * 3; i++)
        p[i] = (float)(sin(0.37 * (double)i) * 10.0 + (double)i * 1e-3);
    return a;
}

static void assert_same_positions(const dmc_animation *a, const dmc_animation *b)
{
    assert_int_equal(dmc_animation_vertex_count(a), dmc_animation_vertex_count(b));
    assert_int_equal(dmc_animation_frame_count(a), dmc_animation_frame_count(b));
    assert_memory_equal(dmc_animation_positions_const(a), dmc_animation_positions_const(b),
                        (size_t)dmc_animation_vertex_count(a) * dmc_animation_frame_count(a) * 3 *
                            sizeof(float));
}

static size_t read_all(const char *path, uint8_t **data)
{
    FILE *f = fopen(path, "rb");
    long n;
    assert_non_null(f);
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    *data = malloc((size_t)n + 1);
    assert_int_equal(fread(*data, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    return (size_t)n;
}

static int exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0;
}

/* entries in dir, . and .. not counted */
static int count_entries(const char *dir)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    int n = 0;
    assert_non_null(d);
    while ((e = readdir(d)) != NULL)
        n += strcmp(e->d_name, ".") && strcmp(e->d_name, "..");
    closedir(d);
    return n;
}

/* ---- PC2 ------------------------------------------------------------------ */

static void test_pc2_round_trip(void **state)
{
    char dir[64], path[128], partial[160];
    dmc_animation *a = make_anim(5, 4), *b = NULL;
    dmc_timing t = {24.0, 3.5, 0.5};
    dmc_error err = {0};
    (void)state;
    make_temp_dir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/x.pc2", dir);
    assert_int_equal(dmc_animation_set_timing(a, t, &err), DMC_OK);
    assert_int_equal(dmc_write_animation(path, DMC_FORMAT_UNKNOWN, a, &err), DMC_OK);
    snprintf(partial, sizeof partial, "%s.dmc-partial", path);
    assert_false(exists(partial));
    { /* and no unique partial file (x.pc2.XXXXXX.partial) is left beside it */
        DIR *d = opendir(dir);
        struct dirent *e;
        int files = 0;
        assert_non_null(d);
        while ((e = readdir(d)) != NULL)
            if (e->d_name[0] != '.')
                files++;
        closedir(d);
        assert_int_equal(files, 1);
    }
    assert_int_equal(dmc_read_animation(path, DMC_FORMAT_UNKNOWN, NULL, &b, &err), DMC_OK);
    assert_same_positions(a, b);
    assert_true(dmc_animation_timing(b).start_frame == 3.5);
    assert_true(dmc_animation_timing(b).sampling == 0.5);
    dmc_animation_destroy(a);
    dmc_animation_destroy(b);
    remove_tree(dir);
}

static void pc2_header(uint8_t *h, int32_t version, int32_t V, float start, float sampling, int32_t F)
{
    uint32_t u;
    memcpy(h, "POINTCACHE2", 12);
    u = (uint32_t)version; memcpy(h + 12, &u, 4); /* the test machine is little endian */
    u = (uint32_t)V; memcpy(h + 16, &u, 4);
    memcpy(h + 20, &start, 4);
    memcpy(h + 24, &sampling, 4);
    u = (uint32_t)F; memcpy(h + 28, &u, 4);
}

static dmc_status read_pc2(const uint8_t *d, size_t n, dmc_error *err)
{
    dmc_animation *a = (dmc_animation *)(uintptr_t)1;
    dmc_status st = dmc_read_pc2_memory(d, n, "t.pc2", NULL, &a, err);
    if (st == DMC_OK)
        dmc_animation_destroy(a);
    else
        assert_null(a);
    return st;
}

static void test_pc2_bad_input(void **state)
{
    uint8_t buf[32 + 2 * 3 * 12];
    float nan = NAN;
    dmc_error err = {0};
    size_t n;
    (void)state;
    memset(buf, 0, sizeof buf);
    pc2_header(buf, 1, 3, 0.0f, 1.0f, 2);
    assert_int_equal(read_pc2(buf, sizeof buf, &err), DMC_OK);
    /* every truncation */
    for (n = 0; n < sizeof buf; n++)
        assert_int_equal(read_pc2(buf, n, &err), DMC_ERROR_TRUNCATED);
    assert_non_null(strstr(err.message, "t.pc2"));
    /* trailing bytes */
    {
        uint8_t longer[sizeof buf + 4];
        memcpy(longer, buf, sizeof buf);
        memset(longer + sizeof buf, 0, 4);
        assert_int_equal(read_pc2(longer, sizeof longer, &err), DMC_ERROR_FORMAT);
    }
    buf[0] = 'X';
    assert_int_equal(read_pc2(buf, sizeof buf, &err), DMC_ERROR_FORMAT);
    assert_non_null(strstr(err.message, "POINTCACHE2"));
    pc2_header(buf, 2, 3, 0.0f, 1.0f, 2);
    assert_int_equal(read_pc2(buf, sizeof buf, &err), DMC_ERROR_UNSUPPORTED);
    pc2_header(buf, 1, 3, 0.0f, 1.0f, 0);
    assert_int_equal(read_pc2(buf, sizeof buf, &err), DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "zero frames"));
    pc2_header(buf, 1, 0, 0.0f, 1.0f, 2);
    assert_int_equal(read_pc2(buf, sizeof buf, &err), DMC_ERROR_BAD_DATA);
    pc2_header(buf, 1, -3, 0.0f, 1.0f, 2);
    assert_int_equal(read_pc2(buf, sizeof buf, &err), DMC_ERROR_FORMAT);
    /* sizes whose product overflows 32 bits: refused before any allocation */
    pc2_header(buf, 1, 0x7fffffff, 0.0f, 1.0f, 0x7fffffff);
    assert_int_equal(read_pc2(buf, sizeof buf, &err), DMC_ERROR_TOO_LARGE);
    pc2_header(buf, 1, 1 << 20, 0.0f, 1.0f, 1 << 20);
    assert_int_equal(read_pc2(buf, sizeof buf, &err), DMC_ERROR_TOO_LARGE);
    pc2_header(buf, 1, 1 << 16, 0.0f, 1.0f, 1 << 10); /* plausible counts, file too short */
    assert_int_equal(read_pc2(buf, sizeof buf, &err), DMC_ERROR_TRUNCATED);
    pc2_header(buf, 1, 3, 0.0f, nan, 2);
    assert_int_equal(read_pc2(buf, sizeof buf, &err), DMC_ERROR_BAD_DATA);
    pc2_header(buf, 1, 3, 0.0f, 1.0f, 2);
    memcpy(buf + 32 + 12 * 4 + 8, &nan, 4); /* frame 1, vertex 1, z */
    assert_int_equal(read_pc2(buf, sizeof buf, &err), DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "frame 1, vertex 1: z coordinate is NaN"));
}

/* ---- MDD ------------------------------------------------------------------ */

static void store_be(uint8_t *p, uint32_t v)
{
    p[0] = (uint8_t)(v >> 24); p[1] = (uint8_t)(v >> 16); p[2] = (uint8_t)(v >> 8); p[3] = (uint8_t)v;
}

static void store_be_float(uint8_t *p, float f)
{
    uint32_t u;
    memcpy(&u, &f, 4);
    store_be(p, u);
}

static void test_mdd_round_trip_and_rest_frame(void **state)
{
    char dir[64], path[128];
    dmc_animation *a = make_anim(4, 3), *b = NULL;
    dmc_timing t = {25.0, 0.0, 1.0};
    dmc_error err = {0};
    uint8_t *data, *blender;
    size_t n, i;
    (void)state;
    make_temp_dir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/x.mdd", dir);
    assert_int_equal(dmc_animation_set_timing(a, t, &err), DMC_OK);
    assert_int_equal(dmc_write_animation(path, DMC_FORMAT_UNKNOWN, a, &err), DMC_OK);
    assert_int_equal(dmc_read_animation(path, DMC_FORMAT_UNKNOWN, NULL, &b, &err), DMC_OK);
    assert_same_positions(a, b);
    assert_true(fabs(dmc_animation_timing(b).fps - 25.0) < 1e-4);
    dmc_animation_destroy(b);

    /* Blender layout: the same header, a rest frame, then the 3 frames */
    n = read_all(path, &data);
    assert_int_equal(n, 8 + 3 * 4 + 3 * 4 * 12);
    blender = malloc(n + 4 * 12);
    memcpy(blender, data, 8 + 12);
    for (i = 0; i < 4 * 3; i++)
        store_be_float(blender + 20 + 4 * i, 1000.0f); /* rest pose, must be skipped */
    memcpy(blender + 20 + 48, data + 20, n - 20);
    assert_int_equal(dmc_read_mdd_memory(blender, n + 48, "b.mdd", NULL, &b, &err), DMC_OK);
    assert_same_positions(a, b);
    dmc_animation_destroy(b);
    /* neither F nor F+1 frames: refused, as is every truncation */
    assert_int_equal(dmc_read_mdd_memory(blender, n + 47, "b.mdd", NULL, &b, &err), DMC_ERROR_FORMAT);
    for (i = 0; i < n; i += 7)
        assert_int_equal(dmc_read_mdd_memory(data, i, "b.mdd", NULL, &b, &err), DMC_ERROR_TRUNCATED);
    store_be(data, 0x7fffffffu);
    store_be(data + 4, 0x7fffffffu);
    assert_int_equal(dmc_read_mdd_memory(data, n, "b.mdd", NULL, &b, &err), DMC_ERROR_TOO_LARGE);
    store_be(data, 0);
    assert_int_equal(dmc_read_mdd_memory(data, n, "b.mdd", NULL, &b, &err), DMC_ERROR_BAD_DATA);
    store_be(data, 0x80000000u);
    assert_int_equal(dmc_read_mdd_memory(data, n, "b.mdd", NULL, &b, &err), DMC_ERROR_FORMAT);
    assert_null(b);
    free(data);
    free(blender);
    dmc_animation_destroy(a);
    remove_tree(dir);
}

/* ---- OBJ ------------------------------------------------------------------ */

static dmc_status parse_obj(const char *text, dmc_animation **a, dmc_error *err)
{
    return dmc_read_obj_memory((const uint8_t *)text, strlen(text), "m.obj", NULL, a, err);
}

static void test_obj_parse(void **state)
{
    const char *text = "# a quad and a triangle\n"
                       "mtllib x.mtl\no thing\n"
                       "v 0 0 0\nv 1 0 0\r\nv 1 1 0\nv 0 1 0 1.0\n"
                       "vt 0 0\nvn 0 0 1\n"
                       "v 2 0.5 -1e-3\n"
                       "s off\n"
                       "f 1/1/1 2/1/1 3/1/1 4/1/1\n"
                       "f -4//1 5//1 -3//1   # relative indices\n";
    const uint32_t want[9] = {0, 1, 2, 0, 2, 3, 1, 4, 2};
    dmc_animation *a = NULL;
    dmc_error err = {0};
    (void)state;
    assert_int_equal(parse_obj(text, &a, &err), DMC_OK);
    assert_int_equal(dmc_animation_vertex_count(a), 5);
    assert_int_equal(dmc_animation_frame_count(a), 1);
    assert_int_equal(dmc_animation_triangle_count(a), 3);
    assert_memory_equal(dmc_animation_triangles(a), want, sizeof want);
    assert_true(dmc_animation_positions_const(a)[14] == -1e-3f);
    dmc_animation_destroy(a);
}

static void test_obj_bad_input(void **state)
{
    dmc_animation *a = NULL;
    dmc_error err = {0};
    (void)state;
    assert_int_equal(parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 4\n", &a, &err), DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "m.obj:4"));
    assert_non_null(strstr(err.message, "index 4 out of range"));
    assert_int_equal(parse_obj("v 0 0 0\nv 1 0 0\nf 1 2 0\n", &a, &err), DMC_ERROR_BAD_DATA);
    assert_int_equal(parse_obj("v 0 0 0\nv 1 0 0\nf 1 -3 2\n", &a, &err), DMC_ERROR_BAD_DATA);
    assert_int_equal(parse_obj("v 0 0 0\nv 1 0 0\nf 1 2\n", &a, &err), DMC_ERROR_FORMAT);
    assert_int_equal(parse_obj("v 0 0\n", &a, &err), DMC_ERROR_FORMAT);
    assert_int_equal(parse_obj("v 0 nan 0\n", &a, &err), DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "NaN"));
    assert_int_equal(parse_obj("v 0 0 1e39\n", &a, &err), DMC_ERROR_BAD_DATA);
    assert_int_equal(parse_obj("v 0 inf 0\n", &a, &err), DMC_ERROR_BAD_DATA);
    assert_int_equal(parse_obj("# nothing\n", &a, &err), DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "no vertices"));
    assert_int_equal(parse_obj("", &a, &err), DMC_ERROR_BAD_DATA);
    assert_int_equal(parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", &a, &err), DMC_ERROR_FORMAT);
    assert_int_equal(parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n", &a, &err),
                     DMC_ERROR_BAD_DATA);
    assert_null(a);
}

static void write_text(const char *path, const char *text)
{
    write_bytes(path, text, strlen(text));
}

static void test_obj_sequence(void **state)
{
    char dir[64], path[160];
    const char *frames[] = {"frame10.obj", "frame2.obj", "frame1.obj"};
    const float want_x[] = {1, 2, 10};
    dmc_animation *a = NULL;
    dmc_error err = {0};
    int i;
    (void)state;
    make_temp_dir(dir, sizeof dir);
    for (i = 0; i < 3; i++) {
        char text[128];
        int frame = i == 0 ? 10 : i == 1 ? 2 : 1;
        snprintf(path, sizeof path, "%s/%s", dir, frames[i]);
        snprintf(text, sizeof text, "v %d 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 3\n", frame);
        write_text(path, text);
    }
    snprintf(path, sizeof path, "%s/notes.txt", dir);
    write_text(path, "not a frame");
    /* a directory: numeric order, not 1, 10, 2 */
    assert_int_equal(dmc_read_animation(dir, DMC_FORMAT_UNKNOWN, NULL, &a, &err), DMC_OK);
    assert_int_equal(dmc_animation_frame_count(a), 3);
    assert_int_equal(dmc_animation_triangle_count(a), 1);
    for (i = 0; i < 3; i++)
        assert_true(dmc_animation_positions_const(a)[9 * i] == want_x[i]);
    /* written back through a pattern (frames from 0) and read through it */
    snprintf(path, sizeof path, "%s/out_%%04d.obj", dir);
    assert_int_equal(dmc_write_animation(path, DMC_FORMAT_UNKNOWN, a, &err), DMC_OK);
    {
        dmc_animation *b = NULL;
        char first[160];
        snprintf(first, sizeof first, "%s/out_0000.obj", dir);
        assert_true(exists(first));
        assert_int_equal(dmc_read_animation(path, DMC_FORMAT_UNKNOWN, NULL, &b, &err), DMC_OK);
        assert_same_positions(a, b);
        assert_memory_equal(dmc_animation_triangles(a), dmc_animation_triangles(b), 3 * sizeof(uint32_t));
        dmc_animation_destroy(b);
    }
    dmc_animation_destroy(a);
    a = NULL;
    /* a pattern starting at 1 */
    snprintf(path, sizeof path, "%s/frame%%d.obj", dir);
    assert_int_equal(dmc_read_animation(path, DMC_FORMAT_UNKNOWN, NULL, &a, &err), DMC_OK);
    assert_int_equal(dmc_animation_frame_count(a), 2); /* frame1, frame2; frame3 is missing */
    dmc_animation_destroy(a);
    a = NULL;
    /* a frame with another vertex count */
    snprintf(path, sizeof path, "%s/frame2.obj", dir);
    write_text(path, "v 0 0 0\nv 0 1 0\n");
    assert_int_equal(dmc_read_animation(dir, DMC_FORMAT_UNKNOWN, NULL, &a, &err), DMC_ERROR_MISMATCH);
    assert_non_null(strstr(err.message, "frame2.obj"));
    assert_null(a);
    /* bad patterns and an empty directory */
    snprintf(path, sizeof path, "%s/f%%s.obj", dir);
    assert_int_equal(dmc_read_animation(path, DMC_FORMAT_OBJ_SEQUENCE, NULL, &a, &err),
                     DMC_ERROR_INVALID_ARGUMENT);
    snprintf(path, sizeof path, "%s/none_%%d.obj", dir);
    assert_int_equal(dmc_read_animation(path, DMC_FORMAT_OBJ_SEQUENCE, NULL, &a, &err),
                     DMC_ERROR_BAD_DATA);
    snprintf(path, sizeof path, "%s/empty", dir);
    assert_int_equal(mkdir(path, 0700), 0);
    assert_int_equal(dmc_read_animation(path, DMC_FORMAT_UNKNOWN, NULL, &a, &err), DMC_ERROR_BAD_DATA);
    assert_non_null(strstr(err.message, "zero frames"));
    remove_tree(dir);
}

static void test_write_failures_leave_nothing(void **state)
{
    dmc_animation *a = make_anim(3, 2);
    dmc_error err = {0};
    (void)state;
    assert_int_equal(dmc_write_animation("/nonexistent-dir/x.pc2", DMC_FORMAT_UNKNOWN, a, &err),
                     DMC_ERROR_IO);
    assert_non_null(strstr(err.message, "/nonexistent-dir/x.pc2"));
    assert_int_equal(dmc_write_animation("/nonexistent-dir/x_%d.obj", DMC_FORMAT_UNKNOWN, a, &err),
                     DMC_ERROR_IO);
    assert_int_equal(dmc_write_animation("/tmp/x.unknown", DMC_FORMAT_UNKNOWN, a, &err),
                     DMC_ERROR_INVALID_ARGUMENT);
    assert_false(exists("/tmp/x.unknown"));
    /* /dev/full accepts the open and fails the writes (the temporary file is
     * created beside it, so only do this where /dev is writable) */
    dmc_animation_destroy(a);
}

/* The writer's lifetime: create, frames, finish publishes, destroy frees;
 * destroy without a successful finish leaves nothing, and nothing may follow
 * finish but destroy. */
static void test_writer_lifetime(void **state)
{
    dmc_animation *a = make_anim(4, 3), *back = NULL;
    const float *p = dmc_animation_positions_const(a);
    dmc_writer *w = NULL;
    dmc_error err = {0};
    char dir[256], path[300], unfinished[300], short_path[300];
    uint32_t f;
    (void)state;
    make_temp_dir(dir, sizeof dir);
    snprintf(path, sizeof path, "%s/a.pc2", dir);
    snprintf(unfinished, sizeof unfinished, "%s/b.pc2", dir);
    snprintf(short_path, sizeof short_path, "%s/c.pc2", dir);
    assert_int_equal(dmc_writer_create(path, DMC_FORMAT_UNKNOWN, 4, 3, dmc_animation_timing(a), NULL, 0, &w,
                                       &err),
                     DMC_OK);
    for (f = 0; f < 3; f++)
        assert_int_equal(dmc_writer_frame(w, p + (size_t)f * 12, &err), DMC_OK);
    assert_false(exists(path)); /* not before finish */
    assert_int_equal(dmc_writer_finish(w, &err), DMC_OK);
    assert_true(exists(path));
    assert_int_equal(dmc_writer_finish(w, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "called twice"));
    assert_int_equal(dmc_writer_frame(w, p, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "finished"));
    dmc_writer_destroy(w); /* keeps the published file */
    assert_int_equal(dmc_read_animation(path, DMC_FORMAT_UNKNOWN, NULL, &back, &err), DMC_OK);
    assert_same_positions(a, back);
    dmc_animation_destroy(back);
    /* destroyed unfinished: nothing under the name, no partial file beside it */
    assert_int_equal(dmc_writer_create(unfinished, DMC_FORMAT_UNKNOWN, 4, 3, dmc_animation_timing(a), NULL, 0,
                                       &w, &err),
                     DMC_OK);
    assert_int_equal(dmc_writer_frame(w, p, &err), DMC_OK);
    dmc_writer_destroy(w);
    assert_false(exists(unfinished));
    /* finished short of its frames: refused, nothing published */
    assert_int_equal(dmc_writer_create(short_path, DMC_FORMAT_UNKNOWN, 4, 3, dmc_animation_timing(a), NULL, 0,
                                       &w, &err),
                     DMC_OK);
    assert_int_equal(dmc_writer_frame(w, p, &err), DMC_OK);
    assert_int_equal(dmc_writer_finish(w, &err), DMC_ERROR_INVALID_ARGUMENT);
    assert_non_null(strstr(err.message, "only 1 of 3 frames"));
    dmc_writer_destroy(w);
    assert_false(exists(short_path));
    assert_int_equal(count_entries(dir), 1); /* a.pc2 alone */
    dmc_writer_destroy(NULL);
    remove_tree(dir);
    dmc_animation_destroy(a);
}

static void test_connectivity_and_missing_files(void **state)
{
    dmc_animation *a = make_anim(4, 2), *mesh = NULL, *none = NULL;
    dmc_error err = {0};
    (void)state;
    assert_int_equal(parse_obj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n", &mesh, &err), DMC_OK);
    assert_int_equal(dmc_animation_take_connectivity(a, mesh, &err), DMC_ERROR_MISMATCH);
    assert_non_null(strstr(err.message, "3 vertices"));
    assert_int_equal(dmc_animation_triangle_count(a), 0);
    assert_int_equal(dmc_read_animation("/nonexistent.pc2", DMC_FORMAT_UNKNOWN, NULL, &none, &err),
                     DMC_ERROR_IO);
    assert_non_null(strstr(err.message, "/nonexistent.pc2"));
    assert_int_equal(dmc_read_animation("/etc/hostname.xyz", DMC_FORMAT_UNKNOWN, NULL, &none, &err),
                     DMC_ERROR_UNSUPPORTED);
    assert_int_equal(dmc_guess_format("A.PC2"), DMC_FORMAT_PC2);
    assert_int_equal(dmc_guess_format("a.mdd"), DMC_FORMAT_MDD);
    assert_int_equal(dmc_guess_format("a_%03d.obj"), DMC_FORMAT_OBJ_SEQUENCE);
    assert_int_equal(dmc_guess_format("/tmp"), DMC_FORMAT_OBJ_SEQUENCE);
    dmc_animation_destroy(a);
    dmc_animation_destroy(mesh);
}

/* ---- allocation failures ------------------------------------------------------ */

typedef struct counting {
    int allocs, frees, fail_at;
} counting;

static void *count_alloc(void *op, size_t n)
{
    counting *c = op;
    if (c->allocs + 1 == c->fail_at)
        return NULL;
    c->allocs++;
    return malloc(n);
}

static void count_free(void *op, void *p)
{
    counting *c = op;
    if (p)
        c->frees++;
    free(p);
}

static void test_out_of_memory(void **state)
{
    const char *text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3 4\n";
    int k, saw_oom = 0, saw_ok = 0;
    (void)state;
    for (k = 1; k < 20; k++) {
        counting c = {0, 0, k};
        dmc_allocator al = {count_alloc, count_free, &c};
        dmc_animation *a = NULL;
        dmc_error err = {0};
        dmc_status st = dmc_read_obj_memory((const uint8_t *)text, strlen(text), "m", &al, &a, &err);
        if (st == DMC_OK) {
            saw_ok = 1;
            dmc_animation_destroy(a);
        } else {
            assert_int_equal(st, DMC_ERROR_OUT_OF_MEMORY);
            assert_null(a);
            saw_oom = 1;
        }
        assert_int_equal(c.allocs, c.frees); /* nothing leaked on any path */
    }
    assert_true(saw_oom && saw_ok);
}

/* ---- the shared sequences ----------------------------------------------------- */

static void test_shared_sequences(void **state)
{
    struct { const char *name; uint32_t V, T, F; } seqs[] = {
        {"chickenCrossing", 3030, 5664, 400},
        {"pcow", 2904, 5804, 204},
        {"pdance", 7061, 14118, 201},
        {"horse-gallop", 8431, 16843, 48},
    };
    size_t k;
    (void)state;
    for (k = 0; k < sizeof seqs / sizeof *seqs; k++) {
        char pc2[4096], obj[4096], rel[128], dir[64], out[128];
        dmc_animation *a = NULL, *mesh = NULL, *back = NULL;
        dmc_error err = {0};
        uint8_t *orig_bytes, *new_bytes;
        size_t n1, n2;
        snprintf(rel, sizeof rel, "seq/%s.pc2", seqs[k].name);
        shared_path(pc2, sizeof pc2, rel);
        snprintf(rel, sizeof rel, "seq/%s.obj", seqs[k].name);
        shared_path(obj, sizeof obj, rel);
        assert_int_equal(dmc_read_animation(pc2, DMC_FORMAT_UNKNOWN, NULL, &a, &err), DMC_OK);
        assert_int_equal(dmc_read_animation(obj, DMC_FORMAT_UNKNOWN, NULL, &mesh, &err), DMC_OK);
        assert_int_equal(dmc_animation_take_connectivity(a, mesh, &err), DMC_OK);
        assert_int_equal(dmc_animation_vertex_count(a), seqs[k].V);
        assert_int_equal(dmc_animation_triangle_count(a), seqs[k].T);
        assert_int_equal(dmc_animation_frame_count(a), seqs[k].F);
        /* the OBJ is the cache's first frame, printed with 6 decimals */
        {
            const float *p = dmc_animation_positions_const(mesh), *q = dmc_animation_positions_const(a);
            size_t i;
            for (i = 0; i < (size_t)seqs[k].V * 3; i++)
                assert_true(fabs((double)p[i] - q[i]) <= 5.01e-7 + 2e-7 * fabs((double)q[i]));
        }
        /* rewriting the PC2 gives the same bytes; MDD round-trips the values */
        make_temp_dir(dir, sizeof dir);
        snprintf(out, sizeof out, "%s/x.pc2", dir);
        assert_int_equal(dmc_write_animation(out, DMC_FORMAT_UNKNOWN, a, &err), DMC_OK);
        n1 = read_all(pc2, &orig_bytes);
        n2 = read_all(out, &new_bytes);
        assert_int_equal(n1, n2);
        assert_memory_equal(orig_bytes, new_bytes, n1);
        snprintf(out, sizeof out, "%s/x.mdd", dir);
        assert_int_equal(dmc_write_animation(out, DMC_FORMAT_UNKNOWN, a, &err), DMC_OK);
        assert_int_equal(dmc_read_animation(out, DMC_FORMAT_UNKNOWN, NULL, &back, &err), DMC_OK);
        assert_same_positions(a, back);
        free(orig_bytes);
        free(new_bytes);
        remove_tree(dir);
        dmc_animation_destroy(a);
        dmc_animation_destroy(mesh);
        dmc_animation_destroy(back);
    }
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_pc2_round_trip),
        cmocka_unit_test(test_pc2_bad_input),
        cmocka_unit_test(test_mdd_round_trip_and_rest_frame),
        cmocka_unit_test(test_obj_parse),
        cmocka_unit_test(test_obj_bad_input),
        cmocka_unit_test(test_obj_sequence),
        cmocka_unit_test(test_write_failures_leave_nothing),
        cmocka_unit_test(test_writer_lifetime),
        cmocka_unit_test(test_connectivity_and_missing_files),
        cmocka_unit_test(test_out_of_memory),
        cmocka_unit_test(test_shared_sequences),
    };
    return cmocka_run_group_tests_name("io", tests, NULL, NULL);
}
