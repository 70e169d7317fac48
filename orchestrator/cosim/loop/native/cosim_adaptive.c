/*
 * cosim_adaptive.c - adaptive exchange steps (docs/coupling_error.md): the step controller,
 * rejection with state rollback, the stencils over non-uniform history, and the cut of
 * intervals onto the output times (see VbiCosim.adaptive in vbi_cosim.h).
 *
 * One interval from t_n (VbiCosim.t):
 *
 *   save       every FMU's state (rollback only; fmi2GetFMUstate into the same snapshot
 *              every interval, freed when vbi_cosim_run returns)
 *   length     the controller's h, cut to end on the next output time (r = T - t_n <= h:
 *              the interval ends on T; h < r < 2 h: two halves, so no sliver is left)
 *   stencils   Lagrange weights over the history's real times (theta = (t_i - t_n) / dt)
 *   advance    the scheme's (Jacobi, Gauss-Seidel) over [t_n, t_n + dt], then settle
 *   estimate   e = max_j |y_{n+1,j} - P_j| / max(family scale, |y_{n+1,j}|): P_j the
 *              master's extrapolation end value (not held; times INTERP_FACTOR where the
 *              target interpolates) or the target's own Taylor polynomial
 *              y + dt y' + dt^2/2 y'' (held, with derivative partners)
 *   reject     e > tol with rollback and h > min_step: restore the FMUs, y := y_n,
 *              h := h * max(0.2, 0.9 (tol / e)^(1/k)), retry (inputs set anew)
 *   accept     otherwise (e > tol counted in over_tolerance); history, energy, checks;
 *              the next h from the PI controller (Gustafsson; Hairer and Wanner II, IV.2):
 *              h * clamp(0.9 (tol / e_n)^(0.7/k) (e_{n-1} / tol)^(0.4/k), 0.2, 2)
 *              (no growth right after a rejection; an interval cut short for an output
 *              time counts with e (h / dt)^k, the error h would have had), k the order of the worst connection's
 * estimate (its extrapolation order + 1; 3 for a Taylor polynomial to dduz), clamped to [min_step, max_step]; a row at
 * an output time.
 *
 * A physical discontinuity (a kink of the road, a force switched on, a contact first
 * loaded) gives an estimate of order one whatever the step: the controller then
 * shortens down to min_step, where the interval is accepted (and counted), so it never
 * halves forever; after it, the error falls with the step again and the PI controller
 * grows it back by at most 2 per interval.
 *
 * The tests hold it to golden histories (tests/orchestrator/golden.py: adaptive_ramp_*)
 * and to the monolithic solution (tests/orchestrator/test_adaptive.py).
 */
#include <math.h>
#include <string.h>

#include "cosim_internal.h"

#define SAFETY 0.9
#define FAC_MIN 0.2
#define FAC_MAX 2.0
#define ERR_FLOOR 1e-4 /* errors below ERR_FLOOR * tol count as that (the controller's growth is capped anyway) */
#define LAND_SLACK 1e-9

/* A connection a Gauss-Seidel target interpolates (its source stepped first): the error of
 * the polynomial it saw through y_{n+1}, y_n, .. is, to leading order, the end error of the
 * extrapolation of the same order (the (p+1)-th difference) times max over [0, 1] of
 * |prod (theta - nodes)| / (p+1)!: 1 (order 0: y_{n+1} held), 1/8 (linear), 1/(9 sqrt 3). */
static const double INTERP_FACTOR[3] = {1.0, 0.125, 0.0641500299099584};

/* Lagrange basis of the polynomial through nodes x[0 .. m-1] (units of the interval,
 * relative to t_n): its mean over [0, 1], its value at 0 and at 1, per node. */
static void lagrange(const double *x, int m, double *mean, double *start, double *end)
{
    if (m == 1) {
        mean[0] = start[0] = end[0] = 1.0;
        return;
    }
    if (m == 2) {
        const double d = x[0] - x[1];
        mean[0] = (0.5 - x[1]) / d;
        mean[1] = (x[0] - 0.5) / d;
        start[0] = -x[1] / d;
        start[1] = x[0] / d;
        end[0] = (1.0 - x[1]) / d;
        end[1] = (x[0] - 1.0) / d;
        return;
    }
    for (int i = 0; i < 3; ++i) {
        const double b = x[(i + 1) % 3], c = x[(i + 2) % 3];
        const double d = (x[i] - b) * (x[i] - c);
        mean[i] = (1.0 / 3.0 - (b + c) * 0.5 + b * c) / d;
        start[i] = b * c / d;
        end[i] = (1.0 - b) * (1.0 - c) / d;
    }
}

static int order_for(int order, int available)
{
    return (order < available - 1 ? order : available - 1) + 1;
}

/* value, slope (dt times) and end weights of every connection for an interval of dt */
static void step_weights(VbiCosim *p, double dt)
{
    const size_t nc = (size_t)p->n_conn, R = VBI_ROWS;
    double *wv = p->step_weights, *ws = wv + R * nc, *we = ws + R * nc;
    double theta[VBI_ROWS], mean[3], start[3], end[3];
    theta[0] = 1.0;
    theta[1] = 0.0;
    theta[2] = (p->hist_t[1] - p->hist_t[0]) / dt;
    theta[3] = (p->hist_t[2] - p->hist_t[0]) / dt;
    for (size_t j = 0; j < nc; ++j) {
        double *v = wv + R * j, *s = ws + R * j, *e = we + R * j;
        for (size_t r = 0; r < R; ++r)
            v[r] = s[r] = e[r] = 0.0;
        if (p->held[j]) {
            v[1] = 1.0;
            continue;
        }
        int m = order_for(p->orders[j], p->available);
        lagrange(theta + 1, m, mean, start, end);
        for (int i = 0; i < m; ++i)
            e[1 + i] = end[i];
        const int interp = p->interp[j] != 0;
        int first = 1;
        if (interp) {
            m = order_for(p->orders[j], p->available + 1 > VBI_HISTORY ? VBI_HISTORY : p->available + 1);
            lagrange(theta, m, mean, start, end);
            first = 0;
        }
        if (p->carries[j] && !(interp && m == 1)) {
            for (int i = 0; i < m; ++i) {
                v[first + i] = start[i];
                s[first + i] = 2.0 * (mean[i] - start[i]);
            }
        } else {
            for (int i = 0; i < m; ++i)
                v[first + i] = mean[i];
        }
    }
}

/* the local error estimate of the interval just stepped (y = y_{n+1}, stack rows 1..3 the
 * history); *where the worst connection, *k the order of its estimate */
static double estimate(VbiCosim *p, double dt, int32_t *where, int *k)
{
    const size_t nc = (size_t)p->n_conn;
    double *group = scratch(p, SCR_X);
    const double *h1 = p->stack + nc, *h2 = h1 + nc, *h3 = h2 + nc;
    const double *we = p->step_weights + 2 * VBI_ROWS * nc;
    double worst = 0.0;
    *where = -1;
    *k = 1;
    for (size_t j = 0; j < nc; ++j)
        group[j] = 0.0;
    for (size_t j = 0; j < nc; ++j)
        if (p->scale[j] > group[p->scale_group[j]])
            group[p->scale_group[j]] = p->scale[j];
    for (size_t j = 0; j < nc; ++j) {
        double pred;
        int kj;
        if (p->held[j]) {
            const int32_t d1 = p->taylor[2 * j], d2 = p->taylor[2 * j + 1];
            if (d1 < 0)
                continue;
            pred = h1[j] + dt * h1[d1];
            kj = 2;
            if (d2 >= 0) {
                pred = pred + 0.5 * dt * dt * h1[d2];
                kj = 3;
            }
        } else {
            const double *w = we + VBI_ROWS * j;
            pred = w[1] * h1[j];
            pred = pred + w[2] * h2[j];
            pred = pred + w[3] * h3[j];
            kj = order_for(p->orders[j], p->available);
        }
        const double mag = fabs(p->y[j]);
        double floor_ = group[p->scale_group[j]] > mag ? group[p->scale_group[j]] : mag;
        floor_ = floor_ > 1e-300 ? floor_ : 1e-300;
        double e = fabs(p->y[j] - pred) / floor_;
        if (!p->held[j] && p->interp[j]) /* its target saw the interpolant, not the extrapolation */
            e = e * INTERP_FACTOR[kj - 1];
        if (e > worst) {
            worst = e;
            *where = (int32_t)j;
            *k = kj;
        }
    }
    return worst;
}

static double clamp(double x, double lo, double hi)
{
    return x < lo ? lo : (x > hi ? hi : x);
}

static double output_time(const VbiCosim *p, int64_t k)
{
    return k >= p->n_outputs ? p->t_stop : p->t0 + (double)k * p->output_interval;
}

/* the end of an interval of proposed length h from p->t, cut onto the next output time
 * (*lands: it ends there; *cut: it is not t + h) */
static double interval_end(const VbiCosim *p, double h, int *lands, int *cut)
{
    const double T = output_time(p, p->next_output);
    const double r = T - p->t;
    *lands = *cut = 1;
    if (r <= h * (1.0 + LAND_SLACK)) {
        *cut = r < h;
        return T;
    }
    if (r < 2.0 * h) {
        const double half = 0.5 * r;
        if (half < p->min_step && r <= p->h)
            return T;
        *lands = 0;
        return p->t + half;
    }
    *lands = *cut = 0;
    return p->t + h;
}

static int32_t states_call(VbiCosim *p, int restore, double t)
{
    int32_t rc;
    for (int32_t i = 0; i < p->n_fmus; ++i) {
        const VbiFmu *f = &p->fmus[i];
        if (restore)
            rc = cosim_fmi(p, f->set_fmu_state(f->component, p->states[i]), VBI_F_SET_FMU_STATE, i, t);
        else
            rc = cosim_fmi(p, f->get_fmu_state(f->component, &p->states[i]), VBI_F_GET_FMU_STATE, i, t);
        if (rc != VBI_OK)
            return rc;
    }
    return VBI_OK;
}

static void note_error(VbiCosim *p, double e, int32_t where, double time)
{
    if (e > p->error_since_row)
        p->error_since_row = e;
    if (where >= 0 && e > p->error_estimate_max) {
        p->error_estimate_max = e;
        p->error_max_time = time;
        p->error_max_index = where;
    }
}

/* the PI controller's next step after an accepted interval of dt (proposed h) */
static void control(VbiCosim *p, double e, int k, double dt, double h, int cut, int retried)
{
    const double tol = p->step_tolerance, lo = ERR_FLOOR * tol;
    double en = e > lo ? e : lo;
    double base = dt;
    if (cut) { /* cut for an output time: the error h would have given, to leading order */
        en = en * pow(h / dt, (double)k);
        base = h;
    }
    double fac = SAFETY * pow(tol / en, 0.7 / (double)k) * pow(p->err_prev / tol, 0.4 / (double)k);
    fac = clamp(fac, FAC_MIN, FAC_MAX);
    if (retried && fac > 1.0)
        fac = 1.0;
    p->h_next = clamp(base * fac, p->min_step, p->h);
    p->err_prev = en;
}

static int32_t adaptive_step(VbiCosim *p)
{
    const double t = p->t, tol = p->step_tolerance;
    const size_t nc = (size_t)p->n_conn;
    double h = p->h_next;
    int retried = 0;
    int32_t rc;
    if (p->rollback && (rc = states_call(p, 0, t)) != VBI_OK)
        return rc;
    for (;;) {
        int lands, cut, k;
        int32_t where;
        const double t_next = interval_end(p, h, &lands, &cut);
        const double dt = t_next - t;
        p->h_now = dt;
        step_weights(p, dt);
        if ((rc = cosim_advance(p, t, dt, retried ? 0 : p->skip_unchanged)) != VBI_OK)
            return rc;
        if ((rc = cosim_settle(p, p->scheme == VBI_GAUSS_SEIDEL, NULL, t_next)) != VBI_OK)
            return rc;
        const double e = estimate(p, dt, &where, &k);
        if (e > tol && p->rollback && h > p->min_step) {
            double fac = SAFETY * pow(tol / e, 1.0 / (double)k);
            fac = clamp(fac, FAC_MIN, SAFETY);
            h = clamp((dt < h ? dt : h) * fac, p->min_step, p->h); /* strictly shorter: ends */
            p->rejected += 1;
            if ((rc = states_call(p, 1, t)) != VBI_OK)
                return rc;
            memcpy(p->y, p->stack + nc, sizeof(double) * nc); /* y_n: what the restored inputs hold */
            retried = 1;
            continue;
        }
        if (e > tol)
            p->over_tolerance += 1;
        note_error(p, e, where, t_next);
        if ((rc = cosim_check_and_push(p, t_next)) != VBI_OK)
            return rc;
        p->hist_t[2] = p->hist_t[1];
        p->hist_t[1] = p->hist_t[0];
        p->hist_t[0] = t_next;
        p->t = t_next;
        p->n += 1;
        if (p->h_min_taken == 0.0 || dt < p->h_min_taken)
            p->h_min_taken = dt;
        if (dt > p->h_max_taken)
            p->h_max_taken = dt;
        control(p, e, k, dt, h, cut, retried);
        if ((rc = cosim_energy_update(p, dt, t_next)) != VBI_OK)
            return rc;
        if ((rc = cosim_error_check(p, t_next)) != VBI_OK)
            return rc;
        if (lands) {
            if ((rc = cosim_record_row(p, 0, t_next)) != VBI_OK)
                return rc;
            p->next_output += 1;
            p->done = p->next_output > p->n_outputs;
        }
        return VBI_OK;
    }
}

void cosim_adaptive_start(VbiCosim *p)
{
    p->t = p->t0;
    for (int i = 0; i < VBI_HISTORY; ++i)
        p->hist_t[i] = p->t0;
    p->h_now = p->h_next = p->h_first;
    p->err_prev = p->step_tolerance;
    p->next_output = 1;
    p->rejected = p->over_tolerance = 0;
    p->h_min_taken = p->h_max_taken = 0.0;
    p->done = 0;
}

int32_t cosim_adaptive_run(VbiCosim *p, int64_t steps)
{
    int32_t rc = VBI_OK;
    for (int64_t s = 0; rc == VBI_OK && s < steps && !p->done; ++s)
        rc = adaptive_step(p);
    if (p->rollback) { /* the snapshots live for one call: none is held between chunks */
        for (int32_t i = 0; i < p->n_fmus; ++i) {
            if (p->states[i] == NULL)
                continue;
            const VbiFmu *f = &p->fmus[i];
            VbiError keep = p->error;
            int32_t freed = cosim_fmi(p, f->free_fmu_state(f->component, &p->states[i]), VBI_F_FREE_FMU_STATE, i, p->t);
            p->states[i] = NULL;
            if (rc != VBI_OK)
                p->error = keep;
            else
                rc = freed;
        }
    }
    return rc;
}

/* the adaptive tables and numbers (vbi_cosim_validate); 0 or a message */
int32_t cosim_adaptive_validate(VbiCosim *p, char *message, size_t size)
{
    const char *why = NULL;
    if (p->scheme == VBI_ITERATIVE)
        why = "adaptive steps with the iterative scheme are not supported";
    else if (!(p->step_tolerance > 0.0) || !(p->min_step > 0.0) || !(p->min_step <= p->h) ||
             !(p->h_first >= p->min_step && p->h_first <= p->h))
        why = "step_tolerance, min_step must be > 0, min_step <= h_first <= max_step (h)";
    else if (!(p->output_interval > 0.0) || !isfinite(p->output_interval) || !(p->t_stop > p->t0) ||
             !isfinite(p->t_stop) || p->n_outputs < 1)
        why = "output_interval > 0, t_stop > t0 and n_outputs >= 1 expected";
    else if (p->n_conn > 0 && (p->orders == NULL || p->interp == NULL || p->carries == NULL || p->taylor == NULL ||
                               p->scale_group == NULL || p->step_weights == NULL))
        why = "adaptive tables (orders, interp, carries, taylor, scale_group) or step_weights NULL";
    else if (p->row_capacity > 0 && p->row_times == NULL)
        why = "row_times NULL";
    else if (p->rollback && p->states == NULL)
        why = "rollback without a states buffer";
    for (int32_t i = 0; why == NULL && p->rollback && i < p->n_fmus; ++i) {
        const VbiFmu *f = &p->fmus[i];
        if (f->get_fmu_state == NULL || f->set_fmu_state == NULL || f->free_fmu_state == NULL)
            why = "rollback needs fmi2Get/Set/FreeFMUstate (FMI 3.0 fmi3Get/Set/FreeFMUState) of every FMU";
    }
    for (int32_t j = 0; why == NULL && j < p->n_conn; ++j) {
        const int32_t d1 = p->taylor[2 * j], d2 = p->taylor[2 * j + 1];
        if (p->orders[j] < 0 || p->orders[j] > VBI_HISTORY - 1 || p->scale_group[j] < 0 ||
            p->scale_group[j] >= p->n_conn || d1 < -1 || d1 >= p->n_conn || d2 < -1 || d2 >= p->n_conn ||
            (d2 >= 0 && d1 < 0))
            why = "a connection's order, scale_group or taylor partners out of range";
    }
    if (why == NULL)
        return VBI_OK;
    strncpy(message, why, size - 1);
    message[size - 1] = '\0';
    return VBI_BAD_PLAN;
}
