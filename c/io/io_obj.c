/*
 * io_obj.c - Wavefront OBJ meshes and OBJ sequences (one file per frame).
 *
 * Only what an animation needs is read: `v` positions and `f` faces (split
 * as fans from their first corner). Texture coordinates, normals, groups and
 * materials are skipped. Indices may be 1-based or negative (relative).
 * Lines end at LF, CRLF or a lone CR (old Mac files).
 */
#include "io.h"
#include "dmc_io.h"

#include <ctype.h>
#include <dirent.h>
#include <errno.h>
#include <math.h>
#include <stdlib.h>
#include <string.h>
#include <sys/stat.h>

typedef struct obj_cursor {
    const char *p;    /* current position (the buffer is NUL-terminated) */
    const char *end;
    size_t line;      /* 1-based line number, for messages */
} obj_cursor;

/* Spaces and tabs only: a CR ends a line (and would run into the next). */
static const char *skip_blanks(const char *p)
{
    while (*p == ' ' || *p == '\t')
        p++;
    return p;
}

/* The line's terminator (LF, or the CR of CRLF or of a lone CR), or the
 * end: the text is NUL-terminated there. */
static const char *line_end(const char *p)
{
    return p + strcspn(p, "\r\n");
}

/* The start of the line after the one ending at eol (CRLF is one end). */
static const char *next_line(const char *eol, const char *end)
{
    return eol + (eol < end && eol[0] == '\r' && eol[1] == '\n' ? 2 : 1);
}

/* Is the line at p the keyword `kw` followed by a blank? */
static int is_keyword(const char *p, const char *kw)
{
    size_t n = strlen(kw);
    return strncmp(p, kw, n) == 0 && (p[n] == ' ' || p[n] == '\t');
}

/* Parses one face corner "i", "i/t", "i//n" or "i/t/n"; returns its 0-based
 * vertex index in *index. */
static dmc_status parse_corner(const char **pp, const char *eol, size_t vertices_so_far,
                               const char *name, size_t line, uint32_t *index, dmc_error *err)
{
    const char *p = *pp;
    char *q;
    long long raw, i;

    errno = 0;
    raw = strtoll(p, &q, 10);
    if (q == p || q > eol)
        return dmc_fail(err, DMC_ERROR_FORMAT, "%s:%zu: face corner is not a number", name, line);
    if (errno == ERANGE)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s:%zu: face index out of range", name, line);
    while (*q == '/' || isdigit((unsigned char)*q) || *q == '-')
        q++; /* texture and normal indices are not used */
    if (q > eol)
        q = (char *)eol; /* strtoll's end pointer type; nothing is written through it */
    if (raw == 0) /* a 0-based file: say so rather than an index out of range */
        return dmc_fail(err, DMC_ERROR_BAD_DATA,
                        "%s:%zu: face index 0 is not valid: OBJ indices start at 1 (or -1 for the last vertex)",
                        name, line);
    i = raw < 0 ? raw + (long long)vertices_so_far + 1 : raw; /* -1 is the last vertex read */
    if (i <= 0 || (unsigned long long)i > vertices_so_far)
        return dmc_fail(err, DMC_ERROR_BAD_DATA,
                        "%s:%zu: face index %lld out of range (%zu vertices defined so far)", name,
                        line, raw, vertices_so_far);
    *index = (uint32_t)(i - 1);
    *pp = q;
    return DMC_OK;
}

/* Counts vertices and fan triangles, so that the parse allocates once. */
static dmc_status count_elements(const char *text, const char *end, const char *name,
                                 uint64_t *vertices, uint64_t *triangles, dmc_error *err)
{
    const char *p = text;
    *vertices = 0;
    *triangles = 0;
    while (p < end) {
        const char *eol = line_end(p);
        p = skip_blanks(p);
        if (is_keyword(p, "v")) {
            (*vertices)++;
        } else if (is_keyword(p, "f")) {
            uint64_t corners = 0;
            p += 1;
            for (;;) {
                p = skip_blanks(p);
                if (p >= eol || *p == '\n' || *p == '#')
                    break;
                corners++;
                while (p < eol && *p != ' ' && *p != '\t' && *p != '\r')
                    p++;
            }
            if (corners >= 3)
                *triangles += corners - 2;
        }
        p = next_line(eol, end);
    }
    if (*vertices > DMC_MAX_VERTICES)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "%s: %llu vertices exceed the limit of %u", name,
                        (unsigned long long)*vertices, DMC_MAX_VERTICES);
    if (*triangles > DMC_MAX_TRIANGLES)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "%s: %llu triangles exceed the limit of %u", name,
                        (unsigned long long)*triangles, DMC_MAX_TRIANGLES);
    return DMC_OK;
}

/* Parses the number at p if one stands there, ending at a blank, a comment
 * or the end of the line; returns 0 (and *next = p) if none does. */
static int vertex_number(const char *p, const char *eol, double *x, const char **next)
{
    char *q;
    *x = strtod(p, &q);
    *next = p;
    if (q == p || q > eol || (q < eol && *q != ' ' && *q != '\t' && *q != '#'))
        return 0;
    *next = q;
    return 1;
}

/* The length of the word at p (to quote it in a message, at most 40). */
static int word_length(const char *p, const char *eol)
{
    const char *q = p;
    while (q < eol && q - p < 40 && *q != ' ' && *q != '\t')
        q++;
    return (int)(q - p);
}

/* `v x y z`, and the two extensions in use: `v x y z w` (the spec's
 * weight) and `v x y z r g b` (vertex colours, as Blender and MeshLab write
 * them). Anything else on the line is refused, not dropped. */
static dmc_status parse_vertex(const char *p, const char *eol, const char *name, size_t line,
                               float *xyz, dmc_error *err)
{
    static const char *const forms = "(a vertex is x y z, x y z w or x y z r g b)";
    int a, extra = 0;
    double x;
    for (a = 0; a < 3; a++) {
        p = skip_blanks(p);
        if (p >= eol || *p == '#')
            return dmc_fail(err, DMC_ERROR_FORMAT, "%s:%zu: vertex needs three numbers", name, line);
        if (!vertex_number(p, eol, &x, &p))
            return dmc_fail(err, DMC_ERROR_FORMAT, "%s:%zu: vertex %c coordinate \"%.*s\" is not a number",
                            name, line, "xyz"[a], word_length(p, eol), p);
        if (!isfinite(x) || !isfinite((float)x))
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s:%zu: vertex %c coordinate is %s", name,
                            line, "xyz"[a], isnan(x) ? "NaN" : "infinite or beyond float range");
        xyz[a] = (float)x;
    }
    for (;;) {
        p = skip_blanks(p);
        if (p >= eol || *p == '#')
            break;
        if (!vertex_number(p, eol, &x, &p))
            return dmc_fail(err, DMC_ERROR_FORMAT, "%s:%zu: vertex has \"%.*s\" after its coordinates %s",
                            name, line, word_length(p, eol), p, forms);
        extra++;
    }
    if (extra != 0 && extra != 1 && extra != 3)
        return dmc_fail(err, DMC_ERROR_FORMAT, "%s:%zu: vertex has %d numbers %s", name, line, 3 + extra, forms);
    return DMC_OK;
}

static dmc_status parse_face(const char *p, const char *eol, size_t vertices_so_far,
                             const char *name, size_t line, uint32_t *tris, size_t *tri_count,
                             dmc_error *err)
{
    uint32_t first = 0, prev = 0, idx = 0;
    size_t corners = 0;
    dmc_status st;

    for (;;) {
        p = skip_blanks(p);
        if (p >= eol || *p == '\n' || *p == '#')
            break;
        st = parse_corner(&p, eol, vertices_so_far, name, line, &idx, err);
        if (st != DMC_OK)
            return st;
        if (p < eol && *p != ' ' && *p != '\t' && *p != '\r')
            return dmc_fail(err, DMC_ERROR_FORMAT, "%s:%zu: malformed face corner", name, line);
        if (corners == 0) {
            first = idx;
        } else if (corners >= 2) {
            uint32_t *t = tris + 3 * (*tri_count)++;
            t[0] = first;
            t[1] = prev;
            t[2] = idx;
        }
        prev = idx;
        corners++;
    }
    if (corners < 3)
        return dmc_fail(err, DMC_ERROR_FORMAT, "%s:%zu: face with %zu corners (at least 3 needed)",
                        name, line, corners);
    return DMC_OK;
}

dmc_status dmc_read_obj_memory(const uint8_t *data, size_t size, const char *name,
                               const dmc_allocator *allocator, dmc_animation **out,
                               dmc_error *err)
{
    dmc_alloc alloc;
    char *text;
    const char *p, *end;
    uint64_t vertex_total, triangle_total;
    uint32_t *tris = NULL;
    size_t vertices = 0, tri_count = 0, line = 0;
    dmc_animation *anim = NULL;
    dmc_status st;

    if (!name)
        name = "OBJ input";
    if (!out || (!data && size))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_read_obj_memory: NULL argument");
    *out = NULL;
    dmc_alloc_init(&alloc, allocator);
    /* A NUL-terminated copy lets strtod run without reading past the end. */
    text = dmc_alloc_array(&alloc, size + 1, 1);
    if (!text)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "%s: out of memory", name);
    if (size)
        memcpy(text, data, size);
    text[size] = 0;
    if (memchr(text, 0, size))
        size = strlen(text); /* text stops at an embedded NUL */
    end = text + size;

    st = count_elements(text, end, name, &vertex_total, &triangle_total, err);
    if (st != DMC_OK)
        goto done;
    if (vertex_total == 0) {
        st = dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: no vertices (no `v` lines)", name);
        goto done;
    }
    st = dmc_animation_create((uint32_t)vertex_total, 1, allocator, &anim, err);
    if (st != DMC_OK)
        goto done;
    if (triangle_total) {
        tris = dmc_alloc_array(&alloc, (size_t)triangle_total * 3, sizeof *tris);
        if (!tris) {
            st = dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "%s: out of memory for triangles", name);
            goto done;
        }
    }
    for (p = text; p < end;) {
        const char *eol = line_end(p);
        line++;
        p = skip_blanks(p);
        if (is_keyword(p, "v")) {
            st = parse_vertex(p + 1, eol, name, line, anim->positions + 3 * vertices, err);
            vertices++;
        } else if (is_keyword(p, "f")) {
            st = parse_face(p + 1, eol, vertices, name, line, tris, &tri_count, err);
        }
        if (st != DMC_OK)
            goto done;
        p = next_line(eol, end);
    }
    st = dmc_animation_set_triangles(anim, tris, (uint32_t)tri_count, err);

done:
    dmc_free(&alloc, tris);
    dmc_free(&alloc, text);
    if (st != DMC_OK) {
        dmc_animation_destroy(anim);
        return st;
    }
    *out = anim;
    return DMC_OK;
}

/* ---- writing ------------------------------------------------------------ */

void dmc_obj_write_frame(dmc_out *out, uint32_t vertex_count, const float *pos, const uint32_t *tris,
                         uint32_t triangle_count)
{
    char line[160];
    uint32_t v, t;
    for (v = 0; v < vertex_count; v++) {
        /* %.9g round-trips every float exactly. */
        int n = snprintf(line, sizeof line, "v %.9g %.9g %.9g\n", pos[3 * v], pos[3 * v + 1],
                         pos[3 * v + 2]);
        dmc_out_write(out, line, (size_t)n);
    }
    for (t = 0; t < triangle_count; t++) {
        const uint32_t *tri = tris + 3 * (size_t)t;
        int n = snprintf(line, sizeof line, "f %u %u %u\n", tri[0] + 1, tri[1] + 1, tri[2] + 1);
        dmc_out_write(out, line, (size_t)n);
    }
}

static char *format_frame_path(const char *pattern, long frame)
{
    int n = snprintf(NULL, 0, pattern, frame);
    char *s;
    if (n < 0)
        return NULL;
    s = malloc((size_t)n + 1);
    if (s)
        snprintf(s, (size_t)n + 1, pattern, frame);
    return s;
}
/* The pattern's conversion takes an int; this copy makes it take a long. */
static char *widen_pattern(const char *pattern)
{
    size_t n = strlen(pattern);
    char *w = malloc(n + 2);
    const char *p;
    char *q = w;
    if (!w)
        return NULL;
    for (p = pattern; *p; p++) {
        *q++ = *p;
        if (*p != '%')
            continue;
        if (p[1] == '%') {
            *q++ = *++p;
            continue;
        }
        while (p[1] == '0' || p[1] == '-' || isdigit((unsigned char)p[1]))
            *q++ = *++p;
        *q++ = 'l';
    }
    *q = 0;
    return w;
}

char *dmc_format_frame_path(const char *pattern, long frame)
{
    char *wide = widen_pattern(pattern), *path;
    if (!wide)
        return NULL;
    path = format_frame_path(wide, frame);
    free(wide);
    return path;
}

/* ---- sequences ------------------------------------------------------------ */

/* Natural order: digit runs compare as numbers, so 2.obj < 10.obj. */
static int natural_compare(const char *a, const char *b)
{
    while (*a && *b) {
        if (isdigit((unsigned char)*a) && isdigit((unsigned char)*b)) {
            const char *ea, *eb;
            size_t la, lb;
            while (*a == '0' && isdigit((unsigned char)a[1]))
                a++;
            while (*b == '0' && isdigit((unsigned char)b[1]))
                b++;
            for (ea = a; isdigit((unsigned char)*ea); ea++) {}
            for (eb = b; isdigit((unsigned char)*eb); eb++) {}
            la = (size_t)(ea - a);
            lb = (size_t)(eb - b);
            if (la != lb)
                return la < lb ? -1 : 1;
            {
                int c = strncmp(a, b, la);
                if (c)
                    return c;
            }
            a = ea;
            b = eb;
        } else {
            if (*a != *b)
                return (unsigned char)*a < (unsigned char)*b ? -1 : 1;
            a++;
            b++;
        }
    }
    return *a ? 1 : *b ? -1 : 0;
}

static int compare_names(const void *x, const void *y)
{
    int c = natural_compare(*(char *const *)x, *(char *const *)y);
    return c ? c : strcmp(*(char *const *)x, *(char *const *)y);
}

typedef struct name_list {
    char **names;
    size_t count, capacity;
} name_list;

static void free_names(name_list *list)
{
    size_t i;
    for (i = 0; i < list->count; i++)
        free(list->names[i]);
    free(list->names);
    memset(list, 0, sizeof *list);
}

static int push_name(name_list *list, char *name)
{
    if (!name)
        return 0;
    if (list->count == list->capacity) {
        size_t cap = list->capacity ? 2 * list->capacity : 64;
        char **grown = realloc(list->names, cap * sizeof *grown);
        if (!grown) {
            free(name);
            return 0;
        }
        list->names = grown;
        list->capacity = cap;
    }
    list->names[list->count++] = name;
    return 1;
}

static char *join_path(const char *dir, const char *name)
{
    size_t a = strlen(dir), b = strlen(name);
    char *s = malloc(a + b + 2);
    if (s) {
        memcpy(s, dir, a);
        s[a] = '/';
        memcpy(s + a + 1, name, b + 1);
    }
    return s;
}

static int file_exists(const char *path)
{
    struct stat st;
    return stat(path, &st) == 0 && S_ISREG(st.st_mode);
}

static dmc_status list_directory(const char *dir, name_list *list, dmc_error *err)
{
    DIR *d = opendir(dir);
    struct dirent *e;
    size_t i;
    if (!d)
        return dmc_fail(err, DMC_ERROR_IO, "%s: cannot open directory: %s", dir, strerror(errno));
    while ((e = readdir(d)) != NULL) {
        size_t n = strlen(e->d_name);
        if (n > 4 && tolower((unsigned char)e->d_name[n - 1]) == 'j' &&
            tolower((unsigned char)e->d_name[n - 2]) == 'b' &&
            tolower((unsigned char)e->d_name[n - 3]) == 'o' && e->d_name[n - 4] == '.') {
            if (!push_name(list, dmc_strdup(e->d_name))) {
                closedir(d);
                return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory");
            }
        }
    }
    closedir(d);
    if (list->count > 1)
        qsort(list->names, list->count, sizeof *list->names, compare_names);
    for (i = 0; i < list->count; i++) {
        char *full = join_path(dir, list->names[i]);
        if (!full)
            return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory");
        free(list->names[i]);
        list->names[i] = full;
    }
    if (list->count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: no .obj files in the directory (zero frames)", dir);
    return DMC_OK;
}

static dmc_status list_pattern(const char *pattern, name_list *list, dmc_error *err)
{
    char *wide;
    long first, f;
    if (!dmc_pattern_is_valid(pattern))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                        "%s: an OBJ sequence pattern needs exactly one %%d conversion", pattern);
    wide = widen_pattern(pattern);
    if (!wide)
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory");
    for (first = 0; first <= 1; first++) {
        char *p = format_frame_path(wide, first);
        int exists = p && file_exists(p);
        free(p);
        if (exists)
            break;
    }
    for (f = first; f < (long)DMC_MAX_FRAMES + first; f++) {
        char *p = format_frame_path(wide, f);
        if (p && !file_exists(p)) {
            free(p);
            break;
        }
        if (!push_name(list, p)) {
            free(wide);
            return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory");
        }
    }
    free(wide);
    if (list->count == 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "%s: no file matches for frame 0 or 1 (zero frames)",
                        pattern);
    return DMC_OK;
}

static dmc_status read_obj_file(const char *path, const dmc_alloc *alloc, dmc_animation **out,
                                dmc_error *err)
{
    uint8_t *data;
    size_t size;
    dmc_status st = dmc_read_file(path, alloc, &data, &size, err);
    if (st != DMC_OK)
        return st;
    st = dmc_read_obj_memory(data, size, path, &alloc->a, out, err);
    dmc_free(alloc, data);
    return st;
}

dmc_status dmc_read_obj_sequence(const char *path, const dmc_alloc *alloc, dmc_animation **out,
                                 dmc_error *err)
{
    name_list list = {0};
    dmc_animation *first = NULL, *frame = NULL, *anim = NULL;
    struct stat sb;
    size_t f, frame_floats;
    dmc_status st;

    *out = NULL;
    if (stat(path, &sb) == 0 && S_ISDIR(sb.st_mode))
        st = list_directory(path, &list, err);
    else
        st = list_pattern(path, &list, err);
    if (st != DMC_OK)
        goto done;
    if (list.count > DMC_MAX_FRAMES) {
        st = dmc_fail(err, DMC_ERROR_TOO_LARGE, "%s: %zu frames exceed the limit", path, list.count);
        goto done;
    }
    st = read_obj_file(list.names[0], alloc, &first, err);
    if (st != DMC_OK)
        goto done;
    st = dmc_animation_create(first->vertex_count, (uint32_t)list.count, &alloc->a, &anim, err);
    if (st != DMC_OK)
        goto done;
    st = dmc_animation_set_triangles(anim, first->triangles, first->triangle_count, err);
    if (st != DMC_OK)
        goto done;
    frame_floats = (size_t)first->vertex_count * 3;
    memcpy(anim->positions, first->positions, frame_floats * sizeof(float));
    for (f = 1; f < list.count; f++) {
        st = read_obj_file(list.names[f], alloc, &frame, err);
        if (st != DMC_OK)
            goto done;
        if (frame->vertex_count != first->vertex_count) {
            st = dmc_fail(err, DMC_ERROR_MISMATCH, "%s: %u vertices, but the first frame %s has %u",
                          list.names[f], frame->vertex_count, list.names[0], first->vertex_count);
            goto done;
        }
        memcpy(anim->positions + f * frame_floats, frame->positions, frame_floats * sizeof(float));
        dmc_animation_destroy(frame);
        frame = NULL;
    }
done:
    dmc_animation_destroy(frame);
    dmc_animation_destroy(first);
    free_names(&list);
    if (st != DMC_OK) {
        dmc_animation_destroy(anim);
        return st;
    }
    *out = anim;
    return DMC_OK;
}
