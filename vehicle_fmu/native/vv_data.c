/*
 * vv_data.c - read and check resources/vehicle.bin (layout: FORMAT.md) and lay a
 * vehicle out in one caller-owned block.
 *
 * One parser serves both calls: vv_measure walks the file and counts the bytes of
 * the block; vv_init walks it again and copies the arrays into the block. Every
 * check names the field, the value found and what was expected.
 */
#include "vehicle_core.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

#define MAX_DOFS 4096
#define MAX_CONTACTS 65536
#define MAX_COMPONENTS 4096
#define MAX_COUNT 16777216
#define MAX_SLOTS 64

typedef struct {
    const unsigned char *buf;
    size_t len, pos;
    char *block;            /* NULL while measuring */
    size_t used, cap;
    size_t last;            /* file offset of the array read last */
    char *err;
    size_t errlen;
} reader;

static int fail(reader *rd, const char *fmt, const char *what, double value, const char *expected)
{
    if (rd->err)
        snprintf(rd->err, rd->errlen, fmt, what, value, expected);
    return VV_ERROR;
}

static uint32_t get_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static uint64_t get_u64(const unsigned char *p)
{
    return (uint64_t)get_u32(p) | (uint64_t)get_u32(p + 4) << 32;
}

static double get_f64(const unsigned char *p)
{
    uint64_t u = get_u64(p);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

/* Reserve `bytes` (8-byte aligned) of the block; NULL while measuring. */
static void *take(reader *rd, size_t bytes)
{
    size_t at = (rd->used + 7u) & ~(size_t)7u;
    rd->used = at + bytes;
    if (!rd->block || rd->used > rd->cap)
        return NULL;
    return rd->block + at;
}

static double *take_doubles(reader *rd, size_t count)
{
    return (double *)take(rd, count * sizeof(double));
}

/* Read `count` f64 at the cursor into the block (checked); *out NULL while measuring. */
static int read_doubles(reader *rd, size_t count, const char *what, int finite, const double **out)
{
    if (count > (rd->len - rd->pos) / 8u) {
        if (rd->err)
            snprintf(rd->err, rd->errlen, "file ends inside %s (%zu values expected at byte %zu, "
                     "the file has %zu bytes)", what, count, rd->pos, rd->len);
        return VV_ERROR;
    }
    double *dst = take_doubles(rd, count);
    rd->last = rd->pos;
    for (size_t i = 0; i < count; i++) {
        double v = get_f64(rd->buf + rd->pos + 8u * i);
        if ((finite && !isfinite(v)) || isnan(v)) {
            if (rd->err)
                snprintf(rd->err, rd->errlen, "%s[%zu] = %g: expected a finite number", what, i, v);
            return VV_ERROR;
        }
        if (dst)
            dst[i] = v;
    }
    rd->pos += 8u * count;
    *out = dst;
    return VV_OK;
}

/* value i of the array read last (from the file: valid while measuring too) */
static double val(const reader *rd, size_t i)
{
    return get_f64(rd->buf + rd->last + 8u * i);
}

static int check_range(reader *rd, const char *what, size_t count, double lo, int strict)
{
    for (size_t i = 0; i < count; i++) {
        double v = val(rd, i);
        if (strict ? !(v > lo) : !(v >= lo)) {
            if (rd->err)
                snprintf(rd->err, rd->errlen, "%s[%zu] = %g: expected a value %s %g", what, i, v,
                         strict ? ">" : ">=", lo);
            return VV_ERROR;
        }
    }
    return VV_OK;
}

/* Room for the nonzeros of a rows x cols matrix (NULL while measuring). */
static void take_sparse(reader *rd, vv_sparse *sp, size_t rows, size_t cols)
{
    sp->rows = (int)rows;
    sp->start = (int *)take(rd, (rows + 1) * sizeof(int));
    sp->col = (int *)take(rd, rows * cols * sizeof(int));
    sp->val = take_doubles(rd, rows * cols);
}

static void fill_sparse(vv_sparse *sp, const double *a, size_t cols)
{
    int k = 0;
    for (int i = 0; i < sp->rows; i++) {
        sp->start[i] = k;
        for (size_t j = 0; j < cols; j++) {
            double v = a[(size_t)i * cols + j];
            if (v != 0.0) {
                sp->col[k] = (int)j;
                sp->val[k++] = v;
            }
        }
    }
    sp->start[sp->rows] = k;
}

static int read_component(reader *rd, const vv_vehicle *veh, vv_component *c, int index, double span)
{
    char what[64];
    if (rd->len - rd->pos < 16u) {
        snprintf(what, sizeof what, "component %d", index + 1);
        return fail(rd, "file ends inside the header of %s (%g bytes left, %s)", what,
                    (double)(rd->len - rd->pos), "16 expected");
    }
    const unsigned char *p = rd->buf + rd->pos;
    int32_t type = (int32_t)get_u32(p), count = (int32_t)get_u32(p + 4), stream = (int32_t)get_u32(p + 8);
    rd->pos += 16u;
    snprintf(what, sizeof what, "component %d type", index + 1);
    if (type < VV_COMP_RANDOM || type > VV_COMP_TABLE)
        return fail(rd, "%s = %g: expected 1 (random), 2 (step), 3 (ramp), 4 (cosine bump), 5 (sine) or %s",
                    what, type, "6 (table)");
    static const int n_par[] = {0, 0, 2, 3, 3, 5, 0};
    snprintf(what, sizeof what, "component %d count", index + 1);
    if (n_par[type] && count != n_par[type])
        return fail(rd, "%s = %g: expected %s", what, count, type == VV_COMP_STEP ? "2" : type == VV_COMP_SINE ? "5" : "3");
    if (type == VV_COMP_RANDOM && (count < 1 || count > MAX_COUNT))
        return fail(rd, "%s = %g: expected %s", what, count, "1 .. 16777216 harmonic cells");
    if (type == VV_COMP_TABLE && (count < 2 || count > MAX_COUNT))
        return fail(rd, "%s = %g: expected %s", what, count, "2 .. 16777216 table knots");
    snprintf(what, sizeof what, "component %d stream", index + 1);
    if (stream < 0)
        return fail(rd, "%s = %g: expected %s", what, stream, "an index >= 0");
    vv_component tmp;
    memset(&tmp, 0, sizeof tmp);
    vv_component *cp = c ? c : &tmp;
    cp->type = type;
    cp->count = count;
    cp->stream = stream;
    cp->smoothed = type != VV_COMP_RANDOM && veh->patch_length > 0.0;
    size_t m = (size_t)count;
    char name[64];
    if (type == VV_COMP_RANDOM) {
        snprintf(name, sizeof name, "component %d cell_lo", index + 1);
        if (read_doubles(rd, m, name, 1, &cp->cell_lo) || check_range(rd, name, m, 0.0, 1))
            return VV_ERROR;
        size_t lo_at = rd->last;
        snprintf(name, sizeof name, "component %d cell_width", index + 1);
        if (read_doubles(rd, m, name, 1, &cp->cell_width) || check_range(rd, name, m, 0.0, 1))
            return VV_ERROR;
        /* the shortest block (largest possible frequency) sets the number of slots */
        double fmax = 0.0;
        for (size_t i = 0; i < m; i++) {
            double hi = get_f64(rd->buf + lo_at + 8u * i) + val(rd, i);
            fmax = fmax > hi ? fmax : hi;
        }
        snprintf(name, sizeof name, "component %d amplitude", index + 1);
        if (read_doubles(rd, m, name, 1, &cp->cell_amp) || check_range(rd, name, m, 0.0, 0))
            return VV_ERROR;
        double slots = ceil(span / (VV_BLOCK / (32.0 * fmax))) + 3.0;
        cp->n_slots = slots > MAX_SLOTS ? MAX_SLOTS : (int)slots;
        cp->amp = take_doubles(rd, m);
        cp->freq = take_doubles(rd, m);
        cp->wave = take_doubles(rd, m);
        cp->phase = take_doubles(rd, m);
        cp->amp_wave = take_doubles(rd, m);
        cp->rot_c = take_doubles(rd, m);
        cp->rot_s = take_doubles(rd, m);
        cp->work = take_doubles(rd, 2 * m);
        cp->slots = (vv_block *)take(rd, (size_t)cp->n_slots * sizeof(vv_block));
        for (int k = 0; k < cp->n_slots; k++) {
            double *s = take_doubles(rd, 3u * (VV_BLOCK + 1));
            if (cp->slots) {
                cp->slots[k].valid = 0;
                cp->slots[k].index = 0;
                cp->slots[k].s = s;
                cp->slots[k].z = s ? s + VV_BLOCK + 1 : NULL;
                cp->slots[k].m = s ? s + 2 * (VV_BLOCK + 1) : NULL;
            }
        }
        return VV_OK;
    }
    if (type == VV_COMP_TABLE) {
        snprintf(name, sizeof name, "component %d table s", index + 1);
        if (read_doubles(rd, m, name, 1, &cp->ts))
            return VV_ERROR;
        for (size_t i = 1; i < m; i++)
            if (!(val(rd, i) > val(rd, i - 1)))
                return fail(rd, "%s: s = %g after a smaller or equal s: %s", name, val(rd, i),
                            "strictly increasing knots");
        snprintf(name, sizeof name, "component %d table z", index + 1);
        if (read_doubles(rd, m, name, 1, &cp->tz))
            return VV_ERROR;
        snprintf(name, sizeof name, "component %d table slope", index + 1);
        if (read_doubles(rd, m, name, 1, &cp->tm))
            return VV_ERROR;
        snprintf(name, sizeof name, "component %d table integral", index + 1);
        return read_doubles(rd, m, name, 1, &cp->tcum);
    }
    snprintf(name, sizeof name, "component %d parameters", index + 1);
    if (read_doubles(rd, m, name, type != VV_COMP_SINE, &cp->p))
        return VV_ERROR;
    if (type == VV_COMP_RAMP && !(val(rd, 1) > val(rd, 0)))
        return fail(rd, "%s: ramp end = %g m: %s", name, val(rd, 1), "a value > start");
    if (type == VV_COMP_COSINE_BUMP && !(val(rd, 1) > 0.0))
        return fail(rd, "%s: bump length = %g m: %s", name, val(rd, 1), "a value > 0");
    if (type == VV_COMP_SINE && !(isfinite(val(rd, 0)) && val(rd, 1) > 0.0 && isfinite(val(rd, 1)) &&
                                  isfinite(val(rd, 2))))
        return fail(rd, "%s: sine wavelength = %g m: %s", name, val(rd, 1),
                    "a finite amplitude and phase and a finite wavelength > 0");
    return VV_OK;
}

static int parse(reader *rd, vv_layout *lay, vv_vehicle *veh)
{
    const unsigned char *b = rd->buf;
    if (rd->len < VV_HEADER_BYTES)
        return fail(rd, "%s: the file has %g bytes, %s", "vehicle data", (double)rd->len,
                    "at least 96 (the header) expected");
    if (memcmp(b, VV_MAGIC, 8) != 0)
        return fail(rd, "%s: bad magic (first byte %g), %s", "vehicle data", b[0],
                    "expected \"VBIVEH\\r\\n\" (a vehicle.bin written by vehicle_fmu/native_data.py)");
    if (get_u32(b + 12) != VV_ENDIAN_TAG)
        return fail(rd, "%s: endian tag %g, %s", "vehicle data", (double)get_u32(b + 12),
                    "expected 16909060 (little-endian file)");
    if (get_u32(b + 8) != VV_VERSION)
        return fail(rd, "%s: layout version %g, %s", "vehicle data", (double)get_u32(b + 8),
                    "expected 1 (rebuild the FMU with this vbi-cosim)");
    if (get_u64(b + 16) != (uint64_t)rd->len)
        return fail(rd, "%s: the header says %g bytes, %s", "vehicle data", (double)get_u64(b + 16),
                    "expected the file size (truncated or padded file)");
    int32_t n = (int32_t)get_u32(b + 24), nc = (int32_t)get_u32(b + 28), ns = (int32_t)get_u32(b + 32);
    int32_t ncomp = (int32_t)get_u32(b + 36);
    if (n < 0 || n > MAX_DOFS)
        return fail(rd, "%s = %g: expected %s", "n_dofs", n, "0 .. 4096");
    if (nc < 1 || nc > MAX_CONTACTS)
        return fail(rd, "%s = %g: expected %s", "n_contacts", nc, "1 .. 65536");
    if (ns < 0 || ns > MAX_CONTACTS)
        return fail(rd, "%s = %g: expected %s", "n_suspension", ns, "0 .. 65536");
    if (ncomp < 0 || ncomp > MAX_COMPONENTS)
        return fail(rd, "%s = %g: expected %s", "n_components", ncomp, "0 .. 4096");
    vv_vehicle tmp;
    memset(&tmp, 0, sizeof tmp);
    vv_vehicle *v = veh ? veh : &tmp;
    v->n = n, v->nc = nc, v->ns = ns, v->ncomp = ncomp;
    v->gravity = get_f64(b + 40);
    v->rate = get_f64(b + 48);
    v->max_substep = get_f64(b + 56);
    v->profile_frequency = get_f64(b + 64);
    v->patch_length = get_f64(b + 72);
    if (!isfinite(v->gravity))
        return fail(rd, "%s = %g: expected %s", "gravity", v->gravity, "a finite number (m/s^2)");
    if (!(isfinite(v->rate) && v->rate >= 0.0))
        return fail(rd, "%s = %g: expected %s", "fastest_rate", v->rate, "a finite number >= 0 (1/s)");
    if (!(isfinite(v->max_substep) && v->max_substep > 0.0))
        return fail(rd, "%s = %g: expected %s", "max_substep", v->max_substep, "a finite number > 0 (s)");
    if (!(isfinite(v->profile_frequency) && v->profile_frequency >= 0.0))
        return fail(rd, "%s = %g: expected %s", "profile_frequency", v->profile_frequency,
                    "a finite number >= 0 (cycles/m)");
    if (!(isfinite(v->patch_length) && v->patch_length >= 0.0))
        return fail(rd, "%s = %g: expected %s", "patch_length", v->patch_length, "a finite number >= 0 (m)");
    rd->pos = VV_HEADER_BYTES;
    v->comp = (vv_component *)take(rd, (size_t)ncomp * sizeof(vv_component));
    size_t N = (size_t)n, NC = (size_t)nc, NS = (size_t)ns;
    if (read_doubles(rd, N, "x_flat", 1, &v->x_flat) || read_doubles(rd, N * N, "stiffness", 1, &v->K) ||
        read_doubles(rd, N, "gravity_load", 1, &v->G) || read_doubles(rd, N * 2 * N, "minv_kc", 1, &v->minv_kc) ||
        read_doubles(rd, N, "minv_g", 1, &v->minv_g) || read_doubles(rd, N * NC, "minv_wt", 1, &v->minv_wt) ||
        read_doubles(rd, NC * N, "contact_map", 1, &v->W) || read_doubles(rd, NS * N, "suspension_map", 1, &v->S) ||
        read_doubles(rd, NS, "suspension_stiffness", 1, &v->susp_k) ||
        read_doubles(rd, NS, "suspension_damping", 1, &v->susp_c))
        return VV_ERROR;
    if (NC > (rd->len - rd->pos) / 4u)
        return fail(rd, "file ends inside %s (at byte %g, %s)", "contact_law", (double)rd->pos, "nc int32 expected");
    int32_t *law = (int32_t *)take(rd, NC * sizeof(int32_t));
    for (size_t c = 0; c < NC; c++) {
        int32_t code = (int32_t)get_u32(b + rd->pos + 4u * c);
        char what[48];
        snprintf(what, sizeof what, "contact_law[%zu]", c);
        if (code < VV_LAW_LINEAR || code > VV_LAW_FORCE || (n == 0 && code != VV_LAW_FORCE))
            return fail(rd, "%s = %g: expected %s", what, code,
                        n ? "0 (linear), 1 (hertz) or 2 (force)" : "2 (force: a model without DOFs)");
        if (law)
            law[c] = code;
    }
    v->law = law;
    rd->pos += 4u * NC;
    if (read_doubles(rd, NC, "contact_stiffness", 1, &v->c_stiff) ||
        check_range(rd, "contact_stiffness", NC, 0.0, 0) ||
        read_doubles(rd, NC, "contact_damping", 1, &v->c_damp) ||
        check_range(rd, "contact_damping", NC, 0.0, 0) ||
        read_doubles(rd, NC, "contact_load", 1, &v->c_load) ||
        read_doubles(rd, NC, "contact_offsets", 1, &v->c_offset))
        return VV_ERROR;
    double span = 1.0 + 2.0 * v->patch_length;
    for (size_t c = 0; c < NC; c++)
        span = fabs(val(rd, c)) + 1.0 + 2.0 * v->patch_length > span
                   ? fabs(val(rd, c)) + 1.0 + 2.0 * v->patch_length : span;
    if (
        read_doubles(rd, NC, "contact_mass", 1, &v->c_mass) ||
        check_range(rd, "contact_mass", NC, 0.0, 0))
        return VV_ERROR;
    for (int k = 0; k < ncomp; k++)
        if (read_component(rd, v, v->comp ? &v->comp[k] : NULL, k, span))
            return VV_ERROR;
    if (rd->pos != rd->len)
        return fail(rd, "%s: %g bytes after the last component, %s", "vehicle data",
                    (double)(rd->len - rd->pos), "none expected");
    /* derived per-law coefficients and scratch */
    v->k_lin = take_doubles(rd, NC);
    v->c_lin = take_doubles(rd, NC);
    v->c_hertz = take_doubles(rd, NC);
    v->load = take_doubles(rd, NC);
    double **nc_bufs[] = {&v->r, &v->rd, &v->r2, &v->rd2, &v->r3, &v->rd3, &v->s_buf, &v->F, &v->d, &v->dd,
                          &v->dn, &v->k0, &v->fixed, &v->d_floor, &v->dF};
    for (size_t i = 0; i < sizeof nc_bufs / sizeof nc_bufs[0]; i++)
        *nc_bufs[i] = take_doubles(rd, NC);
    v->z = take_doubles(rd, 2 * N);
    double **n_bufs[] = {&v->a1, &v->a2, &v->a3, &v->a4, &v->x2, &v->v2, &v->x3, &v->v3, &v->x4, &v->v4,
                         &v->b, &v->xs, &v->xn, &v->R, &v->Rn, &v->step};
    for (size_t i = 0; i < sizeof n_bufs / sizeof n_bufs[0]; i++)
        *n_bufs[i] = take_doubles(rd, N);
    v->J = take_doubles(rd, N * N);
    take_sparse(rd, &v->sW, NC, N);
    take_sparse(rd, &v->sKC, N, 2 * N);
    take_sparse(rd, &v->sWt, N, NC);
    v->piv = (int *)take(rd, N * sizeof(int));
    if (veh) {
        v->any_mass = 0;
        for (int c = 0; c < nc; c++) {
            v->k_lin[c] = law[c] == VV_LAW_LINEAR ? v->c_stiff[c] : 0.0;
            v->c_lin[c] = law[c] == VV_LAW_LINEAR ? v->c_damp[c] : 0.0;
            v->c_hertz[c] = law[c] == VV_LAW_HERTZ ? v->c_stiff[c] : 0.0;
            v->load[c] = law[c] == VV_LAW_FORCE ? v->c_load[c] : 0.0;
            v->any_mass |= v->c_mass[c] != 0.0;
        }
        v->seeded = 0;
        v->seed = -1;
        fill_sparse(&v->sW, v->W, N);
        fill_sparse(&v->sKC, v->minv_kc, 2 * N);
        fill_sparse(&v->sWt, v->minv_wt, NC);
    }
    if (lay) {
        lay->n = n, lay->nc = nc, lay->ns = ns, lay->ncomp = ncomp;
        lay->bytes = rd->used + 8u;
    }
    return VV_OK;
}

int vv_measure(const unsigned char *buf, size_t len, vv_layout *out, char *err, size_t errlen)
{
    if (!buf || !out)
        return VV_ERROR;
    reader rd = {buf, len, 0, NULL, 0, 0, 0, err, errlen};
    return parse(&rd, out, NULL);
}

int vv_init(vv_vehicle *veh, void *block, size_t block_bytes, const vv_layout *layout,
            const unsigned char *buf, size_t len, char *err, size_t errlen)
{
    if (!veh || !block || !layout || !buf)
        return VV_ERROR;
    if (block_bytes < layout->bytes) {
        if (err)
            snprintf(err, errlen, "vehicle block of %zu bytes, %zu needed", block_bytes, layout->bytes);
        return VV_ERROR;
    }
    memset(veh, 0, sizeof *veh);
    reader rd = {buf, len, 0, (char *)block, 0, block_bytes, 0, err, errlen};
    vv_layout check;
    if (parse(&rd, &check, veh) != VV_OK)
        return VV_ERROR;
    if (rd.used > block_bytes) {
        if (err)
            snprintf(err, errlen, "vehicle block of %zu bytes, %zu needed", block_bytes, rd.used);
        return VV_ERROR;
    }
    return VV_OK;
}
