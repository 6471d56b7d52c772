/*
 * test_vectors.c - the committed test vectors (tests/vectors/) through the
 * native decoder: every valid file decodes to the hashes in manifest.json,
 * whole or pushed in random pieces, incrementally or with dmc_decode; every
 * invalid file fails with its status; every valid file decodes close to
 * the synthetic animation it encodes (rebuilt with vectors.h's
 * vec_source), within the manifest's max_error_bound and to its max_error.
 * The JS suite (tests/js/) checks the same manifest through the WebAssembly
 * decoder, so the two decode to the same bits. $DMC_VECTORS overrides the
 * directory.
 */
#include "testutil.h"

#include "../vectors/vectors.h"

#include <dirent.h>
#include <sys/stat.h>

/* ---- a small JSON reader (the manifest's subset: objects, arrays, strings
 * without \u escapes beyond ASCII, numbers, true, false, null) ---- */

typedef enum { J_NULL, J_BOOL, J_NUM, J_STR, J_ARR, J_OBJ } jtype;

typedef struct jval {
    jtype type;
    double num;
    char *str;           /* J_STR */
    struct jval *items;  /* J_ARR, J_OBJ */
    char **keys;         /* J_OBJ */
    size_t count;
} jval;

typedef struct { const char *p; int bad; } jparser;

static void j_space(jparser *j)
{
    while (*j->p == ' ' || *j->p == '\n' || *j->p == '\r' || *j->p == '\t')
        j->p++;
}

static char *j_string(jparser *j)
{
    size_t cap = 16, n = 0;
    char *s = malloc(cap);
    if (*j->p != '"') {
        j->bad = 1;
        return s;
    }
    j->p++;
    while (*j->p && *j->p != '"') {
        char c = *j->p++;
        if (c == '\\') {
            c = *j->p++;
            if (c == 'n') c = '\n';
            else if (c == 't') c = '\t';
            else if (c == 'u') {
                unsigned v = 0;
                if (sscanf(j->p, "%4x", &v) != 1 || v > 0x7F)
                    j->bad = 1;
                c = (char)v;
                j->p += 4;
            }
        }
        if (n + 2 > cap)
            s = realloc(s, cap *= 2);
        s[n++] = c;
    }
    if (*j->p == '"')
        j->p++;
    else
        j->bad = 1;
    s[n] = 0;
    return s;
}

static void j_value(jparser *j, jval *v);

static void j_push(jval *v, jval *item, char *key)
{
    v->items = realloc(v->items, (v->count + 1) * sizeof *v->items);
    v->items[v->count] = *item;
    if (v->type == J_OBJ) {
        v->keys = realloc(v->keys, (v->count + 1) * sizeof *v->keys);
        v->keys[v->count] = key;
    }
    v->count++;
}

static void j_value(jparser *j, jval *v)
{
    memset(v, 0, sizeof *v);
    j_space(j);
    if (*j->p == '{' || *j->p == '[') {
        char close = *j->p == '{' ? '}' : ']';
        v->type = *j->p == '{' ? J_OBJ : J_ARR;
        j->p++;
        j_space(j);
        while (!j->bad && *j->p != close) {
            jval item;
            char *key = NULL;
            if (v->type == J_OBJ) {
                key = j_string(j);
                j_space(j);
                if (*j->p++ != ':')
                    j->bad = 1;
            }
            j_value(j, &item);
            j_push(v, &item, key);
            j_space(j);
            if (*j->p == ',')
                j->p++, j_space(j);
            else if (*j->p != close)
                j->bad = 1;
        }
        if (*j->p == close)
            j->p++;
    } else if (*j->p == '"') {
        v->type = J_STR;
        v->str = j_string(j);
    } else if (strncmp(j->p, "true", 4) == 0 || strncmp(j->p, "false", 5) == 0) {
        v->type = J_BOOL;
        v->num = *j->p == 't';
        j->p += *j->p == 't' ? 4 : 5;
    } else if (strncmp(j->p, "null", 4) == 0) {
        v->type = J_NULL;
        j->p += 4;
    } else {
        char *end;
        v->type = J_NUM;
        v->num = strtod(j->p, &end);
        if (end == j->p)
            j->bad = 1;
        j->p = end;
    }
}

static void j_free(jval *v)
{
    size_t i;
    if (!v)
        return; /* the group's setup failed before the manifest was read */
    for (i = 0; i < v->count; i++) {
        j_free(&v->items[i]);
        if (v->keys)
            free(v->keys[i]);
    }
    free(v->items);
    free(v->keys);
    free(v->str);
}

static const jval *j_get(const jval *o, const char *key)
{
    size_t i;
    if (o->type == J_OBJ)
        for (i = 0; i < o->count; i++)
            if (strcmp(o->keys[i], key) == 0)
                return &o->items[i];
    fail_msg("manifest: no field '%s'", key);
    return NULL;
}

static const char *j_str(const jval *o, const char *key)
{
    const jval *v = j_get(o, key);
    if (v->type == J_NULL)
        return NULL;
    if (v->type != J_STR)
        fail_msg("manifest: '%s' is not a string", key);
    return v->str;
}

static double j_num(const jval *o, const char *key)
{
    const jval *v = j_get(o, key);
    if (v->type != J_NUM && v->type != J_BOOL)
        fail_msg("manifest: '%s' is not a number", key);
    return v->num;
}

/* ---- fixtures ---- */

static const char *vectors_dir(void)
{
    const char *env = getenv("DMC_VECTORS");
    return env && *env ? env : "tests/vectors";
}

static uint8_t *read_file(const char *name, size_t *size)
{
    char path[4096];
    FILE *f;
    uint8_t *b;
    long n;
    snprintf(path, sizeof path, "%s/%s", vectors_dir(), name);
    f = fopen(path, "rb");
    if (!f)
        fail_msg("cannot open %s", path);
    fseek(f, 0, SEEK_END);
    n = ftell(f);
    fseek(f, 0, SEEK_SET);
    b = malloc(n > 0 ? (size_t)n : 1);
    assert_non_null(b);
    assert_int_equal(fread(b, 1, (size_t)n, f), (size_t)n);
    fclose(f);
    *size = (size_t)n;
    return b;
}

static int load_manifest(void **state)
{
    size_t size;
    char *text;
    jparser j;
    jval *root = calloc(1, sizeof *root);
    text = (char *)read_file("manifest.json", &size);
    text = realloc(text, size + 1);
    text[size] = 0;
    j.p = text;
    j.bad = 0;
    j_value(&j, root);
    free(text);
    if (j.bad || root->type != J_OBJ) {
        print_message("manifest.json does not parse\n");
        return -1;
    }
    *state = root;
    return 0;
}

static int free_manifest(void **state)
{
    j_free(*state);
    free(*state);
    return 0;
}

static uint64_t rng = 0x9E3779B97F4A7C15ull;
static uint32_t next_random(void)
{
    rng ^= rng << 13;
    rng ^= rng >> 7;
    rng ^= rng << 17;
    return (uint32_t)(rng >> 16);
}

/* ---- tests ---- */

static void check_hex(const char *got, const char *want, const char *file, const char *what)
{
    if (strcmp(got, want) != 0)
        fail_msg("%s: %s hash %s, manifest says %s", file, what, got, want);
}

static void test_sha256(void **state)
{
    vec_sha256 s;
    char hex[65];
    (void)state;
    vec_sha256_init(&s);
    vec_sha256_update(&s, "abc", 3);
    vec_sha256_hex(&s, hex);
    assert_string_equal(hex, "ba7816bf8f01cfea414140de5dae2223b00361a396177a9cb410ff61f20015ad");
    vec_sha256_init(&s);
    vec_sha256_update(&s, "abcdbcdecdefdefgefghfghighijhijkijkljklmklmnlmnomnopnopq", 56);
    vec_sha256_hex(&s, hex);
    assert_string_equal(hex, "248d6a61d20638b8e5c026930c3e6039a33ce45964ff2167f6ecedd419db06c1");
    vec_sha256_init(&s);
    vec_sha256_hex(&s, hex);
    assert_string_equal(hex, "e3b0c44298fc1c149afbf4c8996fb92427ae41e4649b934ca495991b7852b855");
}

static void check_valid(const jval *v, const vec_result *r)
{
    const char *file = j_str(v, "file"), *oi = j_str(v, "original_index_sha256");
    const jval *segs = j_get(v, "segments");
    uint32_t i;
    if (r->status != DMC_OK)
        fail_msg("%s: %s (%s)", file, r->message, dmc_status_string(r->status));
    assert_int_equal(r->info.vertex_count, (uint32_t)j_num(v, "vertex_count"));
    assert_int_equal(r->info.triangle_count, (uint32_t)j_num(v, "triangle_count"));
    assert_int_equal(r->info.frame_count, (uint32_t)j_num(v, "frame_count"));
    assert_int_equal(r->info.segment_count, (uint32_t)j_num(v, "segment_count"));
    assert_int_equal(r->info.anchor_count, (uint32_t)j_num(v, "anchor_count"));
    assert_true(r->info.fps == j_num(v, "fps"));
    assert_true(r->info.start_frame == j_num(v, "start_frame"));
    assert_true(r->info.sampling == j_num(v, "sampling"));
    assert_int_equal(r->info.has_original_order, (int)j_num(v, "has_original_order"));
    check_hex(r->positions, j_str(v, "positions_sha256"), file, "positions");
    check_hex(r->positions_original, j_str(v, "positions_original_order_sha256"), file, "positions (input order)");
    check_hex(r->triangles, j_str(v, "triangles_sha256"), file, "triangles");
    check_hex(r->original_index, oi ? oi : "", file, "original index");
    {
        /* older manifests may lack the field: then the file has no vmap */
        size_t k;
        const char *vm = NULL;
        for (k = 0; k < v->count; k++)
            if (!strcmp(v->keys[k], "vertex_map_sha256"))
                vm = j_str(v, "vertex_map_sha256");
        check_hex(r->vertex_map, vm ? vm : "", file, "vertex map");
    }
    assert_int_equal(segs->count, r->info.segment_count);
    assert_int_equal(r->segments_decoded, r->info.segment_count);
    for (i = 0; i < r->info.segment_count; i++) {
        const jval *s = &segs->items[i];
        assert_int_equal(r->segments[i].first_frame, (uint32_t)j_num(s, "first_frame"));
        assert_int_equal(r->segments[i].frame_count, (uint32_t)j_num(s, "frame_count"));
        assert_int_equal(r->segments[i].basis_count, (uint32_t)j_num(s, "basis_count"));
        check_hex(r->segments[i].sha256, j_str(s, "sha256"), file, "segment");
    }
}

static void test_valid_vectors(void **state)
{
    const jval *list = j_get(*state, "valid");
    size_t k;
    int multi = 0, perm = 0, b0 = 0, one_frame = 0;
    assert_int_equal(list->type, J_ARR);
    for (k = 0; k < list->count; k++) {
        const jval *v = &list->items[k];
        const char *file = j_str(v, "file");
        size_t size, trial;
        uint8_t *bytes = read_file(file, &size);
        vec_result r;
        dmc_animation *a = NULL;
        dmc_error err = {0};
        vec_sha256 s;
        char hex[65];
        assert_int_equal(size, (size_t)j_num(v, "size"));
        /* whole, then in random pieces */
        for (trial = 0; trial < 4; trial++) {
            size_t chunk = trial == 0 ? 0 : 1 + next_random() % (trial == 1 ? 3 : 200);
            assert_int_equal(vec_decode(bytes, size, chunk, &r), 0);
            check_valid(v, &r);
            vec_result_free(&r);
        }
        /* one-shot: input vertex order, triangles mapped to it */
        assert_int_equal(dmc_decode(bytes, size, NULL, &a, &err), DMC_OK);
        vec_sha256_init(&s);
        vec_sha256_f32le(&s, dmc_animation_positions_const(a),
                         (size_t)dmc_animation_vertex_count(a) * dmc_animation_frame_count(a) * 3);
        vec_sha256_hex(&s, hex);
        check_hex(hex, j_str(v, "positions_original_order_sha256"), file, "dmc_decode positions");
        assert_true(dmc_animation_timing(a).fps == j_num(v, "fps"));
        multi |= j_num(v, "segment_count") > 1;
        perm |= j_num(v, "has_original_order") != 0;
        one_frame |= j_num(v, "frame_count") == 1;
        b0 |= j_num(&j_get(v, "segments")->items[0], "basis_count") == 0;
        dmc_animation_destroy(a);
        free(bytes);
    }
    /* the kinds of file the vectors are meant to cover */
    assert_true(multi && perm && b0 && one_frame);
}

/* The hashes come from the decoder under test; this ties each file to its
 * source, so a change that moves positions away from it fails even where
 * the hashes were regenerated with it. */
static void test_error_against_source(void **state)
{
    const jval *list = j_get(*state, "valid");
    size_t k;
    for (k = 0; k < list->count; k++) {
        const jval *v = &list->items[k];
        const char *file = j_str(v, "file"), *name = j_str(v, "source");
        double recorded = j_num(v, "max_error"), bound = j_num(v, "max_error_bound"), e;
        char msg[256];
        size_t size;
        uint8_t *bytes = read_file(file, &size);
        dmc_animation *src = name ? vec_source(name) : NULL;
        if (!src)
            fail_msg("%s: vec_source does not know its source '%s'", file, name ? name : "(null)");
        if (vec_max_error(bytes, size, src, &e, msg, sizeof msg) != 0)
            fail_msg("%s against '%s': %s", file, name, msg);
        if (!(e <= bound))
            fail_msg("%s: max error %.9g against its source exceeds its bound %.9g", file, e, bound);
        if (!(fabs(e - recorded) <= 1e-6 * recorded))
            fail_msg("%s: max error %.17g, the manifest says %.17g", file, e, recorded);
        assert_true(recorded <= bound);
        dmc_animation_destroy(src);
        free(bytes);
    }
}

static void test_invalid_vectors(void **state)
{
    const jval *list = j_get(*state, "invalid");
    size_t k;
    assert_int_equal(list->type, J_ARR);
    assert_true(list->count >= 6);
    for (k = 0; k < list->count; k++) {
        const jval *v = &list->items[k];
        const char *file = j_str(v, "file"), *status = j_str(v, "status");
        size_t size, trial;
        uint8_t *bytes = read_file(file, &size);
        dmc_animation *a = NULL;
        dmc_error err = {0};
        dmc_status st;
        assert_int_equal(size, (size_t)j_num(v, "size"));
        for (trial = 0; trial < 3; trial++) {
            vec_result r;
            assert_int_equal(vec_decode(bytes, size, trial == 0 ? 0 : 1 + next_random() % 50, &r), 0);
            if (strcmp(dmc_status_string(r.status), status) != 0)
                fail_msg("%s: %s (%s), expected %s", file, dmc_status_string(r.status), r.message, status);
            if (!strstr(r.message, j_str(v, "message_contains")))
                fail_msg("%s: message '%s' lacks '%s'", file, r.message, j_str(v, "message_contains"));
            assert_int_equal(r.header_seen, (int)j_num(v, "header_before_error"));
            assert_int_equal(r.segments_decoded, (uint32_t)j_num(v, "segments_before_error"));
            vec_result_free(&r);
        }
        st = dmc_decode(bytes, size, NULL, &a, &err);
        assert_string_equal(dmc_status_string(st), status);
        assert_null(a);
        assert_non_null(strstr(err.message, j_str(v, "message_contains")));
        free(bytes);
    }
}

static int listed(const jval *root, const char *file)
{
    static const char *const lists[2] = {"valid", "invalid"};
    int l, found = 0;
    size_t k;
    for (l = 0; l < 2; l++) {
        const jval *list = j_get(root, lists[l]);
        for (k = 0; k < list->count; k++)
            found += strcmp(j_str(&list->items[k], "file"), file) == 0;
    }
    return found;
}

/* Every .dmc in the directory is in the manifest exactly once and in a
 * README table (make_vectors writes them), and every file listed exists. */
static void test_manifest_complete(void **state)
{
    const jval *root = *state;
    static const char *const lists[2] = {"valid", "invalid"};
    DIR *dir = opendir(vectors_dir());
    struct dirent *e;
    size_t files = 0, rows = 0, k, size;
    char *readme = (char *)read_file("README.md", &size), *at;
    int l;
    assert_non_null(dir);
    readme = realloc(readme, size + 1);
    readme[size] = 0;
    assert_string_equal(j_str(root, "hash"), "sha256");
    while ((e = readdir(dir)) != NULL) {
        size_t n = strlen(e->d_name);
        char row[300];
        if (n < 4 || strcmp(e->d_name + n - 4, ".dmc") != 0)
            continue;
        files++;
        if (listed(root, e->d_name) != 1)
            fail_msg("%s is listed %d times in manifest.json", e->d_name, listed(root, e->d_name));
        snprintf(row, sizeof row, "\n| `%s` |", e->d_name);
        if (!strstr(readme, row))
            fail_msg("%s is not in a README.md table (make vectors writes them)", e->d_name);
    }
    closedir(dir);
    for (l = 0; l < 2; l++) {
        const jval *list = j_get(root, lists[l]);
        for (k = 0; k < list->count; k++) {
            char path[4096];
            struct stat st;
            snprintf(path, sizeof path, "%s/%s", vectors_dir(), j_str(&list->items[k], "file"));
            if (stat(path, &st) != 0)
                fail_msg("manifest.json lists %s, which is not there", path);
        }
    }
    for (at = strstr(readme, "\n| `"); at; at = strstr(at + 1, "\n| `"))
        rows++;
    assert_int_equal(rows, files); /* no rows for files that are gone */
    free(readme);
}

int main(void)
{
    const struct CMUnitTest tests[] = {
        cmocka_unit_test(test_sha256),
        cmocka_unit_test(test_valid_vectors),
        cmocka_unit_test(test_error_against_source),
        cmocka_unit_test(test_invalid_vectors),
        cmocka_unit_test(test_manifest_complete),
    };
    return cmocka_run_group_tests_name("vectors", tests, load_manifest, free_manifest);
}
