/*
 * bridge_core.c - numerics of the modal bridge (see bridge_core.h), the C twin of
 * bridge_fmu/kernels/modal/integrator.py and shapes.py: the same two formulas for
 * the exact modal step, chosen by the same limits, in the same operation order
 * where that is cheap to keep.
 */
#include <math.h>
#include <string.h>

#include "bridge_core.h"

/* Two doubles in one 16-byte vector where GCC or clang target x86 (SSE2 on x86-64): a few hot loops
 * below take two modes per pass through it where the basic-block vectoriser leaves them scalar. Each
 * lane runs the same IEEE operations in the same order as the scalar code elsewhere (no multiply-add,
 * -std=c99 contracts nothing): the same bits on every target. */
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define PAIR_VECTORS 1
typedef double VbiPair __attribute__((vector_size(16)));
static inline __attribute__((always_inline)) VbiPair load_pair(const double *p)
{
    VbiPair v;
    memcpy(&v, p, sizeof v);
    return v;
}
#else
#define PAIR_VECTORS 0
#endif

/* ---- exact modal step ---------------------------------------------------------- */

/* Series branch: exponential of the dimensionless augmented system
 * z = [q, q' h, p h^2, p' h^3], dz/d(t/h) = G z, with
 *     G = [[0, 1, 0, 0], [-theta^2, -2 zeta theta, 1, 0], [0, 0, 0, 1], [0, 0, 0, 0]],
 * E = sum_k G^k / k! (VBI_SERIES_TERMS terms). The product term @ G uses only the
 * non-zero entries of G, summed in the order of a dense product. */
static void series(double theta, double zeta, double h, double out[VBI_MODAL_NCOEF])
{
    const double g10 = -theta * theta, g11 = -2.0 * zeta * theta;
    double E[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
    double T[4][4] = {{1, 0, 0, 0}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}};
    for (int k = 1; k <= VBI_SERIES_TERMS; k++) {
        const double dk = (double)k;
        for (int i = 0; i < 4; i++) {
            const double t0 = T[i][0], t1 = T[i][1], t2 = T[i][2];
            const double n0 = t1 * g10;
            const double n1 = t0 + t1 * g11;
            const double n2 = t1;
            const double n3 = t2;
            T[i][0] = n0 / dk;
            T[i][1] = n1 / dk;
            T[i][2] = n2 / dk;
            T[i][3] = n3 / dk;
            E[i][0] += T[i][0];
            E[i][1] += T[i][1];
            E[i][2] += T[i][2];
            E[i][3] += T[i][3];
        }
    }
    const double h2 = h * h;
    out[0] = E[0][0];
    out[1] = E[0][1] * h;
    out[2] = E[1][0] / h;
    out[3] = E[1][1];
    out[4] = (E[0][2] - E[0][3]) * h2;
    out[5] = (E[1][2] - E[1][3]) * h;
    out[6] = E[0][3] * h2;
    out[7] = E[1][3] * h;
}

static double sinc(double x)
{
    return x == 0.0 ? 1.0 : sin(x) / x;
}

static double sinhc(double x)
{
    if (x < 1e-3) {
        const double x2 = x * x;
        return 1.0 + x2 / 6.0 + x2 * x2 / 120.0;
    }
    return sinh(fmin(x, 700.0)) / x;
}

/* Closed form: homogeneous transition e^{-zeta theta} (C, S) with C = cos x | cosh x and
 * S = sin x / x | sinh x / x, x = theta sqrt|1 - zeta^2|, plus the particular solution
 * of a linear load; exponentials combined before evaluation for strong overdamping. */
static void closed_form(double w, double zeta, double h, double out[VBI_MODAL_NCOEF])
{
    const double theta = w * h;
    const double zt = zeta * theta;
    const double disc = 1.0 - zeta * zeta;
    const double x = theta * sqrt(fabs(disc));
    double EC, ES;
    if (disc >= 0.0) {
        const double e = exp(-zt);
        EC = e * cos(x);
        ES = e * sinc(x);
    } else if (x < 0.1) {
        const double e = exp(-zt);
        EC = e * cosh(x);
        ES = e * sinhc(x);
    } else {
        const double e_plus = exp(fmin(x - zt, 0.0)); /* x < zeta theta for zeta > 1 */
        const double e_minus = exp(-x - zt);
        EC = 0.5 * (e_plus + e_minus);
        ES = (e_plus - e_minus) / (2.0 * x);
    }
    const double a11 = EC + zt * ES;
    const double a12 = h * ES;
    const double a21 = -w * theta * ES;
    const double a22 = EC - zt * ES;
    const double w2 = w * w;
    /* particular solution q_p = a + b t for p = p0 + r t: b = r / w^2, a = p0 / w^2 - 2 zeta r / w^3 */
    const double u_q = (1.0 - a11) / w2;
    const double u_v = -a21 / w2;
    const double w_q = -2.0 * zeta / (w2 * w) * (1.0 - a11) + (h - a12) / w2;
    const double w_v = -2.0 * zeta / (w2 * w) * (-a21) + (1.0 - a22) / w2;
    const double c1q = w_q / h, c1v = w_v / h;
    out[0] = a11;
    out[1] = a12;
    out[2] = a21;
    out[3] = a22;
    out[4] = u_q - c1q;
    out[5] = u_v - c1v;
    out[6] = c1q;
    out[7] = c1v;
}

void vbi_modal_coefficients(size_t n, const double *omega, const double *zeta, double h, double *coef)
{
    for (size_t j = 0; j < n; j++) {
        double c[VBI_MODAL_NCOEF];
        const double theta = omega[j] * h;
        if (theta <= VBI_SERIES_THETA_MAX && 2.0 * zeta[j] * theta <= VBI_SERIES_DAMPING_THETA_MAX)
            series(theta, zeta[j], h, c);
        else
            closed_form(omega[j], zeta[j], h, c);
        for (int k = 0; k < VBI_MODAL_NCOEF; k++)
            coef[(size_t)k * n + j] = c[k];
    }
}

/* integrator.py modal_step: ((a11 q + a12 qd) + c0q p0) + c1q p1 */
#define MODAL_STEP_OF(j)                                                           \
    do {                                                                           \
        q1[j] = a11[j] * q[j] + a12[j] * qd[j] + c0q[j] * p0[j] + c1q[j] * p1[j];  \
        qd1[j] = a21[j] * q[j] + a22[j] * qd[j] + c0v[j] * p0[j] + c1v[j] * p1[j]; \
    } while (0)

void vbi_modal_step(size_t n, const double *restrict coef, const double *restrict q, const double *restrict qd,
                    const double *restrict p0, const double *restrict p1, double *restrict q1, double *restrict qd1)
{
    vbi_modal_step_block(n, 0, n, coef, q, qd, p0, p1, q1, qd1);
}

double vbi_modal_acceleration(size_t n, const double *restrict two_zeta_omega, const double *restrict omega2,
                              const double *restrict q, const double *restrict qd, const double *restrict p,
                              double *restrict qdd)
{
    /* the finiteness probe as in vbi_all_finite: 0 x is 0 for a finite x, NaN otherwise; lane i of z
     * sums the modes j + i */
    double z[2] = {0.0, 0.0};
    size_t j = 0;
#if PAIR_VECTORS
    VbiPair zp = {0.0, 0.0};
    for (; j + 1 < n; j += 2) {
        const VbiPair qj = load_pair(q + j), vj = load_pair(qd + j);
        const VbiPair a = load_pair(p + j) - load_pair(two_zeta_omega + j) * vj - load_pair(omega2 + j) * qj;
        memcpy(qdd + j, &a, sizeof a);
        zp += (0.0 * qj + 0.0 * vj) + 0.0 * a;
    }
    z[0] = zp[0];
    z[1] = zp[1];
#else
    for (; j + 1 < n; j += 2)
        for (int i = 0; i < 2; i++) {
            qdd[j + i] = p[j + i] - two_zeta_omega[j + i] * qd[j + i] - omega2[j + i] * q[j + i];
            z[i] += (0.0 * q[j + i] + 0.0 * qd[j + i]) + 0.0 * qdd[j + i];
        }
#endif
    if (j < n) {
        qdd[j] = p[j] - two_zeta_omega[j] * qd[j] - omega2[j] * q[j];
        z[0] += (0.0 * q[j] + 0.0 * qd[j]) + 0.0 * qdd[j];
    }
    return z[0] + z[1];
}

/* ---- shapes along a path ------------------------------------------------------- */

int vbi_path_locate(const VbiPathShapes *path, double s, size_t hint, size_t *seg, double *x)
{
    const size_t ns = path->n_segments;
    const double *b = path->breaks;
    if (!(s >= b[0] && s <= b[ns]))
        return 0;
    size_t i;
    if (hint < ns && (hint == 0 || b[hint] <= s) && (hint == ns - 1 || s < b[hint + 1])) {
        i = hint;
    } else {
        /* the largest i in [0, ns - 1] with i == 0 or b[i] <= s */
        size_t lo = 0, hi = ns - 1;
        while (lo < hi) {
            const size_t mid = lo + (hi - lo + 1) / 2;
            if (b[mid] <= s)
                lo = mid;
            else
                hi = mid - 1;
        }
        i = lo;
    }
    *seg = i;
    *x = s - b[i];
    return 1;
}

/* The loops over modes below take two modes per pass (j, j + 1) with a scalar tail: the
 * compiler's basic-block vectoriser packs each pair into one 16-byte SIMD operation at -O2
 * (a plain loop over an unknown count is left scalar there), and every value is computed
 * with the same expression as a one-mode loop, so the results do not depend on it. */

/* The hottest loops (the step's forces and contact dots, the shape rows) exist twice where GCC or
 * clang target x86: as compiled for the platform's baseline (SSE2 on x86-64) and with
 * target("avx2,fma"), chosen per call by the CPU (__builtin_cpu_supports, which also asks whether the
 * OS saves the wide registers). The exchange step's kernels (vbi_contact_loads, vbi_contact_dots)
 * round each multiply-add once (fma) where the CPU has FMA and twice on the baseline: the two give
 * results that differ in the last bits, each the same on every call, and every caller that must
 * reproduce a step's numbers (the compliance's end values, the forces before the first step) calls
 * the same kernels. vbi_shape_rows runs the same IEEE operations on both (no FMA, and -std=c99
 * contracts nothing): the same bits. */
#if defined(__GNUC__) && (defined(__x86_64__) || defined(__i386__))
#define WIDE_KERNELS 1
#define WIDE_TARGET __attribute__((target("avx2,fma")))
#define WIDE_CPU() (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma"))
#define BODY static inline __attribute__((always_inline)) /* compiled into each caller, for its target */
#else
#define WIDE_KERNELS 0
#define BODY static inline
#endif

/* The public function `name` calling name##_body(fused, args...) (static inline): compiled twice
 * where wide, fused = 1 (fma) for the wide target only. */
#if WIDE_KERNELS
#define DISPATCH(name, params, ...)            \
    WIDE_TARGET static void name##_wide params \
    {                                          \
        name##_body(1, __VA_ARGS__);           \
    }                                          \
    static void name##_base params             \
    {                                          \
        name##_body(0, __VA_ARGS__);           \
    }                                          \
    void name params                           \
    {                                          \
        if (WIDE_CPU())                        \
            name##_wide(__VA_ARGS__);          \
        else                                   \
            name##_base(__VA_ARGS__);          \
    }
#else
#define DISPATCH(name, params, ...)  \
    void name params                 \
    {                                \
        name##_body(0, __VA_ARGS__); \
    }
#endif

/* a b + c, rounded once where fused (a constant of each compiled copy) */
#define MADD(a, b, c) (fused ? fma((a), (b), (c)) : (a) * (b) + (c))

/* phi, dphi, ddphi of mode j at x from the segment's four coefficient rows. */
#define SHAPE_ROWS_OF(j)                                        \
    do {                                                        \
        phi[j] = ((c3[j] * x + c2[j]) * x + c1[j]) * x + c0[j]; \
        dphi[j] = (3.0 * c3[j] * x + 2.0 * c2[j]) * x + c1[j];  \
        ddphi[j] = 6.0 * c3[j] * x + 2.0 * c2[j];               \
    } while (0)

BODY void vbi_shape_rows_body(int fused, size_t n, const double *restrict seg_coef, double x, double *restrict phi,
                              double *restrict dphi, double *restrict ddphi)
{
    (void)fused; /* no multiply-add here: the same bits on every target */
    const double *c0 = seg_coef, *c1 = seg_coef + n, *c2 = seg_coef + 2 * n, *c3 = seg_coef + 3 * n;
    size_t j = 0;
    for (; j + 3 < n; j += 4) { /* four modes per pass: one 32-byte operation where wide */
        SHAPE_ROWS_OF(j);
        SHAPE_ROWS_OF(j + 1);
        SHAPE_ROWS_OF(j + 2);
        SHAPE_ROWS_OF(j + 3);
    }
    for (; j + 1 < n; j += 2) {
        SHAPE_ROWS_OF(j);
        SHAPE_ROWS_OF(j + 1);
    }
    if (j < n)
        SHAPE_ROWS_OF(j);
}

DISPATCH(vbi_shape_rows,
         (size_t n, const double *restrict seg_coef, double x, double *restrict phi, double *restrict dphi,
          double *restrict ddphi),
         n, seg_coef, x, phi, dphi, ddphi)

/* The modal step of the modes jb <= j < jb + m, two modes per pass in pairs (VbiPair: the basic-block
 * vectoriser leaves this many streams scalar): each lane MODAL_STEP_OF's operations in its order. Only
 * the baseline copy (no target with FMA, where a build that contracts, as fmpy's CMake build of the
 * sources does, would fuse them): the same bits from every build. */
#if PAIR_VECTORS
#define MODAL_STEP_PAIR(j)                                                                                    \
    do {                                                                                                      \
        const VbiPair qj = load_pair(q + (j)), vj = load_pair(qd + (j));                                      \
        const VbiPair f0 = load_pair(p0 + (j)), f1 = load_pair(p1 + (j));                                     \
        const VbiPair x = load_pair(a11 + (j)) * qj + load_pair(a12 + (j)) * vj + load_pair(c0q + (j)) * f0 + \
                          load_pair(c1q + (j)) * f1;                                                          \
        const VbiPair y = load_pair(a21 + (j)) * qj + load_pair(a22 + (j)) * vj + load_pair(c0v + (j)) * f0 + \
                          load_pair(c1v + (j)) * f1;                                                          \
        memcpy(q1 + (j), &x, sizeof x);                                                                       \
        memcpy(qd1 + (j), &y, sizeof y);                                                                      \
    } while (0)
#else
#define MODAL_STEP_PAIR(j)      \
    do {                        \
        MODAL_STEP_OF(j);       \
        MODAL_STEP_OF((j) + 1); \
    } while (0)
#endif

void vbi_modal_step_block(size_t n, size_t jb, size_t m, const double *restrict coef, const double *restrict q,
                          const double *restrict qd, const double *restrict p0, const double *restrict p1,
                          double *restrict q1, double *restrict qd1)
{
    const double *a11 = coef, *a12 = coef + n, *a21 = coef + 2 * n, *a22 = coef + 3 * n;
    const double *c0q = coef + 4 * n, *c0v = coef + 5 * n, *c1q = coef + 6 * n, *c1v = coef + 7 * n;
    size_t j = jb;
    for (; j + 1 < jb + m; j += 2)
        MODAL_STEP_PAIR(j);
    if (j < jb + m)
        MODAL_STEP_OF(j);
}

void vbi_shape_values(size_t n, const double *restrict seg_coef, double x, double *restrict phi)
{
    const double *c0 = seg_coef, *c1 = seg_coef + n, *c2 = seg_coef + 2 * n, *c3 = seg_coef + 3 * n;
    size_t j = 0;
    for (; j + 1 < n; j += 2) {
        phi[j] = ((c3[j] * x + c2[j]) * x + c1[j]) * x + c0[j];
        phi[j + 1] = ((c3[j + 1] * x + c2[j + 1]) * x + c1[j + 1]) * x + c0[j + 1];
    }
    if (j < n)
        phi[j] = ((c3[j] * x + c2[j]) * x + c1[j]) * x + c0[j];
}

/* ---- the exchange step's kernels over all contacts ------------------------------ */

/* Both run over blocks of VBI_MODE_BLOCK modes, every contact over one block before the next: a
 * block's q, qd, qdd (or p0, p1) stay in the first-level cache while the contacts' coefficients
 * stream past them. Every mode gets the same expression, and every sum the same order, as in one
 * pass over all modes per contact: blocking changes no bit. */

/* phi_j(x) by Horner on the rows c0..c3 */
#define PHI_AT(j, x) MADD(MADD(MADD(c3[j], (x), c2[j]), (x), c1[j]), (x), c0[j])

/* p[j] += F phi_j(x) over the modes j < m of a block, the rows at seg_coef `stride` apart */
BODY void shape_load_body(int fused, size_t m, size_t stride, const double *restrict seg_coef, double x, double F,
                          double *restrict p)
{
    const double *c0 = seg_coef, *c1 = seg_coef + stride, *c2 = seg_coef + 2 * stride, *c3 = seg_coef + 3 * stride;
    size_t j = 0;
    for (; j + 3 < m; j += 4) /* four modes per pass: one 32-byte operation where wide */
        for (int i = 0; i < 4; i++)
            p[j + i] = MADD(F, PHI_AT(j + i, x), p[j + i]);
    for (; j < m; j++)
        p[j] = MADD(F, PHI_AT(j, x), p[j]);
}

/* both ends of a contact's step on one segment in one pass over its rows (the numbers of two
 * shape_load_body calls) */
BODY void step_loads_body(int fused, size_t m, size_t stride, const double *restrict seg_coef, double x0, double F0,
                          double x1, double F1, double *restrict p0, double *restrict p1)
{
    const double *c0 = seg_coef, *c1 = seg_coef + stride, *c2 = seg_coef + 2 * stride, *c3 = seg_coef + 3 * stride;
    size_t j = 0;
    for (; j + 3 < m; j += 4)
        for (int i = 0; i < 4; i++) {
            p0[j + i] = MADD(F0, PHI_AT(j + i, x0), p0[j + i]);
            p1[j + i] = MADD(F1, PHI_AT(j + i, x1), p1[j + i]);
        }
    for (; j < m; j++) {
        p0[j] = MADD(F0, PHI_AT(j, x0), p0[j]);
        p1[j] = MADD(F1, PHI_AT(j, x1), p1[j]);
    }
}

BODY void vbi_contact_loads_block_body(int fused, size_t n, size_t jb, size_t m, size_t nc,
                                       const VbiContactLoad *restrict loads, double *restrict p0, double *restrict p1)
{
    for (size_t k = 0; k < nc; k++) {
        const VbiContactLoad *L = &loads[k];
        if (L->c0 && L->c0 == L->c1) {
            step_loads_body(fused, m, n, L->c0 + jb, L->x0, L->F0, L->x1, L->F1, p0 + jb, p1 + jb);
            continue;
        }
        if (L->c0)
            shape_load_body(fused, m, n, L->c0 + jb, L->x0, L->F0, p0 + jb);
        if (L->c1)
            shape_load_body(fused, m, n, L->c1 + jb, L->x1, L->F1, p1 + jb);
    }
}

DISPATCH(vbi_contact_loads_block,
         (size_t n, size_t jb, size_t m, size_t nc, const VbiContactLoad *restrict loads, double *restrict p0,
          double *restrict p1),
         n, jb, m, nc, loads, p0, p1)

size_t vbi_mode_block(size_t n, size_t jb)
{
    return n - jb < VBI_MODE_BLOCK ? n - jb : VBI_MODE_BLOCK;
}

/* The blocks from the last to the first: the contact dots (which run from the first) leave their last
 * blocks' coefficients in the cache, where this starts, and this its first blocks, where the next dots
 * start (each mode's sum over the contacts is the same in any block order). */
void vbi_contact_loads(size_t n, size_t nc, const VbiContactLoad *restrict loads, double *restrict p0,
                       double *restrict p1)
{
    for (size_t jb = (n - 1) / VBI_MODE_BLOCK * VBI_MODE_BLOCK; jb < n; jb -= VBI_MODE_BLOCK)
        vbi_contact_loads_block(n, jb, vbi_mode_block(n, jb), nc, loads, p0, p1);
}

/* mode j's twelve products c_k q, c_k qd, c_k qdd (k = 0..3) into the partial sums A[.][L] of lane L */
#define COEF_DOTS_OF(A, j, L)                     \
    do {                                          \
        A[0][L] = MADD(c0[j], q[j], A[0][L]);     \
        A[1][L] = MADD(c0[j], qd[j], A[1][L]);    \
        A[2][L] = MADD(c0[j], qdd[j], A[2][L]);   \
        A[3][L] = MADD(c1[j], q[j], A[3][L]);     \
        A[4][L] = MADD(c1[j], qd[j], A[4][L]);    \
        A[5][L] = MADD(c1[j], qdd[j], A[5][L]);   \
        A[6][L] = MADD(c2[j], q[j], A[6][L]);     \
        A[7][L] = MADD(c2[j], qd[j], A[7][L]);    \
        A[8][L] = MADD(c2[j], qdd[j], A[8][L]);   \
        A[9][L] = MADD(c3[j], q[j], A[9][L]);     \
        A[10][L] = MADD(c3[j], qd[j], A[10][L]);  \
        A[11][L] = MADD(c3[j], qdd[j], A[11][L]); \
    } while (0)

/* The partial sums a of one contact over the modes j < m of one block (m a multiple of 4 but in the
 * last block): mode j in lane j mod 4, from zero in the first block (first), else from a. */
BODY void coef_dots_body(int fused, size_t m, size_t stride, const double *restrict seg_coef, const double *restrict q,
                         const double *restrict qd, const double *restrict qdd, int first, double a[12][4])
{
    const double *c0 = seg_coef, *c1 = seg_coef + stride, *c2 = seg_coef + 2 * stride, *c3 = seg_coef + 3 * stride;
    double s[12][4]; /* in registers while the block lasts */
    for (int i = 0; i < 12; i++)
        for (int l = 0; l < 4; l++)
            s[i][l] = first ? 0.0 : a[i][l];
    size_t j = 0;
    for (; j + 3 < m; j += 4)
        for (int i = 0; i < 4; i++)
            COEF_DOTS_OF(s, j + i, i);
    for (int i = 0; j < m; j++, i++)
        COEF_DOTS_OF(s, j, i);
    for (int i = 0; i < 12; i++)
        for (int l = 0; l < 4; l++)
            a[i][l] = s[i][l];
}

BODY void vbi_contact_dots_block_body(int fused, size_t n, size_t jb, size_t m, size_t nc,
                                      const VbiContactAt *restrict at, const double *restrict q,
                                      const double *restrict qd, const double *restrict qdd, double *restrict sums)
{
    double(*a)[12][4] = (double(*)[12][4])sums;
    for (size_t k = 0; k < nc; k++)
        if (at[k].coef)
            coef_dots_body(fused, m, n, at[k].coef + jb, q + jb, qd + jb, qdd + jb, jb == 0, a[k]);
}

DISPATCH(vbi_contact_dots_block,
         (size_t n, size_t jb, size_t m, size_t nc, const VbiContactAt *restrict at, const double *restrict q,
          const double *restrict qd, const double *restrict qdd, double *restrict sums),
         n, jb, m, nc, at, q, qd, qdd, sums)

BODY void vbi_contact_dots_finish_body(int fused, size_t nc, const VbiContactAt *restrict at,
                                       const double *restrict sums, double *restrict out)
{
    const double(*a)[12][4] = (const double(*)[12][4])sums;
    for (size_t k = 0; k < nc; k++) {
        /* d[3 k + v] = c_k . (q, qd, qdd)[v], its lanes added pairwise, (0 + 1) + (2 + 3); then
         * phi = sum_k c_k x^k, phi' = sum_k k c_k x^(k - 1), phi'' = 2 c_2 + 6 c_3 x */
        if (!at[k].coef)
            continue;
        double d[12], *o = out + 6 * k;
        const double x = at[k].x;
        for (int i = 0; i < 12; i++)
            d[i] = (a[k][i][0] + a[k][i][1]) + (a[k][i][2] + a[k][i][3]);
        for (int v = 0; v < 3; v++)
            o[v] = MADD(MADD(MADD(d[9 + v], x, d[6 + v]), x, d[3 + v]), x, d[v]);
        for (int v = 0; v < 2; v++)
            o[3 + v] = MADD(MADD(3.0 * d[9 + v], x, 2.0 * d[6 + v]), x, d[3 + v]);
        o[5] = MADD(6.0 * d[9], x, 2.0 * d[6]);
    }
}

DISPATCH(vbi_contact_dots_finish,
         (size_t nc, const VbiContactAt *restrict at, const double *restrict sums, double *restrict out), nc, at, sums,
         out)

void vbi_contact_dots(size_t n, size_t nc, const VbiContactAt *restrict at, const double *restrict q,
                      const double *restrict qd, const double *restrict qdd, double *restrict sums,
                      double *restrict out)
{
    for (size_t jb = 0; jb < n; jb += VBI_MODE_BLOCK)
        vbi_contact_dots_block(n, jb, vbi_mode_block(n, jb), nc, at, q, qd, qdd, sums);
    vbi_contact_dots_finish(nc, at, sums, out);
}

void vbi_axpy(size_t n, double a, const double *restrict x, double *restrict y)
{
    size_t j = 0;
    for (; j + 1 < n; j += 2) {
        y[j] += a * x[j];
        y[j + 1] += a * x[j + 1];
    }
    if (j < n)
        y[j] += a * x[j];
}

double vbi_dot(size_t n, const double *restrict a, const double *restrict b)
{
    double s[2] = {0.0, 0.0}; /* lane i sums the products j + i */
    size_t j = 0;
#if PAIR_VECTORS
    VbiPair sp = {0.0, 0.0};
    for (; j + 1 < n; j += 2)
        sp += load_pair(a + j) * load_pair(b + j);
    s[0] = sp[0];
    s[1] = sp[1];
#else
    for (; j + 1 < n; j += 2)
        for (int i = 0; i < 2; i++)
            s[i] += a[j + i] * b[j + i];
#endif
    if (j < n)
        s[0] += a[j] * b[j];
    return s[0] + s[1];
}

void vbi_contact_outputs(const double dots[6], double v, double *uz, double *duz, double *dduz)
{
    *uz = dots[0];
    *duz = dots[1] + v * dots[3];
    *dduz = dots[2] + 2.0 * v * dots[4] + v * v * dots[5];
}

int vbi_all_finite(size_t n, const double *x)
{
    /* 0 x is 0 for every finite x and NaN for an infinity or a NaN, which no sum of zeros hides:
     * four lanes of sums, no branch per value (packed where the compiler can) */
    double s[4] = {0.0, 0.0, 0.0, 0.0};
    size_t j = 0;
    for (; j + 3 < n; j += 4)
        for (int i = 0; i < 4; i++)
            s[i] += 0.0 * x[j + i];
    for (; j < n; j++)
        s[0] += 0.0 * x[j];
    return (s[0] + s[1]) + (s[2] + s[3]) == 0.0;
}
