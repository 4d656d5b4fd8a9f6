/* The BVH8 traversal and triangle test, included three times by bvh8.c:
 * over SSE intrinsics, over SSE with a node's eight boxes in one AVX
 * operation (NODE8, KATTR its target attribute), and over its scalar
 * twin.  V4 is four floats, M4 a four-lane comparison, M_BITS its lanes as
 * bits 0..3; FN(name) names this instance's functions.  Nothing here may
 * round differently in the instances: only the V_ and M_ (and NODE8's
 * lane-for-lane AVX) operations touch lanes, and the rare double-precision
 * recomputation of an edge function is scalar in all. */

/* the node test's lanes: eight (NODE8, AVX) or four */
#ifdef NODE8
#define N_T __m256
#define N_SET1(x) _mm256_set1_ps(x)
#else
#define N_T V4
#define N_SET1(x) V_SET1(x)
#endif

/* the ray's broadcast constants for the triangle test */
typedef struct {
    V4 okx, oky, okz, sx, sy, sz;
} FN(tconst);

/* block bl against the ray: the triangles the float test accepts within
 * (tlo, thi), each then measured in double (for an occlusion ray, any,
 * only as far as refine needs to know it is blocked); returns 1 when
 * *best improved */
KATTR static int FN(leaf)(const bvh8_tree *t, const bvh8_block *bl, bvh8_ray *r,
                          const FN(tconst) * c, double tmin, double *best, int any, geom_hit *hit)
{
    const V4 zero = V_SET1(0.0f);
    V4 akz = V_SUB(V_LOAD(bl->v[0][r->kz]), c->okz), bkz = V_SUB(V_LOAD(bl->v[1][r->kz]), c->okz),
       ckz = V_SUB(V_LOAD(bl->v[2][r->kz]), c->okz);
    V4 ax = V_SUB(V_SUB(V_LOAD(bl->v[0][r->kx]), c->okx), V_MUL(c->sx, akz));
    V4 ay = V_SUB(V_SUB(V_LOAD(bl->v[0][r->ky]), c->oky), V_MUL(c->sy, akz));
    V4 bx = V_SUB(V_SUB(V_LOAD(bl->v[1][r->kx]), c->okx), V_MUL(c->sx, bkz));
    V4 by = V_SUB(V_SUB(V_LOAD(bl->v[1][r->ky]), c->oky), V_MUL(c->sy, bkz));
    V4 cx = V_SUB(V_SUB(V_LOAD(bl->v[2][r->kx]), c->okx), V_MUL(c->sx, ckz));
    V4 cy = V_SUB(V_SUB(V_LOAD(bl->v[2][r->ky]), c->oky), V_MUL(c->sy, ckz));
    V4 U = V_SUB(V_MUL(cx, by), V_MUL(cy, bx));
    V4 V = V_SUB(V_MUL(ax, cy), V_MUL(ay, cx));
    V4 W = V_SUB(V_MUL(bx, ay), V_MUL(by, ax));
    V4 det, T, adet, Ts;
    int valid = (1 << bl->n) - 1, m, k, improved = 0;
    float thi = *best < HUGE_VAL ? to_f(*best * r->tsc) * (1 + 1.0f / 4096) + r->tol : INFINITY;
    /* inside when the three signs agree (zeros agree with both).  Float
     * rounding is monotonic: an edge function never comes out with the
     * wrong sign, only as 0, so this is a superset of the exact answer */
    m = valid &
        M_BITS(M_OR(M_LE(zero, V_MIN(V_MIN(U, V), W)), M_LE(V_MAX(V_MAX(U, V), W), zero)));
    if (!m)
        return 0;
    /* ... and where a product comes out 0 (an underflow too), Woop et al.
     * sec. 3 recompute the edge functions in double, where the products of
     * floats are exact, so that their signs are the true ones */
    k = M_BITS(M_EQ(V_MUL(V_MUL(U, V), W), zero)) & m;
    if (k) {
        float f[9][4];
        int j;
        V_STORE(f[0], ax);
        V_STORE(f[1], ay);
        V_STORE(f[2], bx);
        V_STORE(f[3], by);
        V_STORE(f[4], cx);
        V_STORE(f[5], cy);
        V_STORE(f[6], U);
        V_STORE(f[7], V);
        V_STORE(f[8], W);
        for (j = 0; j < 4; j++)
            if (k >> j & 1) {
                f[6][j] = edge_sign(f[4][j], f[3][j], f[5][j], f[2][j]);
                f[7][j] = edge_sign(f[0][j], f[5][j], f[1][j], f[4][j]);
                f[8][j] = edge_sign(f[2][j], f[1][j], f[3][j], f[0][j]);
            }
        U = V_LOAD(f[6]);
        V = V_LOAD(f[7]);
        W = V_LOAD(f[8]);
        m = valid &
            M_BITS(M_OR(M_LE(zero, V_MIN(V_MIN(U, V), W)), M_LE(V_MAX(V_MAX(U, V), W), zero)));
        if (!m)
            return 0;
    }
    det = V_ADD(V_ADD(U, V), W);
    T = V_MUL(c->sz, V_ADD(V_ADD(V_MUL(U, akz), V_MUL(V, bkz)), V_MUL(W, ckz)));
    /* t = T / det within (tlo, thi), by det's sign instead of dividing */
    adet = V_ABS(det);
    Ts = V_XORSIGN(T, det);
    m &= ~M_BITS(M_EQ(det, zero)) &
         M_BITS(M_AND(M_GT(Ts, V_MUL(V_SET1(to_f(tmin * r->tsc) - r->tol), adet)),
                      M_LT(Ts, V_MUL(V_SET1(thi), adet))));
    for (k = 0; m; k++, m >>= 1) {
        double th, u, v;
        if ((m & 1) && refine(r, (const double(*)[3])t->dv[bl->first + (uint32_t)k], tmin, *best,
                              any, &th, &u, &v)) {
            *best = th;
            hit->t = th;
            hit->u = u;
            hit->v = v;
            hit->tri = bl->id[k];
            improved = 1;
            if (any) /* blocked: the rest cannot unblock it */
                break;
        }
    }
    return improved;
}

/* the prepared ray *rp (ray_prep's) through the tree */
KATTR static int FN(cast)(const bvh8_tree *t, bvh8_ray *rp, double tmin, double tmax,
                          geom_hit *hit, int any, long *tests)
{
    uint32_t stack[BVH8_STACK], ref = 0;
    float sdist[BVH8_STACK], cull;
    int sp = 0, found = 0, nearx, neary, nearz, farx, fary, farz;
    long ntests = 0;
    double best = tmax;
    bvh8_ray *r = rp;
    FN(tconst) tc;
    N_T ox, oy, oz, ix, iy, iz, fx, fy, fz, vtmin, vcull;
    cull = cull_of(best * r->tsc);
    /* offsets into a node's b of each axis' near and far planes */
    nearx = (r->nx[0] ? 3 : 0) * BVH8_W;
    neary = ((r->nx[1] ? 3 : 0) + 1) * BVH8_W;
    nearz = ((r->nx[2] ? 3 : 0) + 2) * BVH8_W;
    farx = (r->nx[0] ? 0 : 3) * BVH8_W;
    fary = ((r->nx[1] ? 0 : 3) + 1) * BVH8_W;
    farz = ((r->nx[2] ? 0 : 3) + 2) * BVH8_W;
    ox = N_SET1(r->o[0]);
    oy = N_SET1(r->o[1]);
    oz = N_SET1(r->o[2]);
    ix = N_SET1(r->inv[0]);
    iy = N_SET1(r->inv[1]);
    iz = N_SET1(r->inv[2]);
    /* far planes through 1 / d scaled up by more than 1 + 2 gamma(3) (Ize
     * 2013, and the rounding of the product): no box the ray touches fails */
    fx = N_SET1(r->inv[0] * (1.0f + 6 * FLT_EPSILON));
    fy = N_SET1(r->inv[1] * (1.0f + 6 * FLT_EPSILON));
    fz = N_SET1(r->inv[2] * (1.0f + 6 * FLT_EPSILON));
    vtmin = N_SET1(tmin > 0 ? to_f(tmin * r->tsc) * (1 - 4 * FLT_EPSILON) : 0.0f);
    vcull = N_SET1(cull);
    tc.okx = V_SET1(r->o[r->kx]);
    tc.oky = V_SET1(r->o[r->ky]);
    tc.okz = V_SET1(r->o[r->kz]);
    tc.sx = V_SET1(r->sx);
    tc.sy = V_SET1(r->sy);
    tc.sz = V_SET1(r->sz);
    for (;;) {
        if (ref & BVH8_LEAF) {
            const bvh8_block *bl = &t->blocks[ref & BVH8_INDEX],
                             *end = bl + 1 + (ref >> BVH8_NBSHIFT & 7);
            int got = 0;
            for (; bl < end; bl++) {
                ntests += bl->n;
                got |= FN(leaf)(t, bl, r, &tc, tmin, &best, any, hit);
                if (got && any)
                    break;
            }
            if (got) {
                found = 1;
                if (any)
                    break;
                cull = cull_of(best * r->tsc);
                vcull = N_SET1(cull);
            }
        } else {
            const bvh8_node *nd = &t->nodes[ref];
            const uint32_t *child = nd->child;
            float d[BVH8_W];
            int m = 0;
#ifdef NODE8
            const float *b = &nd->b[0][0][0];
            __m256 tn = _mm256_max_ps(
                _mm256_max_ps(_mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(b + nearx), ox), ix),
                              _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(b + neary), oy), iy)),
                _mm256_max_ps(_mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(b + nearz), oz), iz),
                              vtmin));
            __m256 tf = _mm256_min_ps(
                _mm256_min_ps(_mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(b + farx), ox), fx),
                              _mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(b + fary), oy), fy)),
                _mm256_min_ps(_mm256_mul_ps(_mm256_sub_ps(_mm256_loadu_ps(b + farz), oz), fz),
                              vcull));
            m = _mm256_movemask_ps(_mm256_cmp_ps(tn, tf, _CMP_LE_OS));
            _mm256_storeu_ps(d, tn);
#else
            int g;
            for (g = 0; g < BVH8_G; g++) {
                const float *b = &nd->b[0][0][4 * g];
                V4 tn = V_MAX(V_MAX(V_MUL(V_SUB(V_LOAD(b + nearx), ox), ix),
                                    V_MUL(V_SUB(V_LOAD(b + neary), oy), iy)),
                              V_MAX(V_MUL(V_SUB(V_LOAD(b + nearz), oz), iz), vtmin));
                V4 tf = V_MIN(V_MIN(V_MUL(V_SUB(V_LOAD(b + farx), ox), fx),
                                    V_MUL(V_SUB(V_LOAD(b + fary), oy), fy)),
                              V_MIN(V_MUL(V_SUB(V_LOAD(b + farz), oz), fz), vcull));
                m |= M_BITS(M_LE(tn, tf)) << 4 * g;
                V_STORE(d + 4 * g, tn);
            }
#endif
            if (m) {
                int k0 = LOW_BIT(m), rest = m & (m - 1);
                if (!rest) { /* one child: no stack */
                    ref = child[k0];
                    continue;
                }
                if (!(rest & (rest - 1))) { /* two: the farther waits */
                    int k1 = LOW_BIT(rest);
                    int n0 = any || d[k0] <= d[k1];
                    stack[sp] = child[n0 ? k1 : k0];
                    sdist[sp++] = d[n0 ? k1 : k0];
                    PREFETCH_REF(t, stack[sp - 1]);
                    ref = child[n0 ? k0 : k1];
                    continue;
                }
                { /* more: sorted, farthest first onto the stack */
                    float cd[BVH8_W];
                    uint32_t cr[BVH8_W];
                    int nh = 0, k, j;
                    for (; m; m &= m - 1) {
                        k = LOW_BIT(m);
                        cr[nh] = child[k];
                        cd[nh++] = d[k];
                    }
                    if (!any)
                        for (k = 1; k < nh; k++) {
                            float x = cd[k];
                            uint32_t c = cr[k];
                            for (j = k; j > 0 && cd[j - 1] < x; j--) {
                                cd[j] = cd[j - 1];
                                cr[j] = cr[j - 1];
                            }
                            cd[j] = x;
                            cr[j] = c;
                        }
                    for (k = 0; k < nh - 1; k++) {
                        stack[sp] = cr[k];
                        sdist[sp++] = cd[k];
                        PREFETCH_REF(t, cr[k]);
                    }
                    ref = cr[nh - 1];
                    continue;
                }
            }
        }
        do { /* the next box not beyond the nearest hit so far */
            if (!sp)
                goto done;
            sp--;
        } while (sdist[sp] > cull);
        ref = stack[sp];
    }
done:
    if (tests)
        *tests += ntests;
    return found;
}

KATTR static int FN(traverse)(const bvh8_tree *t, mx_vec3 org, mx_vec3 dir, double tmin,
                              double tmax, geom_hit *hit, int any, long *tests)
{
    bvh8_ray r;
    if (!t->ntris || !(tmax > tmin) || !ray_prep(t, org, dir, &r))
        return 0;
    return FN(cast)(t, &r, tmin, tmax, hit, any, tests);
}

/* shadow rays from one origin org along dirs[0..n), each to tmax: blocked[i]
 * whether ray i is (the origin's part of the preparation done once);
 * returns how many are */
KATTR static int FN(occluded_n)(const bvh8_tree *t, mx_vec3 org, const mx_vec3 *dirs, int n,
                                double tmin, double tmax, int *blocked, long *tests)
{
    bvh8_ray r;
    geom_hit h;
    int i, count = 0, origin = t->ntris && tmax > tmin && ray_prep_origin(t, org, &r);
    for (i = 0; i < n; i++) {
        blocked[i] = origin && ray_prep_dir(t, dirs[i], &r) &&
                     FN(cast)(t, &r, tmin, tmax, &h, 1, tests);
        count += blocked[i];
    }
    return count;
}

#undef N_T
#undef N_SET1
