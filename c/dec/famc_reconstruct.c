/*
 * famc_reconstruct.c - FAMC mode's reconstruction from integer symbols
 * (famc.h): the deterministic cosine, the DCT table and its inverse, the
 * dequantisers, the skinning prediction. The operation order of every
 * function is normative (famc.h); only + - * / and sqrt.
 */
#include "famc.h"

#include <float.h>
#include <math.h>

/* pi / 2 rounded to double; the reduced angle is r / n times it. */
#define FAMC_HALF_PI 1.5707963267948966

/* sin x for x in [0, pi/4]: x + x z (S1 + z (S2 + ... + z S8)), z = x^2,
 * Taylor coefficients (-1)^k / (2k + 1)!; the first omitted term is below
 * x^19 / 19! < 1.3e-18 there. */
static double sin_poly(double x)
{
    double z = x * x, p;
    p = 1.0 / 355687428096000.0;           /* 1/17! */
    p = p * z - 1.0 / 1307674368000.0;     /* 1/15! */
    p = p * z + 1.0 / 6227020800.0;        /* 1/13! */
    p = p * z - 1.0 / 39916800.0;          /* 1/11! */
    p = p * z + 1.0 / 362880.0;            /* 1/9! */
    p = p * z - 1.0 / 5040.0;              /* 1/7! */
    p = p * z + 1.0 / 120.0;               /* 1/5! */
    p = p * z - 1.0 / 6.0;                 /* 1/3! */
    return x + x * z * p;
}

/* cos x for x in [0, pi/4]: 1 - z/2 + z^2 (C2 + z (C3 + ... + z C8)),
 * coefficients (-1)^k / (2k)!; the first omitted term is below x^18 / 18!
 * < 2e-18 there. */
static double cos_poly(double x)
{
    double z = x * x, p;
    p = 1.0 / 20922789888000.0;            /* 1/16! */
    p = p * z - 1.0 / 87178291200.0;       /* 1/14! */
    p = p * z + 1.0 / 479001600.0;         /* 1/12! */
    p = p * z - 1.0 / 3628800.0;           /* 1/10! */
    p = p * z + 1.0 / 40320.0;             /* 1/8! */
    p = p * z - 1.0 / 720.0;               /* 1/6! */
    p = p * z + 1.0 / 24.0;                /* 1/4! */
    return (1.0 - 0.5 * z) + z * z * p;
}

double dmc_famc_cos(uint64_t m, uint64_t n)
{
    uint64_t r;
    double sign = 1.0;
    if (n == 0)
        return 1.0;
    r = m % (4 * n);                /* the full circle is 4n */
    if (r > 2 * n)
        r = 4 * n - r;              /* cos(2 pi - x) = cos x */
    if (r > n) {
        r = 2 * n - r;              /* cos(pi - x) = -cos x */
        sign = -1.0;
    }
    /* now x = pi r / (2n) in [0, pi/2] */
    if (2 * r <= n)
        return sign * cos_poly((double)r / (double)n * FAMC_HALF_PI);
    return sign * sin_poly((double)(n - r) / (double)n * FAMC_HALF_PI); /* cos x = sin(pi/2 - x) */
}

dmc_status dmc_famc_dct_init(dmc_famc_dct *dct, const dmc_alloc *alloc, uint32_t n, dmc_error *err)
{
    uint32_t k, t;
    double s0, s1;
    dct->n = n;
    dct->basis = NULL;
    dct->work = NULL;
    dct->rows = NULL;
    if (n == 0)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "famc: DCT length 0");
    if (n > DMC_FAMC_MAX_FRAMES)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "famc: %u frames in one DCT (at most %u)", n,
                        DMC_FAMC_MAX_FRAMES);
    dct->basis = dmc_alloc_array(alloc, (size_t)n * n, sizeof *dct->basis);
    dct->work = dmc_alloc_array(alloc, 2 * (size_t)n, sizeof *dct->work);
    dct->rows = dmc_alloc_array(alloc, n, sizeof *dct->rows);
    if (!dct->basis || !dct->work || !dct->rows) {
        dmc_famc_dct_free(dct, alloc);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "famc: out of memory for a DCT of %u", n);
    }
    s0 = sqrt(1.0 / (double)n);
    s1 = sqrt(2.0 / (double)n);
    for (k = 0; k < n; k++)
        for (t = 0; t < n; t++)
            dct->basis[(size_t)k * n + t] = (k ? s1 : s0) * dmc_famc_cos((uint64_t)k * (2 * (uint64_t)t + 1), n);
    return DMC_OK;
}

void dmc_famc_dct_free(dmc_famc_dct *dct, const dmc_alloc *alloc)
{
    dmc_free(alloc, dct->basis);
    dmc_free(alloc, dct->work);
    dmc_free(alloc, dct->rows);
    dct->basis = dct->work = NULL;
    dct->rows = NULL;
}

void dmc_famc_dct_inverse(const dmc_famc_dct *dct, const double *c, size_t series, double *x)
{
    uint32_t n = dct->n, k, t, m, j;
    double *acc = dct->work, *value = dct->work + n;
    size_t s;
    for (s = 0; s < series; s++) {
        for (k = 0, m = 0; k < n; k++)
            if (c[(size_t)k * series + s] != 0.0) {
                dct->rows[m] = k;
                value[m++] = c[(size_t)k * series + s];
            }
        for (t = 0; t < n; t++)
            acc[t] = 0.0;
        for (j = 0; j < m; j++) {
            const double *row = dct->basis + (size_t)dct->rows[j] * n;
            double v = value[j];
            for (t = 0; t < n; t++)
                acc[t] = acc[t] + row[t] * v;
        }
        for (t = 0; t < n; t++)
            x[(size_t)t * series + s] = acc[t];
    }
}

void dmc_famc_dequantise(const int32_t *q, size_t count, const double *steps, uint32_t period, double *out)
{
    size_t i;
    uint32_t r = 0;
    for (i = 0; i < count; i++) {
        out[i] = (double)q[i] * steps[r];
        if (++r == period)
            r = 0;
    }
}

/* ---- checks ------------------------------------------------------------------------ */

static int step_ok(double s)
{
    return s > 0.0 && s <= 1e300; /* finite and positive; NaN fails both */
}

static dmc_status check_steps(const dmc_famc_symbols *s, dmc_error *err)
{
    const double steps[6] = {s->step_first, s->step_translation, s->step_linear,
                             s->step_offset, s->step_weight, s->step_residual};
    static const char *const names[6] = {"first", "translation", "linear", "offset", "weight", "residual"};
    int i;
    for (i = 0; i < 6; i++)
        if (!step_ok(steps[i]))
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "famc: step_%s %g is not a positive finite number",
                            names[i], steps[i]);
    return DMC_OK;
}

static dmc_status check_counts(const dmc_famc_symbols *s, dmc_error *err)
{
    uint64_t limit = (uint64_t)1 << 40;
    uint64_t fv3 = (uint64_t)s->frame_count * s->vertex_count * 3;
    uint64_t fk12 = (uint64_t)s->frame_count * s->cluster_count * 12;
    if (!s->vertex_count || !s->frame_count || !s->cluster_count)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "famc: %u vertices, %u frames, %u clusters (none may be 0)",
                        s->vertex_count, s->frame_count, s->cluster_count);
    if (s->frame_count > DMC_FAMC_MAX_FRAMES)
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "famc: %u frames (at most %u)", s->frame_count,
                        DMC_FAMC_MAX_FRAMES);
    if (fv3 > limit || fk12 > limit || fv3 > SIZE_MAX / sizeof(double) || fk12 > SIZE_MAX / sizeof(double))
        return dmc_fail(err, DMC_ERROR_TOO_LARGE, "famc: %u frames of %u vertices and %u clusters are too many",
                        s->frame_count, s->vertex_count, s->cluster_count);
    if (s->cluster_count > s->vertex_count)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "famc: %u clusters for %u vertices", s->cluster_count,
                        s->vertex_count);
    return DMC_OK;
}

static dmc_status check_lists(const dmc_famc_symbols *s, dmc_error *err)
{
    const uint32_t *off = s->weight_offsets;
    uint32_t V = s->vertex_count, i, j, l;
    if (off[0] != 0)
        return dmc_fail(err, DMC_ERROR_BAD_DATA, "famc: weight_offsets[0] is %u, not 0", off[0]);
    for (i = 0; i < V; i++) {
        if (off[i + 1] <= off[i] || off[i + 1] - off[i] > DMC_FAMC_MAX_INFLUENCES)
            return dmc_fail(err, DMC_ERROR_BAD_DATA, "famc: vertex %u has %lld clusters (1 to %u)", i,
                            (long long)off[i + 1] - (long long)off[i], DMC_FAMC_MAX_INFLUENCES);
        for (j = off[i]; j < off[i + 1]; j++) {
            if (s->weight_cluster[j] >= s->cluster_count)
                return dmc_fail(err, DMC_ERROR_BAD_DATA, "famc: vertex %u names cluster %u of %u", i,
                                s->weight_cluster[j], s->cluster_count);
            for (l = off[i]; l < j; l++)
                if (s->weight_cluster[l] == s->weight_cluster[j])
                    return dmc_fail(err, DMC_ERROR_BAD_DATA, "famc: vertex %u names cluster %u twice", i,
                                    s->weight_cluster[j]);
        }
    }
    return DMC_OK;
}

dmc_status dmc_famc_check(const dmc_famc_symbols *s, dmc_error *err)
{
    dmc_status st;
    if (!s || !s->first || !s->translation || !s->transform || !s->weight_offsets || !s->weight_cluster ||
        !s->weight || !s->residual)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "famc: NULL symbols");
    st = check_counts(s, err);
    if (st == DMC_OK)
        st = check_steps(s, err);
    if (st == DMC_OK)
        st = check_lists(s, err);
    return st;
}

/* ---- the quantities of the model ------------------------------------------------- */

void dmc_famc_first_frame(const dmc_famc_symbols *s, double *p0)
{
    dmc_famc_dequantise(s->first, (size_t)s->vertex_count * 3, &s->step_first, 1, p0);
}

void dmc_famc_cluster_origins(const dmc_famc_symbols *s, const double *p0, uint32_t *count, double *origins)
{
    uint32_t V = s->vertex_count, K = s->cluster_count, i, c, a;
    for (c = 0; c < K; c++) {
        count[c] = 0;
        origins[3 * (size_t)c] = origins[3 * (size_t)c + 1] = origins[3 * (size_t)c + 2] = 0.0;
    }
    for (i = 0; i < V; i++) {
        c = s->weight_cluster[s->weight_offsets[i]];
        count[c]++;
        for (a = 0; a < 3; a++)
            origins[3 * (size_t)c + a] = origins[3 * (size_t)c + a] + p0[3 * (size_t)i + a];
    }
    for (c = 0; c < K; c++)
        if (count[c])
            for (a = 0; a < 3; a++)
                origins[3 * (size_t)c + a] = origins[3 * (size_t)c + a] / (double)count[c];
}

void dmc_famc_translations(const dmc_famc_symbols *s, const dmc_famc_dct *dct, double *scratch, double *t)
{
    dmc_famc_dequantise(s->translation, (size_t)s->frame_count * 3, &s->step_translation, 1, scratch);
    dmc_famc_dct_inverse(dct, scratch, 3, t);
}

void dmc_famc_transforms(const dmc_famc_symbols *s, const dmc_famc_dct *dct, double *scratch, double *a)
{
    double steps[12];
    int r;
    for (r = 0; r < 12; r++)
        steps[r] = r % 4 == 3 ? s->step_offset : s->step_linear;
    dmc_famc_dequantise(s->transform, (size_t)s->frame_count * s->cluster_count * 12, steps, 12, scratch);
    dmc_famc_dct_inverse(dct, scratch, (size_t)s->cluster_count * 12, a);
}

void dmc_famc_residuals(const dmc_famc_symbols *s, const dmc_famc_dct *dct, double *scratch, double *eps)
{
    dmc_famc_dequantise(s->residual, (size_t)s->frame_count * s->vertex_count * 3, &s->step_residual, 1, scratch);
    dmc_famc_dct_inverse(dct, scratch, (size_t)s->vertex_count * 3, eps);
}

void dmc_famc_weights(const dmc_famc_symbols *s, double *w)
{
    uint32_t V = s->vertex_count, i, j;
    for (i = 0; i < V; i++) {
        uint32_t first = s->weight_offsets[i], end = s->weight_offsets[i + 1];
        double sum = 0.0;
        for (j = first + 1; j < end; j++) {
            w[j] = (double)s->weight[j - i - 1] * s->step_weight;
            sum = sum + w[j];
        }
        w[first] = 1.0 - sum;
    }
}

void dmc_famc_predict_frame(const dmc_famc_symbols *s, const double *p0, const double *origins,
                            const double *a_frame, const double *t_frame, const double *w, double *pred)
{
    uint32_t V = s->vertex_count, i, j, a;
    for (i = 0; i < V; i++) {
        const double *p = p0 + 3 * (size_t)i;
        double d[3] = {0.0, 0.0, 0.0};
        for (j = s->weight_offsets[i]; j < s->weight_offsets[i + 1]; j++) {
            uint32_t c = s->weight_cluster[j];
            const double *o = origins + 3 * (size_t)c;
            double ux = p[0] - o[0], uy = p[1] - o[1], uz = p[2] - o[2];
            for (a = 0; a < 3; a++) {
                const double *A = a_frame + (size_t)c * 12 + 4 * a;
                double m = ((A[0] * ux + A[1] * uy) + A[2] * uz) + A[3];
                d[a] = d[a] + w[j] * m;
            }
        }
        for (a = 0; a < 3; a++)
            pred[3 * (size_t)i + a] = (p[a] + d[a]) + t_frame[a];
    }
}

size_t dmc_famc_add_residuals(size_t count, const double *pred, const double *eps, float *out)
{
    size_t i;
    for (i = 0; i < count; i++) {
        double x = pred[i] + eps[i];
        if (!(x >= -FLT_MAX && x <= FLT_MAX)) /* NaN fails both */
            return i;
        out[i] = (float)x;
    }
    return count;
}

/* ---- the whole reconstruction ------------------------------------------------------ */

typedef struct famc_work {
    double *p0, *origins, *t, *a, *eps, *w, *scratch, *pred;
    uint32_t *count;
} famc_work;

static void work_free(famc_work *k, const dmc_alloc *alloc)
{
    dmc_free(alloc, k->p0);
    dmc_free(alloc, k->origins);
    dmc_free(alloc, k->t);
    dmc_free(alloc, k->a);
    dmc_free(alloc, k->eps);
    dmc_free(alloc, k->w);
    dmc_free(alloc, k->scratch);
    dmc_free(alloc, k->pred);
    dmc_free(alloc, k->count);
}

static int work_alloc(famc_work *k, const dmc_famc_symbols *s, const dmc_alloc *alloc)
{
    size_t V = s->vertex_count, F = s->frame_count, K = s->cluster_count;
    size_t big = F * V * 3 > F * K * 12 ? F * V * 3 : F * K * 12;
    memset(k, 0, sizeof *k);
    k->p0 = dmc_alloc_array(alloc, V * 3, sizeof *k->p0);
    k->origins = dmc_alloc_array(alloc, K * 3, sizeof *k->origins);
    k->t = dmc_alloc_array(alloc, F * 3, sizeof *k->t);
    k->a = dmc_alloc_array(alloc, F * K * 12, sizeof *k->a);
    k->eps = dmc_alloc_array(alloc, F * V * 3, sizeof *k->eps);
    k->w = dmc_alloc_array(alloc, s->weight_offsets[V], sizeof *k->w);
    k->scratch = dmc_alloc_array(alloc, big, sizeof *k->scratch);
    k->pred = dmc_alloc_array(alloc, V * 3, sizeof *k->pred);
    k->count = dmc_alloc_array(alloc, K, sizeof *k->count);
    return k->p0 && k->origins && k->t && k->a && k->eps && k->w && k->scratch && k->pred && k->count;
}

dmc_status dmc_famc_reconstruct(const dmc_famc_symbols *s, const dmc_alloc *alloc, float *positions,
                                dmc_error *err)
{
    famc_work k;
    dmc_famc_dct dct;
    dmc_status st;
    uint32_t f;
    size_t V3, K12;
    if (!positions)
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "famc: NULL positions");
    st = dmc_famc_check(s, err);
    if (st != DMC_OK)
        return st;
    st = dmc_famc_dct_init(&dct, alloc, s->frame_count, err);
    if (st != DMC_OK)
        return st;
    if (!work_alloc(&k, s, alloc)) {
        work_free(&k, alloc);
        dmc_famc_dct_free(&dct, alloc);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "famc: out of memory for %u frames of %u vertices",
                        s->frame_count, s->vertex_count);
    }
    V3 = (size_t)s->vertex_count * 3;
    K12 = (size_t)s->cluster_count * 12;
    dmc_famc_first_frame(s, k.p0);
    dmc_famc_cluster_origins(s, k.p0, k.count, k.origins);
    dmc_famc_translations(s, &dct, k.scratch, k.t);
    dmc_famc_transforms(s, &dct, k.scratch, k.a);
    dmc_famc_weights(s, k.w);
    dmc_famc_residuals(s, &dct, k.scratch, k.eps);
    for (f = 0; f < s->frame_count; f++) {
        size_t done;
        dmc_famc_predict_frame(s, k.p0, k.origins, k.a + f * K12, k.t + 3 * (size_t)f, k.w, k.pred);
        done = dmc_famc_add_residuals(V3, k.pred, k.eps + f * V3, positions + f * V3);
        if (done < V3) {
            st = dmc_fail(err, DMC_ERROR_FORMAT, "famc: frame %u: vertex %zu's position leaves float's range", f,
                          done / 3);
            break;
        }
    }
    work_free(&k, alloc);
    dmc_famc_dct_free(&dct, alloc);
    return st;
}
