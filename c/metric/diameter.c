/*
 * diameter.c - exact diameter of a point set.
 *
 * STED normalises its temporal part by the largest distance between two
 * vertices of the original's first frame. Testing all pairs is O(n^2), so a
 * k-d tree is searched instead: a good lower bound comes from a few
 * farthest-point sweeps, then pairs of tree boxes are searched together
 * (a dual-tree search), skipping every pair of boxes whose farthest corners
 * are not farther apart than the best distance so far. The answer is exact:
 * any longer pair of points lies in a pair of boxes that is never skipped.
 * Searching box pairs rather than one point at a time keeps the hardest case,
 * points on a sphere where every point is extreme, near O(n log n).
 */
#include "internal.h"
#include "diameter.h"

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

/* Squared distance between the farthest corners of two boxes. */
static double box_max_dist2(const kd_node *a, const kd_node *b)
{
    double s = 0.0;
    int k;
    for (k = 0; k < 3; k++) {
        double d0 = fabs(a->hi[k] - b->lo[k]), d1 = fabs(b->hi[k] - a->lo[k]);
        double d = d0 > d1 ? d0 : d1;
        s += d * d;
    }
    return s;
}

static double box_extent(const kd_node *n)
{
    double e = 0.0;
    int k;
    for (k = 0; k < 3; k++)
        if (n->hi[k] - n->lo[k] > e)
            e = n->hi[k] - n->lo[k];
    return e;
}

static void search_pair(const kd_tree *t, uint32_t ia, uint32_t ib, double *best2)
{
    const kd_node *a = &t->nodes[ia], *b = &t->nodes[ib];
    if (box_max_dist2(a, b) <= *best2)
        return;
    if (!a->left && !b->left) {
        uint32_t i, j;
        for (i = a->begin; i < a->end; i++) {
            const double *p = t->pts + 3 * (size_t)t->perm[i];
            for (j = b->begin; j < b->end; j++) {
                double d = dist2(p, t->pts + 3 * (size_t)t->perm[j]);
                if (d > *best2)
                    *best2 = d;
            }
        }
        return;
    }
    /* Split the larger box (or the only inner one); try the more promising
     * child first so that best2 grows early and prunes more. */
    if (!b->left || (a->left && box_extent(a) >= box_extent(b))) {
        double d1 = box_max_dist2(&t->nodes[a->left], b), d2 = box_max_dist2(&t->nodes[a->right], b);
        uint32_t first = d1 >= d2 ? a->left : a->right, second = d1 >= d2 ? a->right : a->left;
        search_pair(t, first, ib, best2);
        search_pair(t, second, ib, best2);
    } else {
        double d1 = box_max_dist2(a, &t->nodes[b->left]), d2 = box_max_dist2(a, &t->nodes[b->right]);
        uint32_t first = d1 >= d2 ? b->left : b->right, second = d1 >= d2 ? b->right : b->left;
        search_pair(t, ia, first, best2);
        search_pair(t, ia, second, best2);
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
    search_pair(&t, 0, 0, &best2);
    *diameter = sqrt(best2);
    dmc_free(&alloc, t.perm);
    dmc_free(&alloc, t.nodes);
    return DMC_OK;
}
