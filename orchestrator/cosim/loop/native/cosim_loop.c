/*
 * cosim_loop.c - one exchange step and the run: Jacobi and Gauss-Seidel advances, the
 * settle sweep, the finiteness check, the history and the recording.
 *
 * A step from t_n = t0 + n h to t_{n+1} = t0 + (n + 1) h (times never accumulated; the
 * FMUs step by the difference of the two, which is exact in floating point, so their
 * clocks land on t_{n+1}); with last_step set, the last one ends at t_last (stop_time
 * not a multiple of h) and is recorded:
 *
 *   advance    the scheme sets each FMU's inputs for the interval (the stencil's value
 *              and slope over the history) and steps the FMUs
 *   settle     every connected input := its source's output at t_{n+1}, level by level
 *              along the declared feedthrough (an algebraic loop: swept to a fixed point)
 *   check      every interface value finite; then the history: y_{n+1} pushed, the
 *              running max |y| updated
 *   record     every `every` steps one row
 *
 *   energy     per contact the power each side saw, summed (cosim_energy.c); a residual
 *              over the limit stops the run after the step (its results kept)
 *
 * Adaptive steps (VbiCosim.adaptive) run the same advance, settle, check and record
 * under the step controller of cosim_adaptive.c, with the interval's own stencil
 * weights (weights_now) and rejection through the FMU state functions.
 */
#include <math.h>
#include <string.h>

#include "cosim_internal.h"

size_t vbi_cosim_size(void)
{
    return sizeof(VbiCosim);
}

int32_t vbi_cosim_abi(void)
{
    return VBI_COSIM_ABI;
}

static int32_t usable(VbiCosim *p)
{
    if (p == NULL)
        return VBI_BAD_PLAN;
    if (p->valid != VBI_VALID) {
        strncpy(p->error.message, "the plan was not validated (vbi_cosim_validate)", VBI_MESSAGE - 1);
        p->error.outcome = VBI_BAD_PLAN;
        return VBI_BAD_PLAN;
    }
    p->error.outcome = VBI_OK;
    return VBI_OK;
}

/* -- settling ------------------------------------------------------------------------ */
/* A source group and the recorded Reals of its FMU in one fmi2GetReal (VbiCosim.level_records). */
static int32_t get_with_row(VbiCosim *p, const VbiGroup *grp, const VbiGroup *both, double *row, double time)
{
    const VbiFmu *f = &p->fmus[both->fmu];
    double *buf = scratch(p, SCR_BUF);
    int32_t rc =
        cosim_fmi(p, f->get_real(f->component, both->vrs, (size_t)both->n, buf), VBI_F_GET_REAL, both->fmu, time);
    if (rc != VBI_OK)
        return rc;
    for (int32_t k = 0; k < grp->n; ++k)
        p->y[both->index[k]] = buf[k];
    for (int32_t k = grp->n; k < both->n; ++k)
        row[both->index[k]] = buf[k];
    return VBI_OK;
}

static int32_t sweep(VbiCosim *p, int32_t level, int reuse, double *row, double time)
{
    int32_t rc;
    const int32_t s0 = p->level_src_start[level], sn = p->level_src_count[level];
    const int32_t t0 = p->level_tgt_start[level], tn = p->level_tgt_count[level];
    for (int32_t g = s0; g < s0 + sn; ++g) {
        const VbiGroup *grp = &p->level_groups[g];
        if (reuse && p->level_reuse[g]) {
            for (int32_t k = 0; k < grp->n; ++k)
                p->y[grp->index[k]] = p->stack[grp->index[k]];
        } else if (row != NULL && p->level_records[g].n > 0) {
            if ((rc = get_with_row(p, grp, &p->level_records[g], row, time)) != VBI_OK)
                return rc;
        } else if ((rc = cosim_get(p, grp, p->y, time)) != VBI_OK) {
            return rc;
        }
    }
    for (int32_t g = t0; g < t0 + tn; ++g)
        if ((rc = cosim_set(p, &p->level_groups[g], p->y, 1.0, time)) != VBI_OK)
            return rc;
    return VBI_OK;
}

static int settled(const VbiCosim *p, const double *before)
{
    for (int32_t j = 0; j < p->n_conn; ++j) {
        double mag = fabs(p->y[j]);
        /* as numpy's maximum: a NaN magnitude stays NaN, and the comparison fails */
        double floor_ = isnan(mag) ? mag : (mag > 1e-300 ? mag : 1e-300);
        if (!(fabs(p->y[j] - before[j]) <= p->loop_tolerance * floor_))
            return 0;
    }
    return 1;
}

int32_t cosim_settle(VbiCosim *p, int reuse, double *row, double time)
{
    if (p->level_records == NULL)
        row = NULL;
    int32_t rc;
    for (int32_t l = 0; l < p->n_levels; ++l) {
        if (p->loop && l == p->n_levels - 1) {
            double *before = scratch(p, SCR_BEFORE);
            for (int32_t pass = 0; pass < p->loop_passes; ++pass) {
                memcpy(before, p->y, sizeof(double) * (size_t)p->n_conn);
                if ((rc = sweep(p, l, 0, NULL, time)) != VBI_OK)
                    return rc;
                if (settled(p, before))
                    break;
            }
        } else if ((rc = sweep(p, l, reuse && l == 0, row, time)) != VBI_OK) {
            return rc;
        }
    }
    return VBI_OK;
}

/* Every interface value finite, then the history pushed (y_{n+1} into rows 0 and 1, the
 * older rows down one) and the running max |y| updated: one pass. A non-finite value
 * stops the run (the history is then of no further use). */
int32_t cosim_check_and_push(VbiCosim *p, double time)
{
    const size_t nc = (size_t)p->n_conn;
    double *s0 = p->stack, *s1 = s0 + nc, *s2 = s1 + nc, *s3 = s2 + nc;
    for (size_t j = 0; j < nc; ++j) {
        const double v = p->y[j];
        if (!isfinite(v)) {
            p->error.value = v;
            return cosim_fail(p, VBI_NONFINITE_INTERFACE, -1, (int32_t)j, time);
        }
        s3[j] = s2[j];
        s2[j] = s1[j];
        s1[j] = v;
        s0[j] = v;
        if (fabs(v) > p->scale[j])
            p->scale[j] = fabs(v);
    }
    if (p->available < VBI_HISTORY)
        p->available += 1;
    return VBI_OK;
}

/* -- recording ----------------------------------------------------------------------- */
int32_t cosim_record_row(VbiCosim *p, int merged, double time)
{
    if (p->rows >= p->row_capacity)
        return cosim_fail(p, VBI_RECORD_FULL, -1, -1, time);
    double *row = p->data + (size_t)p->rows * (size_t)p->n_columns;
    double *buf = scratch(p, SCR_BUF);
    int32_t rc;
    for (int32_t g = 0; g < p->n_record_groups; ++g) {
        const VbiGroup *grp = &p->record_groups[g];
        const VbiFmu *f = &p->fmus[grp->fmu];
        if (grp->n == 0 || (merged && p->record_merged != NULL && p->record_merged[g]))
            continue;
        switch (p->record_types[g]) {
        case VBI_REAL:
            rc = cosim_fmi(p, f->get_real(f->component, grp->vrs, (size_t)grp->n, buf), VBI_F_GET_REAL, grp->fmu, time);
            for (int32_t k = 0; rc == VBI_OK && k < grp->n; ++k)
                row[grp->index[k]] = buf[k];
            break;
        case VBI_INTEGER:
            rc = cosim_fmi(p, f->get_integer(f->component, grp->vrs, (size_t)grp->n, p->iscratch), VBI_F_GET_INTEGER,
                           grp->fmu, time);
            for (int32_t k = 0; rc == VBI_OK && k < grp->n; ++k)
                row[grp->index[k]] = (double)p->iscratch[k];
            break;
        case VBI_BOOLEAN:
            rc = cosim_fmi(p, f->get_boolean(f->component, grp->vrs, (size_t)grp->n, p->iscratch), VBI_F_GET_BOOLEAN,
                           grp->fmu, time);
            for (int32_t k = 0; rc == VBI_OK && k < grp->n; ++k)
                row[grp->index[k]] = p->iscratch[k] != fmi2False ? 1.0 : 0.0;
            break;
        default: /* FMI 3.0 Float32 and sized integers */
            rc = cosim_fmi(p, f->get_typed(f->component, p->record_types[g], grp->vrs, (size_t)grp->n, buf),
                           VBI_F_GET_TYPED, grp->fmu, time);
            for (int32_t k = 0; rc == VBI_OK && k < grp->n; ++k)
                row[grp->index[k]] = buf[k];
            break;
        }
        if (rc != VBI_OK)
            return rc;
    }
    for (int32_t c = 0; c < p->n_columns; ++c) {
        if (p->column_from_conn[c] >= 0)
            row[c] = p->y[p->column_from_conn[c]];
    }
    for (int32_t c = 0; c < p->n_columns; ++c) {
        if (!isfinite(row[c])) {
            p->error.value = row[c];
            return cosim_fail(p, VBI_NONFINITE_RECORD, -1, c, time);
        }
    }
    cosim_energy_row(p, p->rows);
    if (p->row_times != NULL)
        p->row_times[p->rows] = time;
    p->rows += 1;
    return VBI_OK;
}

/* -- the schemes' advances ---------------------------------------------------------- */
static int32_t advance_jacobi(VbiCosim *p, double t, double h, int skip)
{
    int32_t rc;
    for (int32_t i = 0; i < p->n_fmus; ++i)
        if ((rc = cosim_set_inputs(p, i, t, skip)) != VBI_OK)
            return rc;
    for (int32_t i = 0; i < p->n_fmus; ++i)
        if ((rc = cosim_do_step(p, i, t, h, fmi2True)) != VBI_OK)
            return rc;
    return VBI_OK;
}

/* FMUs step one after another; later ones interpolate the new outputs (stack row 0) of
 * earlier ones, read right after their step. */
static int32_t advance_gauss_seidel(VbiCosim *p, double t, double h, int skip)
{
    int32_t rc;
    for (int32_t k = 0; k < p->n_fmus; ++k) {
        const int32_t i = p->order[k];
        if (p->targets[i].n > 0 && (rc = cosim_set_inputs(p, i, t, skip)) != VBI_OK)
            return rc;
        if ((rc = cosim_do_step(p, i, t, h, fmi2True)) != VBI_OK)
            return rc;
        if (p->feeds_later[i] && (rc = cosim_get(p, &p->sources[i], p->stack, t + h)) != VBI_OK)
            return rc;
    }
    return VBI_OK;
}

int32_t cosim_advance(VbiCosim *p, double t, double h, int skip)
{
    switch (p->scheme) {
    case VBI_JACOBI:
        return advance_jacobi(p, t, h, skip);
    case VBI_GAUSS_SEIDEL:
        return advance_gauss_seidel(p, t, h, skip);
    default:
        return cosim_advance_iterative(p, t, h);
    }
}

/* One exchange step; *row: the row it records, where the settle sweep read the merged record
 * groups (NULL: none read there, VbiCosim.level_records). */
static int32_t step(VbiCosim *p, double **row)
{
    const double t = p->t0 + (double)p->n * p->h;
    const int last = p->last_step > 0 && p->n + 1 >= p->last_step;
    const double t_next = last ? p->t_last : p->t0 + (double)(p->n + 1) * p->h;
    const int records = (last && p->n + 1 == p->last_step) || (p->n + 1) % p->every == 0;
    *row = records && p->rows < p->row_capacity ? p->data + (size_t)p->rows * (size_t)p->n_columns : NULL;
    int32_t rc = cosim_advance(p, t, t_next - t, p->skip_unchanged);
    if (rc != VBI_OK)
        return rc;
    if ((rc = cosim_settle(p, p->scheme == VBI_GAUSS_SEIDEL, *row, t_next)) != VBI_OK)
        return rc;
    cosim_error_estimate(p, p->last_step > 0 && p->n + 1 >= p->last_step, t_next);
    if ((rc = cosim_check_and_push(p, t_next)) != VBI_OK)
        return rc;
    p->n += 1;
    if ((rc = cosim_energy_update(p, t_next - t, t_next)) != VBI_OK)
        return rc;
    if ((rc = cosim_error_check(p, t_next)) != VBI_OK)
        return rc;
    return VBI_OK;
}

/* -- entry points -------------------------------------------------------------------- */
int32_t vbi_cosim_settle(VbiCosim *p, double time)
{
    int32_t rc = usable(p);
    return rc != VBI_OK ? rc : cosim_settle(p, 0, NULL, time);
}

int32_t vbi_cosim_start(VbiCosim *p)
{
    int32_t rc = usable(p);
    if (rc != VBI_OK || (rc = cosim_settle(p, 0, NULL, p->t0)) != VBI_OK)
        return rc;
    if ((rc = cosim_check_and_push(p, p->t0)) != VBI_OK)
        return rc;
    cosim_energy_start(p);
    if (p->adaptive)
        cosim_adaptive_start(p);
    return VBI_OK;
}

int32_t vbi_cosim_record(VbiCosim *p, double time)
{
    int32_t rc = usable(p);
    return rc != VBI_OK ? rc : cosim_record_row(p, 0, time);
}

int32_t vbi_cosim_run(VbiCosim *p, int64_t steps)
{
    int32_t rc = usable(p);
    if (rc == VBI_OK && p->adaptive)
        return cosim_adaptive_run(p, steps);
    for (int64_t k = 0; rc == VBI_OK && k < steps; ++k) {
        double *row = NULL;
        if ((rc = step(p, &row)) == VBI_OK && p->n % p->every == 0 && !(p->last_step > 0 && p->n == p->last_step))
            rc = cosim_record_row(p, row != NULL, p->t0 + (double)p->n * p->h);
        else if (rc == VBI_OK && p->last_step > 0 && p->n == p->last_step)
            rc = cosim_record_row(p, row != NULL, p->t_last);
    }
    return rc;
}
