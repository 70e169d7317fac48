/*
 * vv_data.c - read and check resources/vehicle.bin (layout: FORMAT.md) and lay a
 * vehicle out in one caller-owned block.
 *
 * One parser serves both calls: vv_measure walks the file and counts the bytes of
 * the block; vv_init walks it again and copies the arrays into the block. Every
 * check names the field, the value found and what was expected.
 */
#include "vv_reader.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* Room for the nonzeros of a rows x cols matrix (NULL while measuring). */
static void take_sparse(VvReader *rd, VvSparse *sp, size_t rows, size_t cols)
{
    sp->rows = (int)rows;
    sp->start = (int *)vv_take(rd, (rows + 1) * sizeof(int));
    sp->col = (int *)vv_take(rd, rows * cols * sizeof(int));
    sp->val = vv_take_doubles(rd, rows * cols);
}

static void fill_sparse(VvSparse *sp, const double *a, size_t cols)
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

static int parse(VvReader *rd, VvLayout *lay, VvVehicle *veh)
{
    const unsigned char *b = rd->buf;
    if (rd->len < VV_HEADER_BYTES)
        return vv_rd_fail(rd, "%s: the file has %g bytes, %s", "vehicle data", (double)rd->len,
                          "at least 96 (the header) expected");
    if (memcmp(b, VV_MAGIC, 8) != 0)
        return vv_rd_fail(rd, "%s: bad magic (first byte %g), %s", "vehicle data", b[0],
                          "expected \"VBIVEH\\r\\n\" (a vehicle.bin written by vehicle_fmu/native_data.py)");
    if (vbi_le_u32(b + 12) != VV_ENDIAN_TAG)
        return vv_rd_fail(rd, "%s: endian tag %g, %s", "vehicle data", (double)vbi_le_u32(b + 12),
                          "expected 16909060 (little-endian file)");
    if (vbi_le_u32(b + 8) != VV_VERSION)
        return vv_rd_fail(rd, "%s: layout version %g, %s", "vehicle data", (double)vbi_le_u32(b + 8),
                          "expected 2 (rebuild the FMU with this vbi-cosim)");
    if (vbi_le_u64(b + 16) != (uint64_t)rd->len)
        return vv_rd_fail(rd, "%s: the header says %g bytes, %s", "vehicle data", (double)vbi_le_u64(b + 16),
                          "expected the file size (truncated or padded file)");
    int32_t n = (int32_t)vbi_le_u32(b + 24), nc = (int32_t)vbi_le_u32(b + 28), ns = (int32_t)vbi_le_u32(b + 32);
    int32_t ncomp = (int32_t)vbi_le_u32(b + 36);
    if (n < 0 || n > MAX_DOFS)
        return vv_rd_fail(rd, "%s = %g: expected %s", "n_dofs", n, "0 .. 4096");
    if (nc < 1 || nc > MAX_CONTACTS)
        return vv_rd_fail(rd, "%s = %g: expected %s", "n_contacts", nc, "1 .. 65536");
    if (ns < 0 || ns > MAX_CONTACTS)
        return vv_rd_fail(rd, "%s = %g: expected %s", "n_suspension", ns, "0 .. 65536");
    if (ncomp < 0 || ncomp > MAX_COMPONENTS)
        return vv_rd_fail(rd, "%s = %g: expected %s", "n_components", ncomp, "0 .. 4096");
    uint32_t ntrack = vbi_le_u32(b + 88), flags = vbi_le_u32(b + 92);
    if (ntrack < 1 || ntrack > MAX_CONTACTS)
        return vv_rd_fail(rd, "%s = %g: expected %s", "n_tracks", (double)ntrack, "1 .. 65536");
    if (flags & ~(uint32_t)(VV_FLAG_HORIZONTAL | VV_FLAG_IMPLICIT))
        return vv_rd_fail(rd, "%s = %g: expected %s", "flags", (double)flags,
                          "0 .. 3 (bit 0 horizontal forces, bit 1 implicit contacts)");
    VvVehicle tmp;
    memset(&tmp, 0, sizeof tmp);
    VvVehicle *v = veh ? veh : &tmp;
    v->n = n, v->nc = nc, v->ns = ns, v->ncomp = ncomp, v->ntrack = (int)ntrack, v->flags = (int)flags;
    v->gravity = vbi_le_f64(b + 40);
    v->rate = vbi_le_f64(b + 48);
    v->max_substep = vbi_le_f64(b + 56);
    v->profile_frequency = vbi_le_f64(b + 64);
    v->patch_length = vbi_le_f64(b + 72);
    v->weight = vbi_le_f64(b + 80);
    if (!isfinite(v->gravity))
        return vv_rd_fail(rd, "%s = %g: expected %s", "gravity", v->gravity, "a finite number (m/s^2)");
    if (!(isfinite(v->rate) && v->rate >= 0.0))
        return vv_rd_fail(rd, "%s = %g: expected %s", "fastest_rate", v->rate, "a finite number >= 0 (1/s)");
    if (!(isfinite(v->max_substep) && v->max_substep > 0.0))
        return vv_rd_fail(rd, "%s = %g: expected %s", "max_substep", v->max_substep, "a finite number > 0 (s)");
    if (!(isfinite(v->profile_frequency) && v->profile_frequency >= 0.0))
        return vv_rd_fail(rd, "%s = %g: expected %s", "profile_frequency", v->profile_frequency,
                          "a finite number >= 0 (cycles/m)");
    if (!(isfinite(v->patch_length) && v->patch_length >= 0.0))
        return vv_rd_fail(rd, "%s = %g: expected %s", "patch_length", v->patch_length, "a finite number >= 0 (m)");
    rd->pos = VV_HEADER_BYTES;
    v->comp = (VvComponent *)vv_take(rd, (size_t)ncomp * sizeof(VvComponent));
    size_t N = (size_t)n, NC = (size_t)nc, NS = (size_t)ns;
    if (vv_read_doubles(rd, N, "x_flat", 1, &v->x_flat) || vv_read_doubles(rd, N * N, "stiffness", 1, &v->K) ||
        vv_read_doubles(rd, N, "gravity_load", 1, &v->G) || vv_read_doubles(rd, N * 2 * N, "minv_kc", 1, &v->minv_kc) ||
        vv_read_doubles(rd, N, "minv_g", 1, &v->minv_g) || vv_read_doubles(rd, N * NC, "minv_wt", 1, &v->minv_wt) ||
        vv_read_doubles(rd, NC * N, "contact_map", 1, &v->W) ||
        vv_read_doubles(rd, NS * N, "suspension_map", 1, &v->S) ||
        vv_read_doubles(rd, NS, "suspension_stiffness", 1, &v->susp_k) ||
        vv_read_doubles(rd, NS, "suspension_damping", 1, &v->susp_c))
        return VV_ERROR;
    if (NC > (rd->len - rd->pos) / 4u)
        return vv_rd_fail(rd, "file ends inside %s (at byte %g, %s)", "contact_law", (double)rd->pos,
                          "nc int32 expected");
    int32_t *law = (int32_t *)vv_take(rd, NC * sizeof(int32_t));
    for (size_t c = 0; c < NC; c++) {
        int32_t code = (int32_t)vbi_le_u32(b + rd->pos + 4u * c);
        char what[48];
        snprintf(what, sizeof what, "contact_law[%zu]", c);
        if (code < VV_LAW_LINEAR || code > VV_LAW_FORCE || (n == 0 && code != VV_LAW_FORCE))
            return vv_rd_fail(rd, "%s = %g: expected %s", what, code,
                              n ? "0 (linear), 1 (hertz) or 2 (force)" : "2 (force: a model without DOFs)");
        if (law)
            law[c] = code;
    }
    v->law = law;
    rd->pos += 4u * NC;
    if (vv_read_doubles(rd, NC, "contact_stiffness", 1, &v->c_stiff) ||
        vv_check_range(rd, "contact_stiffness", NC, 0.0, 0) ||
        vv_read_doubles(rd, NC, "contact_damping", 1, &v->c_damp) ||
        vv_check_range(rd, "contact_damping", NC, 0.0, 0) || vv_read_doubles(rd, NC, "contact_load", 1, &v->c_load) ||
        vv_read_doubles(rd, NC, "contact_offsets", 1, &v->c_offset))
        return VV_ERROR;
    double span = 1.0 + 2.0 * v->patch_length;
    for (size_t c = 0; c < NC; c++)
        span = fabs(vv_val(rd, c)) + 1.0 + 2.0 * v->patch_length > span
                   ? fabs(vv_val(rd, c)) + 1.0 + 2.0 * v->patch_length
                   : span;
    if (vv_read_doubles(rd, NC, "contact_mass", 1, &v->c_mass) || vv_check_range(rd, "contact_mass", NC, 0.0, 0))
        return VV_ERROR;
    if (NC > (rd->len - rd->pos) / 4u)
        return vv_rd_fail(rd, "file ends inside %s (at byte %g, %s)", "contact_track", (double)rd->pos,
                          "nc int32 expected");
    int32_t *track = (int32_t *)vv_take(rd, NC * sizeof(int32_t));
    for (size_t c = 0; c < NC; c++) {
        int32_t t = (int32_t)vbi_le_u32(b + rd->pos + 4u * c);
        char what[48];
        snprintf(what, sizeof what, "contact_track[%zu]", c);
        if (t < 0 || t >= (int32_t)ntrack)
            return vv_rd_fail(rd, "%s = %g: expected %s", what, t, "a track 0 .. n_tracks - 1");
        if (track)
            track[c] = t;
    }
    v->c_track = track;
    rd->pos += 4u * NC;
    if (vv_read_doubles(rd, N, "longitudinal_load", 1, &v->P) || vv_read_doubles(rd, N, "minv_p", 1, &v->minv_p) ||
        vv_read_doubles(rd, NC, "contact_longitudinal", 1, &v->c_long) ||
        vv_check_range(rd, "contact_longitudinal", NC, 0.0, 0))
        return VV_ERROR;
    v->track_start = (int *)vv_take(rd, (ntrack + 1u) * sizeof(int));
    int last_track = 0;
    for (int k = 0; k < ncomp; k++) {
        size_t at = rd->pos;
        if (vv_read_component(rd, v, v->comp ? &v->comp[k] : NULL, k, span))
            return VV_ERROR;
        int t = (int)vbi_le_u32(b + at + 12u);
        if (t < last_track)
            return vv_rd_fail(rd, "component %s: track %g after a higher track, %s", "order", t,
                              "the components grouped by track in increasing order");
        last_track = t;
    }
    if (rd->pos != rd->len)
        return vv_rd_fail(rd, "%s: %g bytes after the last component, %s", "vehicle data", (double)(rd->len - rd->pos),
                          "none expected");
    /* derived per-law coefficients and scratch */
    v->k_lin = vv_take_doubles(rd, NC);
    v->c_lin = vv_take_doubles(rd, NC);
    v->c_hertz = vv_take_doubles(rd, NC);
    v->load = vv_take_doubles(rd, NC);
    double **nc_bufs[] = {&v->r, &v->rd, &v->r2, &v->rd2, &v->r3,    &v->rd3,     &v->s_buf, &v->F,
                          &v->d, &v->dd, &v->dn, &v->k0,  &v->fixed, &v->d_floor, &v->dF};
    for (size_t i = 0; i < sizeof nc_bufs / sizeof nc_bufs[0]; i++)
        *nc_bufs[i] = vv_take_doubles(rd, NC);
    v->z = vv_take_doubles(rd, 2 * N);
    v->g_eff = vv_take_doubles(rd, N);
    double **n_bufs[] = {&v->a1, &v->a2, &v->a3, &v->a4, &v->x2, &v->v2, &v->x3, &v->v3,
                         &v->x4, &v->v4, &v->b,  &v->xs, &v->xn, &v->R,  &v->Rn, &v->step};
    for (size_t i = 0; i < sizeof n_bufs / sizeof n_bufs[0]; i++)
        *n_bufs[i] = vv_take_doubles(rd, N);
    v->J = vv_take_doubles(rd, N * N);
    take_sparse(rd, &v->sW, NC, N);
    take_sparse(rd, &v->sKC, N, 2 * N);
    take_sparse(rd, &v->sWt, N, NC);
    v->piv = (int *)vv_take(rd, N * sizeof(int));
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
        v->load_transfer = 0;
        for (int k = 0; k < n; k++)
            v->load_transfer |= v->P[k] != 0.0;
        for (uint32_t t = 0; t <= ntrack; t++)
            v->track_start[t] = 0;
        for (int k = 0; k < ncomp; k++)
            v->track_start[v->comp[k].track + 1]++;
        for (uint32_t t = 0; t < ntrack; t++)
            v->track_start[t + 1] += v->track_start[t];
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

int vv_measure(const unsigned char *buf, size_t len, VvLayout *out, char *err, size_t errlen)
{
    if (!buf || !out)
        return VV_ERROR;
    VvReader rd = {buf, len, 0, NULL, 0, 0, 0, err, errlen};
    return parse(&rd, out, NULL);
}

int vv_init(VvVehicle *veh, void *block, size_t block_bytes, const VvLayout *layout, const unsigned char *buf,
            size_t len, char *err, size_t errlen)
{
    if (!veh || !block || !layout || !buf)
        return VV_ERROR;
    if (block_bytes < layout->bytes) {
        if (err)
            snprintf(err, errlen, "vehicle block of %zu bytes, %zu needed", block_bytes, layout->bytes);
        return VV_ERROR;
    }
    memset(veh, 0, sizeof *veh);
    VvReader rd = {buf, len, 0, (char *)block, 0, block_bytes, 0, err, errlen};
    VvLayout check;
    if (parse(&rd, &check, veh) != VV_OK)
        return VV_ERROR;
    if (rd.used > block_bytes) {
        if (err)
            snprintf(err, errlen, "vehicle block of %zu bytes, %zu needed", block_bytes, rd.used);
        return VV_ERROR;
    }
    return VV_OK;
}
