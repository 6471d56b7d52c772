/*
 * amd.c - the fill-reducing ordering of the decoder's sparse Cholesky
 * (cholesky.c, step 2): approximate minimum degree on the symmetric graph
 * of the normal matrix. Integer and sequential, so every platform orders
 * alike.
 */
#include "amd.h"

#include <math.h>
#include <string.h>

/* ------------------------------------------------------------------------ */
/* Approximate minimum degree                                               */
/* ------------------------------------------------------------------------ */

/* The quotient graph of Amestoy, Davis and Duff (SIAM J. Matrix Anal. Appl.
 * 17(4), 1996), with element absorption, aggressive absorption, mass
 * elimination, supervariable detection by hashing and the approximate
 * external degree. Lists live in iw: a variable's list holds its elements
 * (elen of them) then its variables; an element's list holds its
 * variables. */

enum { AMD_VAR = 0, AMD_ELEM = 1, AMD_DEAD = 2, AMD_NONPRINC = 3, AMD_DENSE = 4 };

typedef struct amd_state {
    int32_t n;
    size_t *pe;
    int32_t *len, *elen, *nv, *degree, *head, *next, *last, *parent;
    int32_t *hhead, *hnext, *step;
    uint32_t *hashv;
    uint8_t *state;
    int64_t *w;
    int32_t *iw;
    size_t iwlen, pfree;
} amd_state;

static void amd_dlist_remove(amd_state *s, int32_t i)
{
    int32_t nx = s->next[i], ls = s->last[i];
    if (nx != -1)
        s->last[nx] = ls;
    if (ls != -1)
        s->next[ls] = nx;
    else
        s->head[s->degree[i]] = nx;
}

static void amd_dlist_insert(amd_state *s, int32_t i, int32_t deg)
{
    int32_t h = s->head[deg];
    s->next[i] = h;
    s->last[i] = -1;
    if (h != -1)
        s->last[h] = i;
    s->head[deg] = i;
}

/* Garbage collection: moves every live list to the front of iw. The first
 * entry of each list is replaced by a marker -(node + 1), its value kept in
 * hnext (unused outside supervariable detection). */
static void amd_compress(amd_state *s)
{
    int32_t j, n = s->n;
    size_t src = 0, dst = 0;
    for (j = 0; j < n; j++)
        if ((s->state[j] == AMD_VAR || s->state[j] == AMD_ELEM) && s->len[j] > 0) {
            s->hnext[j] = s->iw[s->pe[j]];
            s->iw[s->pe[j]] = -j - 1;
        }
    while (src < s->pfree) {
        int32_t v = s->iw[src++];
        if (v < 0) {
            int32_t t, l;
            j = -v - 1;
            l = s->len[j];
            s->pe[j] = dst;
            s->iw[dst++] = s->hnext[j];
            for (t = 1; t < l; t++)
                s->iw[dst++] = s->iw[src++];
        }
    }
    s->pfree = dst;
}

/* Vertices ninner..n-1 are a halo: in the graph (they count in the
 * degrees) but never pivots, never merged, and not in perm. */
static dmc_status amd_order(const dmc_alloc *al, int32_t n, int32_t ninner, const size_t *gp,
                            const int32_t *gi, int32_t *perm, int32_t *ndense_out)
{
    amd_state S, *s = &S;
    dmc_status status = DMC_ERROR_OUT_OF_MEMORY;
    int32_t i, nn, nall, ndense = 0, dense, mindeg, nel, kstep;
    int64_t wflg;
    uint64_t want;
    size_t nz = gp[n];

    memset(s, 0, sizeof *s);
    s->n = n;
    *ndense_out = 0;
    if (n == 0)
        return DMC_OK;
    {
        double d = 10.0 * sqrt((double)n);
        dense = d < 16.0 ? 16 : (d >= (double)n ? n : (int32_t)d);
    }
    want = (uint64_t)nz + (uint64_t)nz / 5 + 2 * (uint64_t)n + 1;
    if (want > SIZE_MAX / sizeof(int32_t))
        return DMC_ERROR_OUT_OF_MEMORY;
    s->iwlen = (size_t)want;
    ALLOC(s->pe, n);
    ALLOC(s->len, n);
    ALLOC(s->elen, n);
    ALLOC(s->nv, n);
    ALLOC(s->degree, n);
    ALLOC(s->head, (size_t)n + 1);
    ALLOC(s->next, n);
    ALLOC(s->last, n);
    ALLOC(s->parent, n);
    ALLOC(s->hhead, n);
    ALLOC(s->hnext, n);
    ALLOC(s->step, n);
    ALLOC(s->hashv, n);
    ALLOC(s->state, n);
    ALLOC(s->w, n);
    ALLOC(s->iw, s->iwlen);

    for (i = 0; i < n; i++) {
        s->state[i] = (i < ninner && gp[i + 1] - gp[i] > (size_t)dense) ? AMD_DENSE : AMD_VAR;
        if (s->state[i] == AMD_DENSE)
            ndense++;
    }
    s->pfree = 0;
    for (i = 0; i < n; i++) {
        size_t p;
        s->pe[i] = s->pfree;
        if (s->state[i] == AMD_VAR)
            for (p = gp[i]; p < gp[i + 1]; p++)
                if (s->state[gi[p]] != AMD_DENSE)
                    s->iw[s->pfree++] = gi[p];
        s->len[i] = (int32_t)(s->pfree - s->pe[i]);
        s->elen[i] = 0;
        s->nv[i] = 1;
        s->parent[i] = -1;
        s->w[i] = 1;
        s->hhead[i] = -1;
        s->step[i] = -1;
        s->degree[i] = s->len[i];
    }
    for (i = 0; i <= n; i++)
        s->head[i] = -1;
    for (i = 0; i < n; i++)
        if (s->state[i] == AMD_VAR && i < ninner)
            amd_dlist_insert(s, i, s->degree[i]);

    nn = ninner - ndense;
    nall = n - ndense;
    nel = 0;
    mindeg = 0;
    wflg = 2;
    kstep = 0;
    while (nel < nn) {
        int32_t me, elenme, nvpiv, degme, nleft, k;
        size_t pme1, pme2, p, p2;

        /* 1. the pivot: a variable of least approximate degree */
        while (s->head[mindeg] == -1)
            mindeg++;
        me = s->head[mindeg];
        amd_dlist_remove(s, me);
        elenme = s->elen[me];
        nvpiv = s->nv[me];
        nel += nvpiv;
        s->nv[me] = -nvpiv;
        degme = 0;

        /* 2. the new element Lme: me's variables and those of its elements */
        if (elenme == 0) {
            pme1 = s->pe[me];
            pme2 = pme1;
            for (p = s->pe[me]; p < s->pe[me] + (size_t)s->len[me]; p++) {
                i = s->iw[p];
                if (s->state[i] == AMD_VAR && s->nv[i] > 0) {
                    degme += s->nv[i];
                    s->nv[i] = -s->nv[i];
                    s->iw[pme2++] = i;
                    if (i < ninner)
                        amd_dlist_remove(s, i);
                }
            }
        } else {
            size_t need = (size_t)(s->len[me] - elenme);
            for (k = 0; k < elenme; k++) {
                int32_t e = s->iw[s->pe[me] + (size_t)k];
                if (s->state[e] == AMD_ELEM)
                    need += (size_t)s->len[e];
            }
            if (need > (size_t)n)
                need = (size_t)n;
            if (s->pfree + need > s->iwlen) {
                amd_compress(s);
                if (s->pfree + need > s->iwlen) {
                    /* cannot happen (live lists never outgrow G), but be safe */
                    size_t newlen = s->pfree + need + (size_t)n;
                    int32_t *niw = dmc_alloc_array(al, newlen, sizeof *niw);
                    if (!niw)
                        goto oom;
                    memcpy(niw, s->iw, s->pfree * sizeof *niw);
                    dmc_free(al, s->iw);
                    s->iw = niw;
                    s->iwlen = newlen;
                }
            }
            pme1 = s->pfree;
            for (k = 0; k <= elenme; k++) {
                int32_t e;
                size_t q, qe;
                if (k < elenme) {
                    e = s->iw[s->pe[me] + (size_t)k];
                    if (s->state[e] != AMD_ELEM)
                        continue;
                    q = s->pe[e];
                    qe = q + (size_t)s->len[e];
                } else {
                    e = me;
                    q = s->pe[me] + (size_t)elenme;
                    qe = s->pe[me] + (size_t)s->len[me];
                }
                for (; q < qe; q++) {
                    i = s->iw[q];
                    if (s->state[i] == AMD_VAR && s->nv[i] > 0) {
                        degme += s->nv[i];
                        s->nv[i] = -s->nv[i];
                        s->iw[s->pfree++] = i;
                        if (i < ninner)
                            amd_dlist_remove(s, i);
                    }
                }
                if (e != me) {
                    s->state[e] = AMD_DEAD;
                    s->parent[e] = me;
                }
            }
            pme2 = s->pfree;
        }
        s->state[me] = AMD_ELEM;
        s->pe[me] = pme1;
        s->len[me] = (int32_t)(pme2 - pme1);
        s->elen[me] = 0;
        s->step[me] = kstep++;

        /* 3. |Le \ Lme| = w[e] - wflg for every element e next to Lme */
        for (p = pme1; p < pme2; p++) {
            int32_t eln, nvi;
            size_t q;
            i = s->iw[p];
            eln = s->elen[i];
            if (eln <= 0)
                continue;
            nvi = -s->nv[i];
            for (q = s->pe[i]; q < s->pe[i] + (size_t)eln; q++) {
                int32_t e = s->iw[q];
                if (s->state[e] != AMD_ELEM)
                    continue;
                if (s->w[e] >= wflg)
                    s->w[e] -= nvi;
                else
                    s->w[e] = s->degree[e] + wflg - nvi;
            }
        }

        /* 4. degree update, element absorption, mass elimination, hashing */
        for (p = pme1; p < pme2; p++) {
            size_t p1, p3, pn, q, qe;
            uint32_t hash = 0;
            int32_t deg = 0, oldelen;
            i = s->iw[p];
            p1 = s->pe[i];
            pn = p1;
            oldelen = s->elen[i];
            qe = p1 + (size_t)oldelen;
            for (q = p1; q < qe; q++) {
                int32_t e = s->iw[q];
                int64_t dext;
                if (s->state[e] != AMD_ELEM)
                    continue;
                dext = s->w[e] - wflg;
                if (dext > 0) {
                    deg += (int32_t)dext;
                    s->iw[pn++] = e;
                    hash += (uint32_t)e;
                } else {
                    /* aggressive absorption: Le is inside Lme */
                    s->state[e] = AMD_DEAD;
                    s->parent[e] = me;
                }
            }
            s->elen[i] = (int32_t)(pn - p1) + 1;
            p3 = pn;
            qe = p1 + (size_t)s->len[i];
            for (q = p1 + (size_t)oldelen; q < qe; q++) {
                int32_t j = s->iw[q];
                if (s->state[j] == AMD_VAR && s->nv[j] > 0) {
                    deg += s->nv[j];
                    s->iw[pn++] = j;
                    hash += (uint32_t)j;
                }
            }
            if (s->elen[i] == 1 && p3 == pn && i < ninner) {
                /* mass elimination: i is adjacent to me only */
                int32_t nvi = -s->nv[i];
                s->parent[i] = me;
                degme -= nvi;
                nvpiv += nvi;
                nel += nvi;
                s->nv[i] = 0;
                s->elen[i] = 0;
                s->len[i] = 0;
                s->state[i] = AMD_NONPRINC;
            } else {
                uint32_t h;
                if (deg < s->degree[i])
                    s->degree[i] = deg;
                /* me to the front: first variable to the end, first element
                 * to the start of the variables (a slot was freed: me, or an
                 * element absorbed into me, was in the list) */
                s->iw[pn] = s->iw[p3];
                s->iw[p3] = s->iw[p1];
                s->iw[p1] = me;
                s->len[i] = (int32_t)(pn - p1 + 1);
                h = hash % (uint32_t)n;
                s->hashv[i] = h;
                s->hnext[i] = s->hhead[h];
                s->hhead[h] = i;
            }
        }
        s->degree[me] = degme;
        wflg += (int64_t)n + 1;

        /* 5. supervariable detection: identical lists merge */
        for (p = pme1; p < pme2; p++) {
            int32_t j;
            i = s->iw[p];
            if (s->state[i] != AMD_VAR)
                continue;
            j = s->hhead[s->hashv[i]];
            if (j == -1)
                continue;
            s->hhead[s->hashv[i]] = -1;
            for (; j != -1; j = s->hnext[j]) {
                int32_t ln = s->len[j], eln = s->elen[j], jl = j, k2;
                size_t q;
                for (q = s->pe[j] + 1; q < s->pe[j] + (size_t)ln; q++)
                    s->w[s->iw[q]] = wflg;
                for (k2 = s->hnext[j]; k2 != -1;) {
                    int ok = s->len[k2] == ln && s->elen[k2] == eln && j < ninner && k2 < ninner;
                    for (q = s->pe[k2] + 1; ok && q < s->pe[k2] + (size_t)ln; q++)
                        if (s->w[s->iw[q]] != wflg)
                            ok = 0;
                    if (ok) {
                        s->parent[k2] = j;
                        s->nv[j] += s->nv[k2];
                        s->nv[k2] = 0;
                        s->elen[k2] = 0;
                        s->len[k2] = 0;
                        s->state[k2] = AMD_NONPRINC;
                        k2 = s->hnext[k2];
                        s->hnext[jl] = k2;
                    } else {
                        jl = k2;
                        k2 = s->hnext[k2];
                    }
                }
                wflg++;
            }
        }

        /* 6. final degrees, back into the degree lists; compact Lme */
        nleft = nall - nel;
        p2 = pme1;
        for (p = pme1; p < pme2; p++) {
            int32_t nvi, deg;
            i = s->iw[p];
            if (s->state[i] != AMD_VAR)
                continue;
            nvi = -s->nv[i];
            s->nv[i] = nvi;
            deg = s->degree[i] + degme - nvi;
            if (deg > nleft - nvi)
                deg = nleft - nvi;
            s->degree[i] = deg;
            if (i < ninner) {
                amd_dlist_insert(s, i, deg);
                if (deg < mindeg)
                    mindeg = deg;
            }
            s->iw[p2++] = i;
        }
        s->nv[me] = nvpiv;
        s->len[me] = (int32_t)(p2 - pme1);
        if (elenme != 0)
            s->pfree = p2;
    }

    /* The order: pivots by step, each followed by the variables it absorbed
     * (indistinguishable or mass-eliminated ones, in index order), dense rows
     * last. */
    {
        int32_t *count = s->head, *root = s->last, *pos = s->next, k;
        for (k = 0; k <= kstep; k++)
            count[k] = 0;
        for (i = 0; i < n; i++) {
            int32_t r = i, t;
            if (s->state[i] == AMD_DENSE || i >= ninner) {
                root[i] = -1;
                continue;
            }
            while (s->state[r] == AMD_NONPRINC)
                r = s->parent[r];
            for (t = i; s->state[t] == AMD_NONPRINC;) {
                int32_t nx = s->parent[t];
                s->parent[t] = r;
                t = nx;
            }
            root[i] = r;
            count[s->step[r]]++;
        }
        {
            int32_t sum = 0;
            for (k = 0; k < kstep; k++) {
                int32_t c = count[k];
                pos[k] = sum + 1; /* the pivot takes slot sum */
                count[k] = sum;
                sum += c;
            }
        }
        for (i = 0; i < n; i++) {
            int32_t r = root[i];
            if (r < 0)
                continue;
            if (r == i)
                perm[count[s->step[i]]] = i;
            else
                perm[pos[s->step[r]]++] = i;
        }
        k = nn;
        for (i = 0; i < n; i++)
            if (s->state[i] == AMD_DENSE)
                perm[k++] = i;
    }
    *ndense_out = ndense;
    status = DMC_OK;
oom:
    dmc_free(al, s->pe);
    dmc_free(al, s->len);
    dmc_free(al, s->elen);
    dmc_free(al, s->nv);
    dmc_free(al, s->degree);
    dmc_free(al, s->head);
    dmc_free(al, s->next);
    dmc_free(al, s->last);
    dmc_free(al, s->parent);
    dmc_free(al, s->hhead);
    dmc_free(al, s->hnext);
    dmc_free(al, s->step);
    dmc_free(al, s->hashv);
    dmc_free(al, s->state);
    dmc_free(al, s->w);
    dmc_free(al, s->iw);
    return status;
}

dmc_status dmc_amd_order(const dmc_alloc *al, int32_t n, const size_t *gp, const int32_t *gi,
                         int32_t *perm, int32_t *ndense_out)
{
    return amd_order(al, n, n, gp, gi, perm, ndense_out);
}

dmc_status dmc_amd_order_halo(const dmc_alloc *al, int32_t n, int32_t ninner, const size_t *gp,
                              const int32_t *gi, int32_t *perm, int32_t *ndense_out)
{
    return amd_order(al, n, ninner, gp, gi, perm, ndense_out);
}
