/*
 * cosim_iterative.c - iterative (strong) coupling: Jacobi steps repeated from saved FMU
 * states until the interface converges.
 *
 * The unknowns are the interface values at t_{n+1}. Each iteration restores every FMU
 * to t_n, interpolates the inputs between y_n and the current estimate x (stack row 0),
 * steps all FMUs, sets the inputs to the estimate's end values and reads the outputs
 * back: x -> G(x). The fixed point x = G(x) is found with Aitken's dynamic relaxation
 * (Kuettler and Wall 2008):
 *
 *   r_k = G(x_k) - x_k,   omega_k = -omega_{k-1} r_{k-1}.(r_k - r_{k-1}) / |r_k - r_{k-1}|^2,
 *   x_{k+1} = x_k + omega_k r_k.
 *
 * The residual is max_j |r_j| / max(running max |y_j|, |G_j|), against the tolerance.
 */
#include <math.h>
#include <string.h>

#include "cosim_internal.h"

static int32_t restore(VbiCosim *p, fmi2FMUstate *states, double t)
{
    int32_t rc;
    for (int32_t i = 0; i < p->n_fmus; ++i) {
        const VbiFmu *f = &p->fmus[i];
        if ((rc = cosim_fmi(p, f->set_fmu_state(f->component, states[i]), VBI_F_SET_FMU_STATE, i, t)) != VBI_OK)
            return rc;
    }
    return VBI_OK;
}

static double dot(const double *a, const double *b, int32_t n)
{
    double acc = 0.0;
    for (int32_t j = 0; j < n; ++j)
        acc += a[j] * b[j];
    return acc;
}

/* One evaluation x -> G(x) from the states at t_n; g receives G(x). */
static int32_t evaluate(VbiCosim *p, const double *x, double *g, double t, double h)
{
    int32_t rc;
    memcpy(p->stack, x, sizeof(double) * (size_t)p->n_conn);
    for (int32_t i = 0; i < p->n_fmus; ++i)
        if ((rc = cosim_set_inputs(p, i, t, p->skip_unchanged)) != VBI_OK)
            return rc;
    for (int32_t i = 0; i < p->n_fmus; ++i)
        if ((rc = cosim_do_step(p, i, t, h, fmi2False)) != VBI_OK)
            return rc;
    for (int32_t i = 0; i < p->n_fmus; ++i)
        if ((rc = cosim_set(p, &p->targets[i], x, 1.0, t + h)) != VBI_OK)
            return rc;
    for (int32_t i = 0; i < p->n_fmus; ++i)
        if ((rc = cosim_get(p, &p->sources[i], g, t + h)) != VBI_OK)
            return rc;
    return VBI_OK;
}

static int32_t iterate(VbiCosim *p, fmi2FMUstate *states, double t, double h)
{
    const int32_t nc = p->n_conn;
    double *x = scratch(p, SCR_X), *g = scratch(p, SCR_G), *r = scratch(p, SCR_R);
    double *r_prev = scratch(p, SCR_R_PREV), *dr = scratch(p, SCR_DR);
    const int a = p->available < 1 ? 1 : p->available;
    const double *we = p->end_weights + (size_t)(a - 1) * VBI_HISTORY * (size_t)nc;
    const double *history = p->stack + nc;
    double omega = p->relaxation, residual = 0.0;
    int32_t rc, k;
    int have_prev = 0;

    /* first estimate of y_{n+1}: the Jacobi extrapolation's end value, rows summed in order */
    for (int32_t j = 0; j < nc; ++j) {
        double acc = we[j] * history[j];
        for (int row = 1; row < VBI_HISTORY; ++row)
            acc = acc + we[(size_t)row * (size_t)nc + (size_t)j] * history[(size_t)row * (size_t)nc + (size_t)j];
        x[j] = acc;
    }
    for (k = 1; k <= p->max_iterations; ++k) {
        if (k > 1 && (rc = restore(p, states, t)) != VBI_OK)
            return rc;
        if ((rc = evaluate(p, x, g, t, h)) != VBI_OK)
            return rc;
        residual = 0.0;
        int finite = 1;
        for (int32_t j = 0; j < nc; ++j) {
            r[j] = g[j] - x[j];
            double s = p->scale[j] > fabs(g[j]) ? p->scale[j] : fabs(g[j]);
            double q = fabs(r[j]) / (s > 1e-300 ? s : 1e-300);
            if (!isfinite(q))
                finite = 0; /* a NaN or infinite G (or x) */
            else if (q > residual)
                residual = q;
        }
        if (!finite) {
            int32_t bad = 0;
            for (int32_t j = 0; j < nc; ++j) {
                if (!isfinite(g[j])) {
                    bad = j;
                    break;
                }
            }
            p->error.value = g[bad];
            p->error.iterations = k;
            return cosim_fail(p, VBI_NONFINITE_ITERATION, -1, bad, t + h);
        }
        if (residual <= p->tolerance)
            break;
        if (have_prev) {
            for (int32_t j = 0; j < nc; ++j)
                dr[j] = r[j] - r_prev[j];
            double denom = dot(dr, dr, nc);
            if (denom > 0.0)
                omega = -omega * dot(r_prev, dr, nc) / denom;
        }
        for (int32_t j = 0; j < nc; ++j) {
            x[j] = x[j] + omega * r[j];
            r_prev[j] = r[j];
        }
        have_prev = 1;
    }
    if (k > p->max_iterations) {
        p->error.iterations = p->max_iterations;
        p->error.residual = residual;
        return cosim_fail(p, VBI_NOT_CONVERGED, -1, -1, t + h);
    }
    memcpy(p->stack, x, sizeof(double) * (size_t)nc);
    if (p->n < p->stats_capacity) {
        p->iterations[p->n] = k;
        p->residuals[p->n] = residual;
    }
    return VBI_OK;
}

int32_t cosim_advance_iterative(VbiCosim *p, double t, double h)
{
    fmi2FMUstate *states = p->states;
    int32_t rc = VBI_OK, got = 0;
    for (int32_t i = 0; i < p->n_fmus; ++i)
        states[i] = NULL;
    for (; got < p->n_fmus; ++got) {
        const VbiFmu *f = &p->fmus[got];
        if ((rc = cosim_fmi(p, f->get_fmu_state(f->component, &states[got]), VBI_F_GET_FMU_STATE, got, t)) != VBI_OK)
            break;
    }
    if (rc == VBI_OK)
        rc = iterate(p, states, t, h);
    for (int32_t i = 0; i < got; ++i) {
        const VbiFmu *f = &p->fmus[i];
        VbiError keep = p->error;
        int32_t freed = cosim_fmi(p, f->free_fmu_state(f->component, &states[i]), VBI_F_FREE_FMU_STATE, i, t);
        if (rc != VBI_OK)
            p->error = keep; /* the first error is the one to report */
        else
            rc = freed;
    }
    return rc;
}
