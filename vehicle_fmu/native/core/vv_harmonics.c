/*
 * vv_harmonics.c - random profiles: the seeded generator and the tabulated harmonic
 * sum; the C twin of vehicle_kernels/irregularity/harmonics.py (the reference; FORMAT.md gives
 * the formulas both implement).
 *
 * A random component is drawn from the seed with splitmix64 and tabulated in blocks
 * that are filled when first touched and kept in a few direct-mapped slots (a block
 * is a pure function of s, so the slots are no part of the simulation state).
 */
#include "vehicle_core.h"
#include "vv_internal.h"

#include <math.h>
#include <stdio.h>

static const double TWO_PI = 6.283185307179586; /* 2 * numpy.pi, exactly */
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
    return (double)(x >> 11) * (1.0 / 9007199254740992.0); /* 2^-53 */
}

static double sinc(double x) /* numpy.sinc */
{
    double y = PI * x;
    if (y == 0.0)
        y = 2.220446049250313e-16;
    return sin(y) / y;
}

int vv_seed(VvVehicle *veh, int64_t seed, char *err, size_t errlen)
{
    if (!veh)
        return VV_ERROR;
    if (seed < 0) {
        if (err)
            snprintf(err, errlen, "irregularity.seed = %lld: expected an integer >= 0", (long long)seed);
        return VV_ERROR;
    }
    for (int c = 0; c < veh->ncomp; c++) {
        VvComponent *cp = &veh->comp[c];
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
            cp->amp[i] =
                veh->patch_length > 0.0 ? cp->cell_amp[i] * sinc(cp->freq[i] * veh->patch_length) : cp->cell_amp[i];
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

/* --- harmonic blocks (harmonics.block_table) ------------------------------------------ */

static void fill_block(VvComponent *c, VvBlock *blk, int64_t b)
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

static VvBlock *block_for(VvComponent *c, double x, int *guess)
{
    double span = c->ds * VV_BLOCK;
    double q = floor(x / span);
    int64_t b = (int64_t)q; /* |x| <= VV_MAX_POSITION: in range */
    int64_t k = b % c->n_slots;
    if (k < 0)
        k += c->n_slots;
    VvBlock *blk = &c->slots[k];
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

/* Height and slope of random component c at x (its table), NaN where x cannot be indexed. */
void vv_harmonic_eval(VvComponent *c, double x, double *r, double *d)
{
    if (!indexable(x)) {
        *r = *d = NAN;
        return;
    }
    int g;
    VvBlock *blk = block_for(c, x, &g);
    VvTableRef tb = {blk->s, blk->z, blk->m, VV_BLOCK + 1};
    vv_table_eval(&tb, x, g, r, d);
}

double vv_harmonic_curvature(VvComponent *c, double x)
{
    if (!indexable(x))
        return NAN;
    int g;
    VvBlock *blk = block_for(c, x, &g);
    VvTableRef tb = {blk->s, blk->z, blk->m, VV_BLOCK + 1};
    return vv_table_curvature(&tb, x, g);
}
