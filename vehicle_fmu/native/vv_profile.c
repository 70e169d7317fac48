/*
 * vv_profile.c - track irregularity r(s): the C twin of vehicle_kernels/irregularity.py
 * and vehicle_kernels/harmonics.py (the reference; FORMAT.md says what both do).
 *
 * Shapes and tables are evaluated with the operation order of the numpy code, so
 * both backends agree to the last bit or two. Random components are drawn from the
 * seed with splitmix64 and tabulated in blocks that are filled when first touched
 * and kept in a few direct-mapped slots (a block is a pure function of s, so the
 * slots are no part of the simulation state).
 */
#include "vehicle_core.h"

#include <math.h>
#include <stdio.h>

static const double TWO_PI = 6.283185307179586;     /* 2 * numpy.pi, exactly */
static const double PI = 3.141592653589793;

/* --- generator ---------------------------------------------------------------------- */

uint64_t vv_splitmix64_mix(uint64_t z)
{
    z ^= z >> 30;
    z *= UINT64_C(0xBF58476D1CE4E5B9);
    z ^= z >> 27;
    z *= UINT64_C(0x94D049BB133111EB);
    return z ^ (z >> 31);
}

uint64_t vv_stream_state(uint64_t seed, uint64_t stream)
{
    return vv_splitmix64_mix(vv_splitmix64_mix(seed) + stream);
}

double vv_uniform(uint64_t state0, uint64_t draw)
{
    uint64_t x = vv_splitmix64_mix(state0 + draw * UINT64_C(0x9E3779B97F4A7C15));
    return (double)(x >> 11) * (1.0 / 9007199254740992.0);     /* 2^-53 */
}

static double sinc(double x)     /* numpy.sinc */
{
    double y = PI * x;
    if (y == 0.0)
        y = 2.220446049250313e-16;
    return sin(y) / y;
}

int vv_seed(vv_vehicle *veh, int64_t seed, char *err, size_t errlen)
{
    if (!veh)
        return VV_ERROR;
    if (seed < 0) {
        if (err)
            snprintf(err, errlen, "irregularity.seed = %lld: expected an integer >= 0", (long long)seed);
        return VV_ERROR;
    }
    for (int c = 0; c < veh->ncomp; c++) {
        vv_component *cp = &veh->comp[c];
        if (cp->type != VV_COMP_RANDOM)
            continue;
        int m = cp->count;
        uint64_t s0 = vv_stream_state((uint64_t)seed, (uint64_t)cp->stream);
        double fmax = 0.0;
        for (int i = 0; i < m; i++) {
            double u = vv_uniform(s0, (uint64_t)i + 1u);
            double ph = vv_uniform(s0, (uint64_t)(m + i) + 1u);
            cp->freq[i] = cp->cell_lo[i] + (0.25 + 0.5 * u) * cp->cell_width[i];
            cp->phase[i] = TWO_PI * ph;
            cp->wave[i] = TWO_PI * cp->freq[i];
            cp->amp[i] = veh->patch_length > 0.0 ? cp->cell_amp[i] * sinc(cp->freq[i] * veh->patch_length)
                                                : cp->cell_amp[i];
            cp->amp_wave[i] = cp->amp[i] * cp->wave[i];
            if (i == 0 || cp->freq[i] > fmax)
                fmax = cp->freq[i];
        }
        cp->ds = m ? 1.0 / (32.0 * fmax) : 1.0;
        for (int i = 0; i < m; i++) {
            cp->rot_c[i] = cos(cp->wave[i] * cp->ds);
            cp->rot_s[i] = sin(cp->wave[i] * cp->ds);
        }
        for (int k = 0; k < cp->n_slots; k++)
            cp->slots[k].valid = 0;
    }
    veh->seed = seed;
    veh->seeded = 1;
    return VV_OK;
}

/* --- tables (irregularity.Tabulated) ------------------------------------------------- */

typedef struct { const double *s, *z, *m; int n; } table_ref;

/* i = searchsorted(s, x, 'right') - 1 clipped to [0, n - 2]; the guess is checked. */
static int locate(const table_ref *t, double x, int guess, double *h, double *u)
{
    int lo, hi;
    if (guess >= 0 && guess <= t->n - 2 && t->s[guess] <= x && x < t->s[guess + 1]) {
        lo = guess;
    } else {
        lo = -1;
        hi = t->n;           /* invariant: s[lo] <= x < s[hi] (s[-1] = -inf, s[n] = +inf) */
        while (hi - lo > 1) {
            int mid = lo + (hi - lo) / 2;
            if (t->s[mid] <= x)
                lo = mid;
            else
                hi = mid;
        }
    }
    if (lo < 0)
        lo = 0;
    if (lo > t->n - 2)
        lo = t->n - 2;
    *h = t->s[lo + 1] - t->s[lo];
    double v = (x - t->s[lo]) / *h;
    v = v < 0.0 ? 0.0 : v;                /* numpy.clip: NaN stays NaN */
    *u = v > 1.0 ? 1.0 : v;
    return lo;
}

static int outside(const table_ref *t, double x)
{
    return x < t->s[0] || x > t->s[t->n - 1];
}

static void table_eval(const table_ref *tb, double x, int guess, double *r, double *slope)
{
    double h, t;
    int i = locate(tb, x, guess, &h, &t);
    double z0 = tb->z[i], z1 = tb->z[i + 1], m0 = tb->m[i] * h, m1 = tb->m[i + 1] * h;
    double t2 = t * t, t3 = t * t * t;
    *r = (2 * t3 - 3 * t2 + 1) * z0 + (t3 - 2 * t2 + t) * m0 + (-2 * t3 + 3 * t2) * z1 + (t3 - t2) * m1;
    double dr = ((6 * t2 - 6 * t) * z0 + (3 * t2 - 4 * t + 1) * m0 + (-6 * t2 + 6 * t) * z1
                 + (3 * t2 - 2 * t) * m1) / h;
    *slope = outside(tb, x) ? 0.0 : dr;
}

static double table_curvature(const table_ref *tb, double x, int guess)
{
    double h, t;
    int i = locate(tb, x, guess, &h, &t);
    double z0 = tb->z[i], z1 = tb->z[i + 1], m0 = tb->m[i] * h, m1 = tb->m[i + 1] * h;
    double c = ((12 * t - 6) * z0 + (6 * t - 4) * m0 + (6 - 12 * t) * z1 + (6 * t - 2) * m1) / (h * h);
    return outside(tb, x) ? 0.0 : c;
}

static double table_integral(const table_ref *tb, const double *cum, double x)
{
    double h, t;
    int i = locate(tb, x, -1, &h, &t);
    double z0 = tb->z[i], z1 = tb->z[i + 1], m0 = tb->m[i] * h, m1 = tb->m[i + 1] * h;
    double t2 = t * t, t3 = pow(t, 3.0), t4 = pow(t, 4.0);
    double part = h * ((t - t3 + t4 / 2) * z0 + (t2 / 2 - 2 * t3 / 3 + t4 / 4) * m0
                       + (t3 - t4 / 2) * z1 + (-t3 / 3 + t4 / 4) * m1);
    double inner = cum[i] + part;
    int n = tb->n;
    return inner + (x < tb->s[0] ? (x - tb->s[0]) * tb->z[0] : 0.0)
           + (x > tb->s[n - 1] ? (x - tb->s[n - 1]) * tb->z[n - 1] : 0.0);
}

/* --- harmonic blocks (harmonics.block_table) ------------------------------------------ */

static void fill_block(vv_component *c, vv_block *blk, int64_t b)
{
    const int m = c->count;
    const double ds = c->ds;
    for (int j = 0; j <= VV_BLOCK; j++) {
        blk->s[j] = (double)(b * VV_BLOCK + j) * ds;
    }
    double *cs = c->work, *sn = c->work + m;
    const double *amp = c->amp, *aw = c->amp_wave, *rc = c->rot_c, *rs = c->rot_s;
    for (int a = 0; a <= VV_BLOCK; a += VV_ANCHOR) {
        for (int i = 0; i < m; i++) {
            double ph = blk->s[a] * c->wave[i] + c->phase[i];
            cs[i] = cos(ph);
            sn[i] = sin(ph);
        }
        int last = a == VV_BLOCK ? a : a + VV_ANCHOR - 1;
        for (int j = a; j <= last; j++) {
            /* two harmonics per pass with their own partial sums (the adds need not wait
             * for each other); each harmonic is advanced by ds once it has been summed */
            double r0 = 0.0, r1 = 0.0, d0 = 0.0, d1 = 0.0;
            int i = 0;
            for (; i + 2 <= m; i += 2) {
                double c0 = cs[i], s0 = sn[i], c1 = cs[i + 1], s1 = sn[i + 1];
                r0 += amp[i] * c0;
                d0 += aw[i] * s0;
                r1 += amp[i + 1] * c1;
                d1 += aw[i + 1] * s1;
                cs[i] = c0 * rc[i] - s0 * rs[i];
                sn[i] = s0 * rc[i] + c0 * rs[i];
                cs[i + 1] = c1 * rc[i + 1] - s1 * rs[i + 1];
                sn[i + 1] = s1 * rc[i + 1] + c1 * rs[i + 1];
            }
            if (i < m) {
                double c0 = cs[i], s0 = sn[i];
                r0 += amp[i] * c0;
                d0 += aw[i] * s0;
                cs[i] = c0 * rc[i] - s0 * rs[i];
                sn[i] = s0 * rc[i] + c0 * rs[i];
            }
            blk->z[j] = r0 + r1;
            blk->m[j] = -(d0 + d1);
        }
    }
    blk->index = b;
    blk->valid = 1;
}

static vv_block *block_for(vv_component *c, double x, int *guess)
{
    double span = c->ds * VV_BLOCK;
    double q = floor(x / span);
    int64_t b = (int64_t)q;           /* |x| <= VV_MAX_POSITION: in range */
    int64_t k = b % c->n_slots;
    if (k < 0)
        k += c->n_slots;
    vv_block *blk = &c->slots[k];
    if (!blk->valid || blk->index != b)
        fill_block(c, blk, b);
    long g = (long)floor((x - blk->s[0]) / c->ds);
    *guess = g < 0 ? 0 : (g > VV_BLOCK - 1 ? VV_BLOCK - 1 : (int)g);
    return blk;
}

/* A position the tables can index: finite and not absurdly far. NaN gives NaN. */
static int indexable(double x)
{
    return fabs(x) <= VV_MAX_POSITION;
}

void vv_harmonic_exact(const vv_component *c, double x, double *r, double *slope)
{
    double rr = 0.0, dd = 0.0;
    for (int i = 0; i < c->count; i++) {
        double ph = x * c->wave[i] + c->phase[i];
        rr += c->amp[i] * cos(ph);
        dd += (c->amp[i] * c->wave[i]) * sin(ph);
    }
    *r = rr;
    *slope = -dd;
}

/* --- one component: value, slope, curvature, antiderivative ---------------------------- */

static void base_eval(vv_component *c, double x, double *r, double *d)
{
    const double *p = c->p;
    switch (c->type) {
    case VV_COMP_RANDOM: {
        if (!indexable(x)) {
            *r = *d = NAN;
            return;
        }
        int g;
        vv_block *blk = block_for(c, x, &g);
        table_ref tb = {blk->s, blk->z, blk->m, VV_BLOCK + 1};
        table_eval(&tb, x, g, r, d);
        return;
    }
    case VV_COMP_STEP:
        *r = x >= p[0] ? p[1] : 0.0;
        *d = 0.0;
        return;
    case VV_COMP_RAMP: {
        double L = p[1] - p[0];
        double u = (x - p[0]) / L;
        u = u < 0.0 ? 0.0 : u;
        u = u > 1.0 ? 1.0 : u;
        *d = (x >= p[0] && x < p[1]) ? p[2] / L : 0.0;
        *r = p[2] * u;
        return;
    }
    case VV_COMP_COSINE_BUMP: {
        double k = TWO_PI / p[1];
        int in = x >= p[0] && x <= p[0] + p[1];
        double ph = k * (x - p[0]);
        *r = in ? 0.5 * p[2] * (1 - cos(ph)) : 0.0;
        *d = in ? 0.5 * p[2] * k * sin(ph) : 0.0;
        return;
    }
    case VV_COMP_SINE: {
        double k = TWO_PI / p[1];
        double s0 = isinf(p[3]) ? 0.0 : p[3];
        int in = x >= p[3] && x <= p[4];
        double ph = TWO_PI * (x - s0) / p[1] + p[2];
        *r = in ? p[0] * sin(ph) : 0.0;
        *d = in ? p[0] * k * cos(ph) : 0.0;
        return;
    }
    case VV_COMP_TABLE: {
        table_ref tb = {c->ts, c->tz, c->tm, c->count};
        table_eval(&tb, x, -1, r, d);
        return;
    }
    default:
        *r = *d = 0.0;
    }
}

static double base_curvature(vv_component *c, double x)
{
    const double *p = c->p;
    switch (c->type) {
    case VV_COMP_RANDOM: {
        if (!indexable(x))
            return NAN;
        int g;
        vv_block *blk = block_for(c, x, &g);
        table_ref tb = {blk->s, blk->z, blk->m, VV_BLOCK + 1};
        return table_curvature(&tb, x, g);
    }
    case VV_COMP_COSINE_BUMP: {
        double k = TWO_PI / p[1];
        int in = x >= p[0] && x <= p[0] + p[1];
        return in ? 0.5 * p[2] * k * k * cos(k * (x - p[0])) : 0.0;
    }
    case VV_COMP_SINE: {
        double k = TWO_PI / p[1];
        double s0 = isinf(p[3]) ? 0.0 : p[3];
        int in = x >= p[3] && x <= p[4];
        return in ? -p[0] * k * k * sin(TWO_PI * (x - s0) / p[1] + p[2]) : 0.0;
    }
    case VV_COMP_TABLE: {
        table_ref tb = {c->ts, c->tz, c->tm, c->count};
        return table_curvature(&tb, x, -1);
    }
    default:
        return 0.0;
    }
}

static double base_integral(const vv_component *c, double x)
{
    const double *p = c->p;
    switch (c->type) {
    case VV_COMP_STEP:
        return p[1] * (x - p[0] > 0.0 ? x - p[0] : 0.0);
    case VV_COMP_RAMP: {
        double L = p[1] - p[0];
        double u = (x - p[0]) / L;
        u = u < 0.0 ? 0.0 : u;
        u = u > 1.0 ? 1.0 : u;
        return p[2] * (0.5 * L * (u * u) + (x - p[1] > 0.0 ? x - p[1] : 0.0));
    }
    case VV_COMP_COSINE_BUMP: {
        double k = TWO_PI / p[1];
        double u = x - p[0];
        u = u < 0.0 ? 0.0 : u;
        u = u > p[1] ? p[1] : u;
        return 0.5 * p[2] * (u - sin(k * u) / k);
    }
    case VV_COMP_SINE: {
        double k = TWO_PI / p[1];
        double s0 = isinf(p[3]) ? 0.0 : p[3];
        double u = x < p[3] ? p[3] : x;
        u = u > p[4] ? p[4] : u;
        double lo = isinf(p[3]) ? 0.0 : -p[0] / k * cos(TWO_PI * (p[3] - s0) / p[1] + p[2]);
        return -p[0] / k * cos(TWO_PI * (u - s0) / p[1] + p[2]) - lo;
    }
    case VV_COMP_TABLE: {
        table_ref tb = {c->ts, c->tz, c->tm, c->count};
        return table_integral(&tb, c->tcum, x);
    }
    default:
        return 0.0;
    }
}

/* A component as the profile sees it: patch-averaged shapes (PatchAverage). */
static void comp_eval(vv_component *c, double L, double x, double *r, double *d)
{
    if (!c->smoothed) {
        base_eval(c, x, r, d);
        return;
    }
    double h = 0.5 * L, rp, rm, dp, dm;
    *r = (base_integral(c, x + h) - base_integral(c, x - h)) / L;
    base_eval(c, x + h, &rp, &dp);
    base_eval(c, x - h, &rm, &dm);
    *d = (rp - rm) / L;
}

static double comp_curvature(vv_component *c, double L, double x)
{
    if (!c->smoothed)
        return base_curvature(c, x);
    double h = 0.5 * L, rp, rm, dp, dm;
    base_eval(c, x + h, &rp, &dp);
    base_eval(c, x - h, &rm, &dm);
    return (dp - dm) / L;
}

void vv_profile_eval(vv_vehicle *veh, double x, double *r, double *slope)
{
    if (veh->ncomp == 0) {
        *r = 0.0;
        *slope = 0.0;
        return;
    }
    if (veh->ncomp == 1) {
        comp_eval(&veh->comp[0], veh->patch_length, x, r, slope);
        return;
    }
    double rr = 0.0, dd = 0.0;
    for (int c = 0; c < veh->ncomp; c++) {
        double pr, pd;
        comp_eval(&veh->comp[c], veh->patch_length, x, &pr, &pd);
        rr += pr;
        dd += pd;
    }
    *r = rr;
    *slope = dd;
}

double vv_profile_curvature(vv_vehicle *veh, double x)
{
    if (veh->ncomp == 0)
        return 0.0;
    if (veh->ncomp == 1)
        return comp_curvature(&veh->comp[0], veh->patch_length, x);
    double cc = 0.0;
    for (int c = 0; c < veh->ncomp; c++)
        cc += comp_curvature(&veh->comp[c], veh->patch_length, x);
    return cc;
}
