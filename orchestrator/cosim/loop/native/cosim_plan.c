/*
 * cosim_plan.c - vbi_cosim_validate: every table, index and pointer of a plan checked
 * once, before the loop runs, so that the loop itself needs no checks. A problem is
 * VBI_BAD_PLAN with a message naming the table and the entry.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "cosim_internal.h"

static int32_t bad(VbiCosim *p, const char *fmt, ...)
{
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(p->error.message, VBI_MESSAGE, fmt, ap);
    va_end(ap);
    p->error.outcome = VBI_BAD_PLAN;
    p->valid = 0;
    return VBI_BAD_PLAN;
}

/* The types of a connection group's references, and the FMU's functions to get and set them. */
static int32_t check_types(VbiCosim *p, const VbiGroup *g, const char *table, int32_t k)
{
    const VbiFmu *f = &p->fmus[g->fmu];
    for (int32_t i = 0; i < g->n; ++i) {
        const int32_t t = g->types[i];
        if (t < VBI_REAL || t >= VBI_N_TYPES)
            return bad(p, "%s[%d]: type %d of reference %d unknown", table, k, t, i);
        if (t >= VBI_FLOAT32 && (f->get_typed == NULL || f->set_typed == NULL))
            return bad(p, "%s[%d]: an FMI 3.0 typed connection, but its fmi3Get/fmi3Set<type> is NULL", table, k);
        if (t == VBI_INTEGER && (f->get_integer == NULL || f->set_integer == NULL))
            return bad(p,
                       "%s[%d]: an Integer connection, but fmi2GetInteger or fmi2SetInteger (FMI 3.0 fmi3GetInt32 or "
                       "fmi3SetInt32) is NULL",
                       table, k);
        if (t == VBI_BOOLEAN && (f->get_boolean == NULL || f->set_boolean == NULL))
            return bad(p,
                       "%s[%d]: a Boolean connection, but fmi2GetBoolean or fmi2SetBoolean (FMI 3.0 fmi3GetBoolean or "
                       "fmi3SetBoolean) is NULL",
                       table, k);
    }
    return VBI_OK;
}

/* A group of FMU `fmu` (-1: any) whose indices lie in [0, limit). */
static int32_t check_group(VbiCosim *p, const VbiGroup *g, int32_t fmu, int32_t limit, const char *table, int32_t k)
{
    if (g->fmu < 0 || g->fmu >= p->n_fmus || (fmu >= 0 && g->fmu != fmu))
        return bad(p, "%s[%d]: FMU index %d out of range (or not its FMU %d)", table, k, g->fmu, fmu);
    if (g->n < 0 || g->n > p->max_group)
        return bad(p, "%s[%d]: %d values, expected 0..max_group = %d", table, k, g->n, p->max_group);
    if (g->n > 0 && (g->vrs == NULL || g->index == NULL))
        return bad(p, "%s[%d]: NULL value references or indices", table, k);
    for (int32_t i = 0; i < g->n; ++i)
        if (g->index[i] < 0 || g->index[i] >= limit)
            return bad(p, "%s[%d]: index %d out of range 0..%d", table, k, g->index[i], limit - 1);
    return g->types ? check_types(p, g, table, k) : VBI_OK;
}

static int32_t check_per_fmu(VbiCosim *p, const VbiGroup *groups, const char *table)
{
    if (groups == NULL)
        return bad(p, "%s: NULL", table);
    for (int32_t i = 0; i < p->n_fmus; ++i)
        if (check_group(p, &groups[i], i, p->n_conn, table, i) != VBI_OK)
            return VBI_BAD_PLAN;
    return VBI_OK;
}

static int32_t check_fmus(VbiCosim *p)
{
    if (p->fmus == NULL)
        return bad(p, "fmus: NULL");
    for (int32_t i = 0; i < p->n_fmus; ++i) {
        const VbiFmu *f = &p->fmus[i];
        if (f->component == NULL || f->get_real == NULL || f->set_real == NULL || f->do_step == NULL)
            return bad(
                p,
                "fmus[%d]: NULL component, fmi2GetReal, fmi2SetReal or fmi2DoStep (FMI 3.0 instance, fmi3GetFloat64, "
                "fmi3SetFloat64 or fmi3DoStep)",
                i);
        if (p->derivatives != NULL && p->derivatives[i].n > 0 && f->set_real_input_derivatives == NULL)
            return bad(p, "fmus[%d]: takes input derivatives but fmi2SetRealInputDerivatives is NULL", i);
        if (p->scheme == VBI_ITERATIVE &&
            (f->get_fmu_state == NULL || f->set_fmu_state == NULL || f->free_fmu_state == NULL))
            return bad(
                p, "fmus[%d]: iterative coupling needs fmi2Get/Set/FreeFMUstate (FMI 3.0 fmi3Get/Set/FreeFMUState)", i);
    }
    return VBI_OK;
}

static int32_t check_levels(VbiCosim *p)
{
    if (p->n_levels < 0 || p->n_level_groups < 0)
        return bad(p, "n_levels %d or n_level_groups %d negative", p->n_levels, p->n_level_groups);
    if (p->n_levels == 0)
        return p->loop ? bad(p, "loop set without levels") : VBI_OK;
    if (p->level_src_start == NULL || p->level_src_count == NULL || p->level_tgt_start == NULL ||
        p->level_tgt_count == NULL || p->level_groups == NULL || p->level_reuse == NULL)
        return bad(p, "level tables: NULL");
    for (int32_t l = 0; l < p->n_levels; ++l) {
        int32_t a = p->level_src_start[l], b = p->level_src_count[l];
        int32_t c = p->level_tgt_start[l], d = p->level_tgt_count[l];
        if (a < 0 || b < 0 || a + b > p->n_level_groups || c < 0 || d < 0 || c + d > p->n_level_groups)
            return bad(p, "level %d: groups [%d, +%d) and [%d, +%d) outside 0..%d", l, a, b, c, d, p->n_level_groups);
    }
    for (int32_t g = 0; g < p->n_level_groups; ++g)
        if (check_group(p, &p->level_groups[g], -1, p->n_conn, "level_groups", g) != VBI_OK)
            return VBI_BAD_PLAN;
    if (p->loop && (p->loop_passes < 1 || !(p->loop_tolerance >= 0.0)))
        return bad(p, "algebraic loop: loop_passes %d must be >= 1 and loop_tolerance >= 0", p->loop_passes);
    return VBI_OK;
}

static int32_t check_order(VbiCosim *p)
{
    if (p->order == NULL || p->feeds_later == NULL)
        return bad(p, "Gauss-Seidel order or feeds_later: NULL");
    for (int32_t k = 0; k < p->n_fmus; ++k) {
        if (p->order[k] < 0 || p->order[k] >= p->n_fmus)
            return bad(p, "order[%d] = %d out of range", k, p->order[k]);
        for (int32_t m = 0; m < k; ++m)
            if (p->order[m] == p->order[k])
                return bad(p, "order: FMU %d appears twice", p->order[k]);
    }
    return VBI_OK;
}

static int32_t check_record(VbiCosim *p)
{
    if (p->every < 1 || p->n_columns < 0 || p->row_capacity < 0 || p->n_record_groups < 0)
        return bad(p, "recording: every %d must be >= 1, counts >= 0", p->every);
    if (p->row_capacity > 0 && p->n_columns > 0 && p->data == NULL)
        return bad(p, "recording: data NULL");
    if (p->n_columns > 0 && p->column_from_conn == NULL)
        return bad(p, "recording: column_from_conn NULL");
    if (p->n_record_groups > 0 && (p->record_groups == NULL || p->record_types == NULL))
        return bad(p, "recording: record groups or types NULL");
    for (int32_t c = 0; c < p->n_columns; ++c)
        if (p->column_from_conn[c] < -1 || p->column_from_conn[c] >= p->n_conn)
            return bad(p, "column_from_conn[%d] = %d out of range", c, p->column_from_conn[c]);
    for (int32_t g = 0; g < p->n_record_groups; ++g) {
        if (check_group(p, &p->record_groups[g], -1, p->n_columns, "record_groups", g) != VBI_OK)
            return VBI_BAD_PLAN;
        const VbiFmu *f = &p->fmus[p->record_groups[g].fmu];
        int32_t type = p->record_types[g];
        if (type < VBI_REAL || type >= VBI_N_TYPES)
            return bad(p, "record_types[%d] = %d unknown", g, type);
        if (type >= VBI_FLOAT32 && f->get_typed == NULL)
            return bad(p, "record_groups[%d]: an FMI 3.0 type, but its fmi3Get<type> is NULL", g);
        if ((type == VBI_INTEGER && f->get_integer == NULL) || (type == VBI_BOOLEAN && f->get_boolean == NULL))
            return bad(p,
                       "record_groups[%d]: the FMU's fmi2GetInteger/fmi2GetBoolean (FMI 3.0 "
                       "fmi3GetInt32/fmi3GetBoolean) is NULL",
                       g);
    }
    return VBI_OK;
}

/* A source level group's merged record group: its own references first, then columns. */
static int32_t check_merged(VbiCosim *p, int32_t g)
{
    const VbiGroup *own = &p->level_groups[g], *both = &p->level_records[g];
    if (check_group(p, both, own->fmu, p->n_conn > p->n_columns ? p->n_conn : p->n_columns, "level_records", g))
        return VBI_BAD_PLAN;
    if (own->types != NULL || both->types != NULL || both->n <= own->n)
        return bad(p, "level_records[%d]: %d references for a group of %d (all Real) expected more", g, both->n,
                   own->n);
    for (int32_t k = 0; k < both->n; ++k)
        if ((k < own->n && (both->vrs[k] != own->vrs[k] || both->index[k] != own->index[k])) ||
            (k >= own->n && both->index[k] >= p->n_columns))
            return bad(p, "level_records[%d]: reference %d is not the group's own or a column", g, k);
    return VBI_OK;
}

static int32_t check_settle_records(VbiCosim *p)
{
    if (p->level_records == NULL)
        return VBI_OK;
    if (p->n_record_groups > 0 && p->record_merged == NULL)
        return bad(p, "level_records set without record_merged");
    for (int32_t r = 0; r < p->n_record_groups; ++r)
        if (p->record_merged[r] != 0 && (p->record_merged[r] != 1 || p->record_types[r] != VBI_REAL))
            return bad(p, "record_merged[%d] = %d: expected 0, or 1 for a Real group", r, p->record_merged[r]);
    for (int32_t l = 0; l < p->n_levels; ++l) {
        for (int32_t g = p->level_tgt_start[l]; g < p->level_tgt_start[l] + p->level_tgt_count[l]; ++g)
            if (p->level_records[g].n != 0)
                return bad(p, "level_records[%d]: a target group reads no record", g);
        /* a group the sweep does not read itself (reused, or swept in the loop) cannot read a row */
        for (int32_t g = p->level_src_start[l]; g < p->level_src_start[l] + p->level_src_count[l]; ++g)
            if (p->level_records[g].n != 0 && (p->level_reuse[g] || (p->loop && l == p->n_levels - 1)))
                return bad(p, "level_records[%d]: a reused or algebraic loop group reads no record", g);
    }
    for (int32_t g = 0; g < p->n_level_groups; ++g)
        if (p->level_records[g].n > 0 && check_merged(p, g) != VBI_OK)
            return VBI_BAD_PLAN;
    return VBI_OK;
}

int32_t vbi_cosim_validate(VbiCosim *p)
{
    if (p == NULL)
        return VBI_BAD_PLAN;
    memset(&p->error, 0, sizeof p->error);
    p->error.fmu = p->error.index = -1;
    p->valid = 0;
    if (p->abi != VBI_COSIM_ABI)
        return bad(p, "ABI %d, this library is %d: rebuild the library or the caller", p->abi, VBI_COSIM_ABI);
    if (p->scheme < VBI_JACOBI || p->scheme > VBI_ITERATIVE)
        return bad(p, "unknown scheme %d", p->scheme);
    if (p->n_fmus < 1 || p->n_conn < 0 || p->max_group < 0)
        return bad(p, "n_fmus %d must be >= 1, n_conn %d and max_group %d >= 0", p->n_fmus, p->n_conn, p->max_group);
    if (!(p->h > 0.0) || !isfinite(p->h) || !isfinite(p->t0))
        return bad(p, "exchange step %g must be positive and finite, t0 %g finite", p->h, p->t0);
    if ((p->n_conn > 0 && (p->y == NULL || p->stack == NULL || p->scale == NULL)) ||
        ((p->n_conn > 0 || p->max_group > 0) && p->scratch == NULL) || (p->max_group > 0 && p->iscratch == NULL))
        return bad(p, "buffers y, stack, scale, scratch or iscratch: NULL");
    if (p->n_conn > 0 && (p->value_weights == NULL || p->slope_weights == NULL || p->held == NULL))
        return bad(p, "stencil weights or held: NULL");
    if (check_per_fmu(p, p->sources, "sources") || check_per_fmu(p, p->targets, "targets") ||
        check_per_fmu(p, p->gradients, "gradients") || check_per_fmu(p, p->derivatives, "derivatives") ||
        check_fmus(p) || check_levels(p) || check_order(p) || check_record(p) || check_settle_records(p))
        return VBI_BAD_PLAN;
    if (p->n_conn > 0 && p->inputs == NULL)
        return bad(p, "buffer inputs: NULL");
    if (p->n_energy < 0 || (p->n_energy > 0 && (p->energy_conn == NULL || p->energy == NULL ||
                                                (p->row_capacity > 0 && p->energy_rows == NULL))))
        return bad(p, "energy: %d contacts with a NULL table or buffer", p->n_energy);
    for (int32_t e = 0; e < p->n_energy; ++e) {
        const int32_t *c = p->energy_conn + 3 * e;
        if (c[0] < 0 || c[0] >= p->n_conn || c[1] < 0 || c[1] >= p->n_conn || c[2] < -1 || c[2] >= p->n_conn)
            return bad(p, "energy contact %d: connections %d, %d, %d out of range", e, c[0], c[1], c[2]);
    }
    if (p->energy_reads != NULL) {
        if (p->n_energy > 0 && (p->energy_read == NULL || p->energy_used == NULL))
            return bad(p, "energy_reads set without energy_read or energy_used");
        for (int32_t i = 0; i < p->n_fmus; ++i)
            if (check_group(p, &p->energy_reads[i], i, 2 * p->n_energy, "energy_reads", i) != VBI_OK)
                return VBI_BAD_PLAN;
    }
    if (p->last_step < 0 || (p->last_step > 0 && !(p->t_last > p->t0 + (double)(p->last_step - 1) * p->h &&
                                                   p->t_last < p->t0 + (double)p->last_step * p->h)))
        return bad(p, "last interval: step %lld ending at %g is not inside (t0 + (n - 1) h, t0 + n h)",
                   (long long)p->last_step, p->t_last);
    if (!(p->error_limit >= 0.0) || (p->row_capacity > 0 && p->error_rows == NULL))
        return bad(p, "error estimate: limit %g must be >= 0, error_rows set", p->error_limit);
    if (!(p->energy_limit >= 0.0) || !(p->energy_warmup >= 0.0))
        return bad(p, "energy limit %g and warm-up %g s must be >= 0", p->energy_limit, p->energy_warmup);
    if (p->scheme == VBI_ITERATIVE) {
        if ((p->n_conn > 0 && p->end_weights == NULL) || p->states == NULL)
            return bad(p, "iterative: end weights or states NULL");
        if (p->max_iterations < 1 || !(p->tolerance > 0.0) || !(p->relaxation > 0.0))
            return bad(p, "iterative: max_iterations %d >= 1, tolerance %g and relaxation %g > 0", p->max_iterations,
                       p->tolerance, p->relaxation);
        if (p->stats_capacity > 0 && (p->iterations == NULL || p->residuals == NULL))
            return bad(p, "iterative: iterations or residuals NULL");
    }
    if (p->adaptive != 0 && p->adaptive != 1)
        return bad(p, "adaptive = %d, expected 0 or 1", p->adaptive);
    char why[VBI_MESSAGE];
    if (p->adaptive && cosim_adaptive_validate(p, why, sizeof why) != VBI_OK)
        return bad(p, "adaptive steps: %.150s", why);
    p->valid = VBI_VALID;
    return VBI_OK;
}
