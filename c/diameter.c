/*
 * diameter.c - exact diameter of a point set.
 *
 * STED normalises its temporal part by the largest distance between two
 * vertices of the original's first frame. Testing all pairs is O(n^2), so a
 * k-d tree is searched instead: a good lower bound comes from a few
 * farthest-point sweeps, then every point looks for a partner farther than
 * the best distance so far, skipping each tree box whose farthest corner is
 * not farther. The answer is exact: any pair longer than the final value
 * would have been found from either of its endpoints.
 */
#include "internal.h"

#include <math.h>

#define LEAF_SIZE 8

typedef struct kd_node {
    double lo[3], hi[3];
    uint32_t begin, end;  /* range in the permutation */
    uint32_t left, right; /* children, 0 for a leaf */
} kd_node;

typedef struct kd_tree {
    const double *pts;
    uint32_t *perm;
    kd_node *nodes;
    uint32_t node_count;
} kd_tree;

static double dist2(const double *a, const double *b)
{
    double dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
    return dx * dx + dy * dy + dz * dz;
}

/* Squared distance from p to the farthest point of the node's box. */
static double max_dist2(const double *p, const kd_node *n)
{
    double s = 0.0;
    int a;
    for (a = 0; a < 3; a++) {
        double d0 = fabs(p[a] - n->lo[a]), d1 = fabs(p[a] - n->hi[a]);
        double d = d0 > d1 ? d0 : d1;
        s += d * d;
    }
    return s;
}

/* Reorders perm[lo..hi) so that the element at k has rank k along axis. */
static void select_kth(const double *pts, uint32_t *perm, uint32_t lo, uint32_t hi, uint32_t k,
                       int axis)
{
    while (hi - lo > 1) {
        uint32_t mid = lo + (hi - lo) / 2, i, store;
        double pivot;
        uint32_t t;
        /* median of three as pivot, moved to the end */
        uint32_t a = perm[lo], b = perm[mid], c = perm[hi - 1];
        double va = pts[3 * a + axis], vb = pts[3 * b + axis], vc = pts[3 * c + axis];
        uint32_t piv_pos = (va < vb) ? ((vb < vc) ? mid : (va < vc ? hi - 1 : lo))
                                     : ((va < vc) ? lo : (vb < vc ? hi - 1 : mid));
        t = perm[piv_pos]; perm[piv_pos] = perm[hi - 1]; perm[hi - 1] = t;
        pivot = pts[3 * perm[hi - 1] + axis];
        store = lo;
        for (i = lo; i < hi - 1; i++) {
            if (pts[3 * perm[i] + axis] < pivot) {
                t = perm[i]; perm[i] = perm[store]; perm[store] = t;
                store++;
            }
        }
        t = perm[store]; perm[store] = perm[hi - 1]; perm[hi - 1] = t;
        if (k == store)
            return;
        if (k < store)
            hi = store;
        else
            lo = store + 1;
    }
}

static uint32_t build(kd_tree *t, uint32_t begin, uint32_t end)
{
    uint32_t id = t->node_count++, i;
    kd_node *n = &t->nodes[id];
    int a, axis = 0;
    double widest = -1.0;

    for (a = 0; a < 3; a++) {
        n->lo[a] = HUGE_VAL;
        n->hi[a] = -HUGE_VAL;
    }
    for (i = begin; i < end; i++) {
        const double *p = t->pts + 3 * (size_t)t->perm[i];
        for (a = 0; a < 3; a++) {
            if (p[a] < n->lo[a]) n->lo[a] = p[a];
            if (p[a] > n->hi[a]) n->hi[a] = p[a];
        }
    }
    n->begin = begin;
    n->end = end;
    n->left = n->right = 0;
    if (end - begin <= LEAF_SIZE)
        return id;
    for (a = 0; a < 3; a++) {
        if (n->hi[a] - n->lo[a] > widest) {
            widest = n->hi[a] - n->lo[a];
            axis = a;
        }
    }
    {
        uint32_t mid = begin + (end - begin) / 2;
        uint32_t left, right;
        select_kth(t->pts, t->perm, begin, end, mid, axis);
        left = build(t, begin, mid);
        right = build(t, mid, end);
        /* re-fetch: t->nodes does not move, but keep the write explicit */
        t->nodes[id].left = left;
        t->nodes[id].right = right;
    }
    return id;
}

static void search(const kd_tree *t, uint32_t id, const double *p, double *best2)
{
    const kd_node *n = &t->nodes[id];
    if (max_dist2(p, n) <= *best2)
        return;
    if (!n->left) {
        uint32_t i;
        for (i = n->begin; i < n->end; i++) {
            double d = dist2(p, t->pts + 3 * (size_t)t->perm[i]);
            if (d > *best2)
                *best2 = d;
        }
        return;
    }
    {
        double dl = max_dist2(p, &t->nodes[n->left]);
        double dr = max_dist2(p, &t->nodes[n->right]);
        uint32_t first = dl >= dr ? n->left : n->right;
        uint32_t second = dl >= dr ? n->right : n->left;
        search(t, first, p, best2);
        search(t, second, p, best2);
    }
}

/* Lower bound: repeatedly jump to the point farthest from the current one. */
static double sweep_bound(const double *pts, uint32_t n)
{
    uint32_t cur = 0, i, round;
    double best2 = 0.0;
    for (round = 0; round < 4; round++) {
        uint32_t far = cur;
        double far2 = -1.0;
        for (i = 0; i < n; i++) {
            double d = dist2(pts + 3 * (size_t)cur, pts + 3 * (size_t)i);
            if (d > far2) {
                far2 = d;
                far = i;
            }
        }
        if (far2 <= best2)
            break;
        best2 = far2;
        cur = far;
    }
    return best2;
}

dmc_status dmc_point_diameter(const double *points, uint32_t n, const dmc_allocator *allocator,
                              double *diameter, dmc_error *err)
{
    dmc_alloc alloc;
    kd_tree t;
    double best2;
    uint32_t i, max_nodes;

    if (!diameter || (n && !points))
        return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT, "dmc_point_diameter: NULL argument");
    *diameter = 0.0;
    if (n < 2)
        return DMC_OK;
    for (i = 0; i < 3 * n; i++)
        if (!isfinite(points[i]))
            return dmc_fail(err, DMC_ERROR_INVALID_ARGUMENT,
                            "dmc_point_diameter: point %u has a coordinate that is not finite", i / 3);
    dmc_alloc_init(&alloc, allocator);
    /* Leaves hold at least LEAF_SIZE / 2 points, so there are at most
     * n / 4 leaves and fewer than twice as many nodes. */
    max_nodes = 2 * (n / (LEAF_SIZE / 2) + 1);
    t.pts = points;
    t.node_count = 0;
    t.perm = dmc_alloc_array(&alloc, n, sizeof *t.perm);
    t.nodes = dmc_alloc_array(&alloc, max_nodes, sizeof *t.nodes);
    if (!t.perm || !t.nodes) {
        dmc_free(&alloc, t.perm);
        dmc_free(&alloc, t.nodes);
        return dmc_fail(err, DMC_ERROR_OUT_OF_MEMORY, "out of memory for the diameter of %u points", n);
    }
    for (i = 0; i < n; i++)
        t.perm[i] = i;
    build(&t, 0, n);

    best2 = sweep_bound(points, n);
    for (i = 0; i < n; i++)
        search(&t, 0, points + 3 * (size_t)i, &best2);
    *diameter = sqrt(best2);
    dmc_free(&alloc, t.perm);
    dmc_free(&alloc, t.nodes);
    return DMC_OK;
}
