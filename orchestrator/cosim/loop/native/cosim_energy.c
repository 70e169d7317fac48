/*
 * cosim_energy.c - the interface energy of every bridge-vehicle contact (docs/coupling.md).
 *
 * Per contact and communication point, the power Fz * w_dot as each side saw it at the
 * end of the interval just done (see VbiCosim.n_energy in vbi_cosim.h): the bridge with
 * its own force input (value + h * slope) and the settled deck velocity duz; the vehicle
 * with its settled force output and the elastic contact velocity of the surface it was
 * given (duz + h * dduz), or the velocity its contact law used (contact[k].duz_used) where
 * the vehicle declares it. Trapezoid sums over the run. A converged coupling makes both
 * sides see the same force and velocity, so the residual |W_b - W_v| / int |P_b| shrinks
 * with the step; an unstable or badly resolved coupling makes it large (the energy the
 * exchange itself creates or destroys), which is what the limit catches.
 *
 * The tests hold it to golden histories (tests/orchestrator/golden.py: energy_1e7_*).
 */
#include <math.h>

#include "cosim_internal.h"

static double residual_of(double wb, double wv, double a)
{
    return a > 0.0 ? fabs(wb - wv) / a : 0.0;
}

void cosim_energy_start(VbiCosim *p)
{
    for (int32_t e = 0; e < p->n_energy; ++e) {
        const int32_t *c = p->energy_conn + 3 * e;
        double *en = p->energy + (size_t)VBI_ENERGY * (size_t)e;
        const double power = p->y[c[0]] * p->y[c[1]];
        en[VBI_E_BRIDGE] = 0.0;
        en[VBI_E_VEHICLE] = 0.0;
        en[VBI_E_ABS] = 0.0;
        en[VBI_E_P_BRIDGE] = power;
        en[VBI_E_P_VEHICLE] = power;
        en[VBI_E_LOADED] = 0.0;
    }
}

int32_t cosim_energy_update(VbiCosim *p, double h, double time)
{
    const int32_t nc = p->n_conn;
    int32_t rc;
    if (p->n_energy > 0 && p->energy_reads != NULL) /* the vehicles' own contact velocities */
        for (int32_t i = 0; i < p->n_fmus; ++i)
            if ((rc = cosim_get(p, &p->energy_reads[i], p->energy_used, time)) != VBI_OK)
                return rc;
    for (int32_t e = 0; e < p->n_energy; ++e) {
        const int32_t *c = p->energy_conn + 3 * e;
        double *en = p->energy + (size_t)VBI_ENERGY * (size_t)e;
        const double force_bridge = p->inputs[c[0]] + p->inputs[nc + c[0]];
        double velocity_vehicle = p->inputs[c[1]];
        if (c[2] >= 0)
            velocity_vehicle = velocity_vehicle + h * p->inputs[c[2]];
        if (p->energy_reads != NULL && (p->energy_read[e] & 1))
            velocity_vehicle = p->energy_used[e];
        const double pb = force_bridge * p->y[c[1]];
        const double pv = p->y[c[0]] * velocity_vehicle;
        en[VBI_E_BRIDGE] = en[VBI_E_BRIDGE] + 0.5 * h * (en[VBI_E_P_BRIDGE] + pb);
        en[VBI_E_VEHICLE] = en[VBI_E_VEHICLE] + 0.5 * h * (en[VBI_E_P_VEHICLE] + pv);
        if (p->energy_reads != NULL && (p->energy_read[e] & 2)) /* what the held mean left out */
            en[VBI_E_VEHICLE] = en[VBI_E_VEHICLE] + p->energy_used[p->n_energy + e];
        en[VBI_E_ABS] = en[VBI_E_ABS] + 0.5 * h * (fabs(en[VBI_E_P_BRIDGE]) + fabs(pb));
        en[VBI_E_P_BRIDGE] = pb;
        en[VBI_E_P_VEHICLE] = pv;
        if (pb != 0.0 || en[VBI_E_LOADED] > 0.0) /* time since the contact was first loaded */
            en[VBI_E_LOADED] = en[VBI_E_LOADED] + h;
        if (p->energy_limit > 0.0 && en[VBI_E_LOADED] > p->energy_warmup) {
            const double r = residual_of(en[VBI_E_BRIDGE], en[VBI_E_VEHICLE], en[VBI_E_ABS]);
            if (!(r <= p->energy_limit)) {
                p->error.value = en[VBI_E_BRIDGE] - en[VBI_E_VEHICLE];
                p->error.residual = r;
                return cosim_fail(p, VBI_ENERGY_RESIDUAL, -1, e, time);
            }
        }
    }
    return VBI_OK;
}

/* Before the history push: y holds y_{n+1}, stack rows 1..3 y_n, y_{n-1}, y_{n-2}. */
void cosim_error_estimate(VbiCosim *p, int short_step, double time)
{
    const int32_t nc = p->n_conn;
    if (p->available < VBI_HISTORY || short_step || p->end_weights == NULL || p->error_rows == NULL)
        return;
    const double *we = p->end_weights + (size_t)(VBI_HISTORY - 1) * VBI_HISTORY * (size_t)nc;
    const double *history = p->stack + nc;
    double worst = 0.0;
    int32_t where = -1;
    for (int32_t j = 0; j < nc; ++j) {
        if (p->held[j]) /* held at y_n: the target predicts it itself, the master does not */
            continue;
        double acc = we[j] * history[j];
        for (int row = 1; row < VBI_HISTORY; ++row)
            acc = acc + we[(size_t)row * (size_t)nc + (size_t)j] * history[(size_t)row * (size_t)nc + (size_t)j];
        double mag = fabs(p->y[j]);
        double floor_ = p->scale[j] > mag ? p->scale[j] : mag;
        floor_ = floor_ > 1e-300 ? floor_ : 1e-300;
        const double e = fabs(p->y[j] - acc) / floor_;
        if (e > worst) {
            worst = e;
            where = j;
        }
    }
    if (worst > p->error_since_row)
        p->error_since_row = worst;
    if (where >= 0 && worst > p->error_estimate_max) {
        p->error_estimate_max = worst;
        p->error_max_time = time;
        p->error_max_index = where;
    }
}

int32_t cosim_error_check(VbiCosim *p, double time)
{
    if (p->error_limit > 0.0 && p->error_estimate_max > p->error_limit && p->error_max_time == time) {
        p->error.residual = p->error_estimate_max;
        return cosim_fail(p, VBI_ERROR_ESTIMATE, -1, p->error_max_index, time);
    }
    return VBI_OK;
}

void cosim_energy_row(VbiCosim *p, int64_t row)
{
    if (p->error_rows != NULL) {
        p->error_rows[row] = p->error_since_row;
        p->error_since_row = 0.0;
    }
    if (p->n_energy == 0)
        return;
    double *out = p->energy_rows + (size_t)row * (size_t)(p->n_energy + 1);
    double wb = 0.0, wv = 0.0, a = 0.0;
    for (int32_t e = 0; e < p->n_energy; ++e) {
        const double *en = p->energy + (size_t)VBI_ENERGY * (size_t)e;
        out[e] = residual_of(en[VBI_E_BRIDGE], en[VBI_E_VEHICLE], en[VBI_E_ABS]);
        wb = wb + en[VBI_E_BRIDGE];
        wv = wv + en[VBI_E_VEHICLE];
        a = a + en[VBI_E_ABS];
    }
    out[p->n_energy] = residual_of(wb, wv, a);
}
