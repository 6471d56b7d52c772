/*
 * geometric.c - see geometric.h. The weights of vertex i are the ones
 * closest to Tutte's (1/deg each) that sum to 1 and reproduce i's position
 * from its neighbours' within the tangent plane (linear precision): for a
 * smooth field sampled on an irregular mesh the Tutte Laplacian keeps a
 * first-order term (the field's gradient times the tangential offset of i
 * from its neighbours' centroid) that these weights cancel, so the
 * Laplacian coordinates of smooth feature vectors shrink. The prior's
 * preference for near neighbours shrinks them further: the second-order
 * term grows with the squared edge length. How strong a preference pays
 * depends on the mesh (the encoder tries 1 / sqrt(length) and 1 / length
 * and sends the exponent), since it also makes the system the decoder
 * solves less well conditioned. Every operation is a double add, multiply,
 * divide or square root in a fixed order (IEEE 754 rounds each exactly;
 * no other libm), so every decoder computes the same bits.
 */
#include "geometric.h"

#include <math.h>

/* A component with a single anchor takes at least this blend (in 16ths):
 * with linear precision its linear motions are nearly free in the solve
 * (only the curvature and the blend hold them), so the coordinates'
 * rounding can swing the whole component about its one pin. Two anchors
 * far apart (anchors.c places the second one at the farthest point) hold
 * it well enough for the plain blend. */
#define GEOMETRY_SINGLE_ANCHOR_BLEND 4u

/* Tutte's weights for row i (the fallback). */
static void tutte_row(double *w, uint32_t d)
{
    uint32_t k;
    for (k = 0; k < d; k++)
        w[k] = 1.0 / (double)d;
}

static void cross(const double *a, const double *b, double *out)
{
    out[0] = a[1] * b[2] - a[2] * b[1];
    out[1] = a[2] * b[0] - a[0] * b[2];
    out[2] = a[0] * b[1] - a[1] * b[0];
}

/* Area-weighted normals: the sum over the triangles of each vertex (in
 * triangle order) of (p_b - p_a) x (p_c - p_a). */
static void vertex_normals(const uint32_t *tris, uint32_t T, const float *pos, double *normals, uint32_t V)
{
    uint32_t t, k, a;
    for (k = 0; k < 3 * V; k++)
        normals[k] = 0.0;
    for (t = 0; t < T; t++) {
        const uint32_t *tri = tris + 3 * (size_t)t;
        double e1[3], e2[3], n[3];
        for (a = 0; a < 3; a++) {
            e1[a] = (double)pos[3 * (size_t)tri[1] + a] - (double)pos[3 * (size_t)tri[0] + a];
            e2[a] = (double)pos[3 * (size_t)tri[2] + a] - (double)pos[3 * (size_t)tri[0] + a];
        }
        cross(e1, e2, n);
        for (k = 0; k < 3; k++)
            for (a = 0; a < 3; a++)
                normals[3 * (size_t)tri[k] + a] += n[a];
    }
}

static double magnitude(double x)
{
    return x < 0 ? -x : x;
}

/* The edge length to the power prior / 4 (prior 0..7), from its square by
 * square roots alone: len, len^(1/2) and len^(1/4) multiplied in that
 * order as prior's bits 2, 1 and 0 ask. */
static double prior_length(double length2, uint32_t prior)
{
    double len = sqrt(length2), half = sqrt(len), quarter = sqrt(half), x = 1.0;
    if (prior & 4u)
        x *= len;
    if (prior & 2u)
        x *= half;
    if (prior & 1u)
        x *= quarter;
    return x;
}

/* Row i's linear-precision weights into w (d entries); 0 when the tangent
 * frame is degenerate or the weights leave [WEIGHT_MIN, WEIGHT_MAX]. */
#define WEIGHT_MIN (-0.25)
#define WEIGHT_MAX 1.25
static int linear_precision_row(const dmc_laplacian *lap, const float *pos, const double *normal, uint32_t i,
                                uint32_t prior, double *w)
{
    uint32_t b = lap->offsets[i], d = lap->offsets[i + 1] - b, k, a, axis = 0;
    double t1[3], t2[3], unit[3] = {0.0, 0.0, 0.0};
    double sa = 0, sb = 0, saa = 0, sab = 0, sbb = 0, sp = 0, spa = 0, spb = 0;
    double m00, m01, m02, m11, m12, m22, r1, r2, c00, c01, c02, c11, c12, c22, det, l0, l1, l2;
    /* the axis least aligned with the normal spans the frame with it */
    for (a = 1; a < 3; a++)
        if (magnitude(normal[a]) < magnitude(normal[axis]))
            axis = a;
    unit[axis] = 1.0;
    cross(normal, unit, t1);
    cross(normal, t1, t2);
    for (k = 0; k < d; k++) {
        uint32_t u = lap->neighbours[b + k];
        double off[3], pa = 0, pb = 0, length2 = 0;
        for (a = 0; a < 3; a++)
            off[a] = (double)pos[3 * (size_t)u + a] - (double)pos[3 * (size_t)i + a];
        for (a = 0; a < 3; a++) {
            pa += t1[a] * off[a];
            pb += t2[a] * off[a];
            length2 += off[a] * off[a];
        }
        if (!(length2 > 0.0))
            return 0; /* a neighbour on top of i */
        w[k] = 1.0 / prior_length(length2, prior); /* the prior, kept for the weights below */
        sp += w[k];
        spa += w[k] * pa;
        spb += w[k] * pb;
        sa += pa;
        sb += pb;
        saa += pa * pa;
        sab += pa * pb;
        sbb += pb * pb;
    }
    /* min |w - p|^2 subject to sum w = 1, sum w a = 0, sum w b = 0, with
     * the prior p = w / sp: w = p + l0 + l1 a + l2 b with
     * M l = (0, -sum p a, -sum p b) */
    m00 = (double)d; m01 = sa; m02 = sb; m11 = saa; m12 = sab; m22 = sbb;
    r1 = -(spa / sp);
    r2 = -(spb / sp);
    c00 = m11 * m22 - m12 * m12;
    c01 = m02 * m12 - m01 * m22;
    c02 = m01 * m12 - m02 * m11;
    c11 = m00 * m22 - m02 * m02;
    c12 = m01 * m02 - m00 * m12;
    c22 = m00 * m11 - m01 * m01;
    det = m00 * c00 + m01 * c01 + m02 * c02;
    if (!(det > 1e-9 * m00 * m11 * m22))
        return 0;
    l0 = (c01 * r1 + c02 * r2) / det;
    l1 = (c11 * r1 + c12 * r2) / det;
    l2 = (c12 * r1 + c22 * r2) / det;
    for (k = 0; k < d; k++) {
        uint32_t u = lap->neighbours[b + k];
        double off[3], pa = 0, pb = 0, x;
        for (a = 0; a < 3; a++)
            off[a] = (double)pos[3 * (size_t)u + a] - (double)pos[3 * (size_t)i + a];
        for (a = 0; a < 3; a++) {
            pa += t1[a] * off[a];
            pb += t2[a] * off[a];
        }
        x = w[k] / sp + l0 + l1 * pa + l2 * pb;
        if (!(x >= WEIGHT_MIN && x <= WEIGHT_MAX))
            return 0;
        w[k] = x;
    }
    return 1;
}

dmc_status dmc_geometric_weights(const dmc_alloc *alloc, const dmc_laplacian *lap, const uint32_t *tris,
                                 uint32_t T, const float *positions, uint32_t blend, uint32_t prior,
                                 double **out, dmc_error *err)
{
    uint32_t V = lap->vertex_count, i, k;
    double *w = dmc_alloc_array(alloc, (size_t)lap->offsets[V] + 1, sizeof *w);
    double *normals = dmc_alloc_array(alloc, (size_t)3 * V + 1, sizeof *normals);
    uint32_t *label = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *label);
    uint32_t *queue = dmc_alloc_array(alloc, (size_t)V + 1, sizeof *queue);
    double m, mu = (double)blend / 16.0;
    double mu_single = (double)(blend > GEOMETRY_SINGLE_ANCHOR_BLEND ? blend : GEOMETRY_SINGLE_ANCHOR_BLEND) / 16.0;
    *out = NULL;
    if (!w || !normals || !label || !queue) {
        dmc_free(alloc, w);
        dmc_free(alloc, normals);
        dmc_free(alloc, label);
        dmc_free(alloc, queue);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the geometric weights");
    }
    vertex_normals(tris, T, positions, normals, V);
    /* anchors per component (queue reused) */
    {
        uint32_t c, components = dmc_laplacian_components(lap, label, queue);
        for (c = 0; c < components; c++)
            queue[c] = 0;
        for (k = 0; k < lap->anchor_count; k++)
            queue[label[lap->anchors[k]]]++;
    }
    for (i = 0; i < V; i++) {
        uint32_t b = lap->offsets[i], d = lap->offsets[i + 1] - b;
        if (d == 0)
            continue;
        if (d < 3 || !linear_precision_row(lap, positions, normals + 3 * (size_t)i, i, prior, w + b)) {
            tutte_row(w + b, d);
            continue;
        }
        /* blended towards Tutte's: keeps linear fields out of the
         * Laplacian's null space, so the solve stays well conditioned */
        m = queue[label[i]] < 2 ? mu_single : mu;
        for (k = 0; k < d; k++)
            w[b + k] = (1.0 - m) * w[b + k] + m * (1.0 / (double)d);
    }
    dmc_free(alloc, normals);
    dmc_free(alloc, label);
    dmc_free(alloc, queue);
    *out = w;
    return DMC_OK;
}

void dmc_stage_frame(const float *mean, const float *basis, const float *features, uint32_t V, uint32_t F,
                     uint32_t B, uint32_t C, float *frame)
{
    uint32_t v, a, j;
    for (v = 0; v < V; v++)
        for (a = 0; a < 3; a++) {
            float p = mean[(size_t)a * F];
            for (j = 0; j < C; j++)
                p = p + features[(size_t)j * V + v] * basis[(size_t)a * F * B + j];
            frame[3 * (size_t)v + a] = p;
        }
}
