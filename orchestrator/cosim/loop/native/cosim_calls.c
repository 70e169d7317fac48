/*
 * cosim_calls.c - every FMI call of the loop, and the turning of a status worse than
 * fmi2Warning into an error record (VbiCosim.error) that the Python side raises as
 * FmiCallError naming the time, the FMU and the function.
 */
#include "cosim_internal.h"

int32_t cosim_fail(VbiCosim *p, int32_t outcome, int32_t fmu, int32_t index, double time)
{
    p->error.outcome = outcome;
    p->error.fmu = fmu;
    p->error.index = index;
    p->error.time = time;
    return outcome;
}

int32_t cosim_fmi(VbiCosim *p, fmi2Status status, int32_t function, int32_t fmu, double time)
{
    if (status == fmi2OK || status == fmi2Warning)
        return VBI_OK;
    p->error.function = function;
    p->error.status = (int32_t)status;
    return cosim_fail(p, VBI_FMI_STATUS, fmu, -1, time);
}

int32_t cosim_get(VbiCosim *p, const VbiGroup *g, double *into, double time)
{
    if (g->n == 0)
        return VBI_OK;
    const VbiFmu *f = &p->fmus[g->fmu];
    double *buf = scratch(p, SCR_BUF);
    int32_t rc = cosim_fmi(p, f->get_real(f->component, g->vrs, (size_t)g->n, buf), VBI_F_GET_REAL, g->fmu, time);
    if (rc != VBI_OK)
        return rc;
    for (int32_t k = 0; k < g->n; ++k)
        into[g->index[k]] = buf[k];
    return VBI_OK;
}

int32_t cosim_set(VbiCosim *p, const VbiGroup *g, const double *from, double divide, double time)
{
    if (g->n == 0)
        return VBI_OK;
    const VbiFmu *f = &p->fmus[g->fmu];
    double *buf = scratch(p, SCR_BUF);
    if (divide == 1.0) { /* x / 1 is x: no division for plain values */
        for (int32_t k = 0; k < g->n; ++k)
            buf[k] = from[g->index[k]];
    } else {
        for (int32_t k = 0; k < g->n; ++k)
            buf[k] = from[g->index[k]] / divide;
    }
    return cosim_fmi(p, f->set_real(f->component, g->vrs, (size_t)g->n, buf), VBI_F_SET_REAL, g->fmu, time);
}

int32_t cosim_set_derivatives(VbiCosim *p, const VbiGroup *g, const double *slopes, double time)
{
    if (g->n == 0)
        return VBI_OK;
    const VbiFmu *f = &p->fmus[g->fmu];
    double *buf = scratch(p, SCR_BUF);
    fmi2Integer *orders = p->iscratch;
    for (int32_t k = 0; k < g->n; ++k) {
        buf[k] = slopes[g->index[k]] / slope_step(p);
        orders[k] = 1;
    }
    return cosim_fmi(p, f->set_real_input_derivatives(f->component, g->vrs, (size_t)g->n, orders, buf),
                     VBI_F_SET_REAL_INPUT_DERIVATIVES, g->fmu, time);
}

int32_t cosim_do_step(VbiCosim *p, int32_t fmu, double t, double h, fmi2Boolean no_rollback)
{
    const VbiFmu *f = &p->fmus[fmu];
    return cosim_fmi(p, f->do_step(f->component, t, h, no_rollback), VBI_F_DO_STEP, fmu, t);
}

/* The connected inputs (values, slopes) of one FMU for the coming interval, from the
 * stencils over the stack. With skip_unchanged (Jacobi, Gauss-Seidel) a group whose
 * values all equal what settling left (y) needs no fmi2SetReal: an input held at its
 * source's value at t_n (sample = start) always does, so only the others are compared,
 * and the held ones are computed only when the group is set. */
int32_t cosim_set_inputs(VbiCosim *p, int32_t fmu, double t, int skip)
{
    const double *wv = weights_now(p, p->value_weights, 0);
    const double *ws = weights_now(p, p->slope_weights, 1);
    double *values = scratch(p, SCR_VALUES), *slopes = scratch(p, SCR_SLOPES);
    const int32_t nc = p->n_conn;
    const VbiGroup *g = &p->targets[fmu];
    int32_t rc;
    if (g->n > 0) {
        int unchanged = skip;
        for (int32_t k = 0; k < g->n; ++k) {
            const int32_t j = g->index[k];
            if (!p->held[j]) {
                values[j] = weighted(wv, p->stack, nc, j);
                unchanged = unchanged && values[j] == p->y[j];
            }
        }
        if (!unchanged) {
            for (int32_t k = 0; k < g->n; ++k)
                if (p->held[g->index[k]])
                    values[g->index[k]] = weighted(wv, p->stack, nc, g->index[k]);
            if ((rc = cosim_set(p, g, values, 1.0, t)) != VBI_OK)
                return rc;
        }
        for (int32_t k = 0; k < g->n; ++k) { /* what the FMU holds over the interval (energy) */
            const int32_t j = g->index[k];
            p->inputs[j] = unchanged ? p->y[j] : values[j];
        }
    }
    g = &p->gradients[fmu];
    for (int32_t k = 0; k < g->n; ++k)
        p->inputs[nc + g->index[k]] = slopes[g->index[k]] = weighted(ws, p->stack, nc, g->index[k]);
    if ((rc = cosim_set(p, g, slopes, slope_step(p), t)) != VBI_OK)
        return rc;
    g = &p->derivatives[fmu];
    for (int32_t k = 0; k < g->n; ++k)
        p->inputs[nc + g->index[k]] = slopes[g->index[k]] = weighted(ws, p->stack, nc, g->index[k]);
    return cosim_set_derivatives(p, g, slopes, t);
}
