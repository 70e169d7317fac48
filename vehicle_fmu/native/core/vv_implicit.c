/*
 * vv_implicit.c - implicit contacts (docs/interface.md, "The vehicle side of implicit contacts"):
 * the C twin of vehicle_kernels/stepping/implicit.py and VehicleRuntime.step_implicit. Over the
 * interval the vehicle rides on the deck surface
 *
 *     u(tau) = Hermite(uz, duz | uz_end, duz_end)(theta) + (3 C - h Cv) dFz theta^2 + (h Cv - 2 C) dFz theta^3
 *
 * (theta = tau / h, C and Cv the bridge's held-force compliances, dFz = -dF the increment of the
 * force held over the interval), and dF is solved by Newton's method so that the held force is
 * the mean of the contact forces over the interval (their RK4-weighted impulse / h). Same
 * algorithm, constants and operation order as the Python reference (the matrix-vector sums may
 * round differently: the backends agree to rounding, not bit for bit).
 */
#include "vehicle_core.h"
#include "vv_internal.h"

#include <math.h>
#include <stdio.h>
#include <string.h>

/* implicit.TOLERANCE, MAX_ITERATIONS, FD_STEP */
static const double TOLERANCE = 1e-11;
enum { MAX_ITERATIONS = 30 };
static const double FD_STEP = 1e-6;
/* Stage points (2 n_sub + 1 per interval) whose profile height and slope under every contact are
 * kept for the rest of a step: they do not depend on the force increment, so the Newton runs and
 * the Jacobian's columns read them instead of evaluating the profile again (same numbers; points
 * past this many, more than 512 substeps, are evaluated every time). */
enum { PROFILE_POINTS = 1025 };

typedef struct {
    double *x0, *xd0, *xt, *xdt, *xb, *xdb;    /* n: start state, trial and best result */
    double *R, *Rt, *step, *dFt, *a, *c, *imp; /* nc */
    double *wk, *wkb;                          /* nc: the contact forces' work on the surface, trial and best */
    double *f1, *f2, *f3, *f4;                 /* nc: stage forces */
    double *J, *Jlu;                           /* nc x nc */
    double *prof;                              /* PROFILE_POINTS x nc x (height, slope) */
    long prof_n;                               /* points of prof filled in this step */
} ImplicitWork;

size_t vv_implicit_doubles(int n, int nc)
{
    return 6 * (size_t)n + 13 * (size_t)nc + 2 * (size_t)nc * (size_t)nc + 2 * (size_t)PROFILE_POINTS * (size_t)nc;
}

static ImplicitWork layout(double *w, int n, int nc)
{
    ImplicitWork k;
    double **vn[] = {&k.x0, &k.xd0, &k.xt, &k.xdt, &k.xb, &k.xdb};
    double **vc[] = {&k.R, &k.Rt, &k.step, &k.dFt, &k.a, &k.c, &k.imp, &k.f1, &k.f2, &k.f3, &k.f4, &k.wk, &k.wkb};
    for (size_t i = 0; i < sizeof vn / sizeof vn[0]; i++, w += n)
        *vn[i] = w;
    for (size_t i = 0; i < sizeof vc / sizeof vc[0]; i++, w += nc)
        *vc[i] = w;
    k.J = w;
    k.Jlu = w + (size_t)nc * nc;
    k.prof = k.Jlu + (size_t)nc * nc;
    k.prof_n = 0;
    return k;
}

/* Elastic surface value, rate and acceleration at theta (deck_surface), a and c: the step
 * response's coefficients (3 C - h Cv) dFz and (h Cv - 2 C) dFz of this contact. */
static void deck(const VvResponse *b, int k, double h, double th, double a, double c, double *u, double *ud,
                 double *udd)
{
    const double th2 = th * th;
    const double h00 = 2 * th2 * th - 3 * th2 + 1, h10 = th2 * th - 2 * th2 + th, h01 = 3 * th2 - 2 * th2 * th,
                 h11 = th2 * th - th2;
    const double d00 = 6 * th2 - 6 * th, d10 = 3 * th2 - 4 * th + 1, d01 = 6 * th - 6 * th2, d11 = 3 * th2 - 2 * th;
    const double e00 = 12 * th - 6, e10 = 6 * th - 4, e01 = 6 - 12 * th, e11 = 6 * th - 2;
    const double a0 = b->uz[k], a1 = h * b->duz[k], b0 = b->uz_end[k], b1 = h * b->duz_end[k];
    *u = h00 * a0 + h10 * a1 + h01 * b0 + h11 * b1 + th2 * a + th2 * th * c;
    *ud = (d00 * a0 + d10 * a1 + d01 * b0 + d11 * b1 + 2 * th * a + 3 * th2 * c) / h;
    if (udd)
        *udd = (e00 * a0 + e10 * a1 + e01 * b0 + e11 * b1 + 2 * a + 6 * th * c) / (h * h);
}

static void coefficients(const VvResponse *b, int nc, double h, const double *dFz, double *a, double *c)
{
    for (int k = 0; k < nc; k++) {
        double sa = 0.0, sc = 0.0;
        for (int l = 0; l < nc; l++) {
            const double C = b->C[(size_t)k * nc + l], Cv = b->Cv[(size_t)k * nc + l];
            sa += (3.0 * C - h * Cv) * dFz[l];
            sc += (h * Cv - 2.0 * C) * dFz[l];
        }
        a[k] = sa;
        c[k] = sc;
    }
}

void vv_surface_end(const VvResponse *b, int nc, double h, const double *dFz, double *u, double *ud, double *udd)
{
    if (!b || !dFz || !u || !ud || !udd)
        return;
    for (int k = 0; k < nc; k++) {
        double su = 0.0, sv = 0.0, a = 0.0, c = 0.0, tu, tv;
        for (int l = 0; l < nc; l++) {
            const double C = b->C[(size_t)k * nc + l], Cv = b->Cv[(size_t)k * nc + l];
            su += C * dFz[l];
            sv += Cv * dFz[l];
            a += (3.0 * C - h * Cv) * dFz[l];
            c += (h * Cv - 2.0 * C) * dFz[l];
        }
        deck(b, k, h, 1.0, a, c, &tu, &tv, &udd[k]);
        u[k] = b->uz_end[k] + su;
        ud[k] = b->duz_end[k] + sv;
    }
}

/* Profile and deck surface under the contacts at t0 + tau, stage point `point` of the interval
 * (runtime.step_implicit's stage values); the profile from w->prof where this step has it. */
static int surface(VvVehicle *veh, const VvMotion *m, double t0, long point, double tau, double h, const VvResponse *b,
                   ImplicitWork *w, double *r, double *rd, char *err, size_t errlen)
{
    double dist, v;
    vv_travelled_many(t0 + tau, m, &dist, &v);
    const double th = tau / h;
    const int cached = point < w->prof_n, store = point == w->prof_n && point < PROFILE_POINTS;
    double *pc = cached || store ? w->prof + (size_t)point * 2 * (size_t)veh->nc : NULL;
    for (int c = 0; c < veh->nc; c++) {
        double ri, sl, u, ud;
        if (cached) {
            ri = pc[2 * c];
            sl = pc[2 * c + 1];
        } else {
            double s = m->start + dist - veh->c_offset[c];
            if (!(fabs(s) <= VV_MAX_POSITION)) {
                if (err)
                    snprintf(err, errlen,
                             "contact %d is at s = %g m at t = %.17g s: expected a finite path "
                             "coordinate within +-%g m (check speed, start and acceleration)",
                             c + 1, s, t0 + tau, VV_MAX_POSITION);
                return VV_ERROR;
            }
            vv_track_eval(veh, veh->c_track[c], s, &ri, &sl);
            if (store) {
                pc[2 * c] = ri;
                pc[2 * c + 1] = sl;
            }
        }
        deck(b, c, h, th, w->a[c], w->c[c], &u, &ud, NULL);
        r[c] = ri + u;
        rd[c] = sl * v + ud;
    }
    if (store)
        w->prof_n = point + 1;
    return VV_OK;
}

/* Elastic surface velocity of contact k at theta (the deck() rate), for the work sums. */
static double deck_rate(const VvResponse *b, int k, double h, double th, double a, double c)
{
    double u, ud;
    deck(b, k, h, th, a, c, &u, &ud, NULL);
    return ud;
}

/* RK4 over the interval from (x0, xd0) for the increment dF; result into (xt, xdt), R = the
 * impulse residual J - (F0 + dF) h, wk = the contact forces' work on the elastic surface
 * (compressive force times the surface's elastic rate, RK4-weighted like the impulse). */
static int run(VvVehicle *veh, const VvMotion *m, double t, double h, long n_sub, const VvResponse *b, const double *F0,
               const double *dF, ImplicitWork *w, char *err, size_t errlen)
{
    const int n = veh->n, nc = veh->nc;
    for (int k = 0; k < nc; k++)
        w->dFt[k] = -dF[k];
    coefficients(b, nc, h, w->dFt, w->a, w->c);
    memcpy(w->xt, w->x0, (size_t)n * sizeof(double));
    memcpy(w->xdt, w->xd0, (size_t)n * sizeof(double));
    for (int k = 0; k < nc; k++)
        w->imp[k] = w->wk[k] = 0.0;
    double *x = w->xt, *xd = w->xdt;
    const double half = h / (double)(2 * n_sub), dt = h / (double)n_sub;
    double *r0 = veh->r, *rd0 = veh->rd, *r1 = veh->r2, *rd1 = veh->rd2, *rn = veh->r3, *rdn = veh->rd3;
    if (surface(veh, m, t, 0, 0.0, h, b, w, r0, rd0, err, errlen) != VV_OK)
        return VV_ERROR;
    for (long i = 0; i < n_sub; i++) {
        long j = 2 * i;
        double acc = vv_acceleration_at(t + (double)(j + 1) * half, m);
        if (surface(veh, m, t, j + 1, (double)(j + 1) * half, h, b, w, r1, rd1, err, errlen) != VV_OK ||
            surface(veh, m, t, j + 2, (double)(j + 2) * half, h, b, w, rn, rdn, err, errlen) != VV_OK)
            return VV_ERROR;
        vv_rk4_substep(veh, x, xd, r0, rd0, r1, rd1, rn, rdn, acc, dt, w->f1, w->f2, w->f3, w->imp);
        const double th0 = (double)j * half / h, th1 = (double)(j + 1) * half / h, th2 = (double)(j + 2) * half / h;
        for (int k = 0; k < nc; k++) {
            const double u1 = deck_rate(b, k, h, th1, w->a[k], w->c[k]);
            w->wk[k] = w->wk[k] +
                       dt / 6.0 *
                           (w->f1[k] * deck_rate(b, k, h, th0, w->a[k], w->c[k]) + 2.0 * (w->f2[k] + w->f3[k]) * u1 +
                            veh->F[k] * deck_rate(b, k, h, th2, w->a[k], w->c[k]));
        }
        double *tr = r0, *trd = rd0;
        r0 = rn;
        rd0 = rdn;
        rn = tr;
        rdn = trd;
    }
    for (int k = 0; k < nc; k++)
        w->Rt[k] = w->imp[k] - (F0[k] + dF[k]) * h;
    return VV_OK;
}

/* max |v_i|, NaN if any is NaN (numpy's max) */
static double max_abs(const double *v, int n)
{
    double m = 0.0;
    for (int i = 0; i < n; i++) {
        if (isnan(v[i]))
            return v[i];
        m = fabs(v[i]) > m ? fabs(v[i]) : m;
    }
    return m;
}

/* The work the contact force's variation within the interval does on the deck surface, bridge
 * sign (Fz = -F): int (Fz - Fz_held) du/dt dtau = (F0 + dF) (u(h) - u(0)) - wk, u the elastic
 * surface for the held force's increment dFz = -dF (u(0) = uz, u(h) = uz_end + C dFz). The bridge,
 * given the held mean, receives the first term; the vehicle's contacts did the second. */
static void work_error_of(const VvResponse *b, int nc, const double *F0, const double *dF, const double *wk,
                          double *out)
{
    for (int k = 0; k < nc; k++) {
        double end = b->uz_end[k];
        for (int l = 0; l < nc; l++)
            end = end - b->C[(size_t)k * nc + l] * dF[l];
        out[k] = (F0[k] + dF[k]) * (end - b->uz[k]) - wk[k];
    }
}

/* The residual's scale (N s): the largest of 1 N, max |F0| and the weight per contact, times h. */
static double residual_scale(const VvVehicle *veh, const double *F0, int nc, double h)
{
    double scale = 1.0, wt = isfinite(veh->weight) ? veh->weight / (double)(nc > 1 ? nc : 1) : 0.0;
    double f0max = max_abs(F0, nc);
    scale = f0max > scale ? f0max : scale;
    scale = (wt > scale ? wt : scale) * h;
    return scale;
}

/* live[l]: the force of contact l moves some deck surface (column l of C or Cv is not zero). */
static void live_columns(const VvResponse *b, int nc, int *live)
{
    for (int l = 0; l < nc; l++) {
        double col = 0.0, colv = 0.0;
        for (int k = 0; k < nc; k++) {
            col += fabs(b->C[(size_t)k * nc + l]);
            colv += fabs(b->Cv[(size_t)k * nc + l]);
        }
        live[l] = col + colv > 0.0;
    }
}

/* The trial run (xt, xdt, Rt, wk) becomes the best one (xb, xdb, R, wkb). */
static void keep_trial(ImplicitWork *w, int n, int nc)
{
    memcpy(w->R, w->Rt, (size_t)nc * sizeof(double));
    memcpy(w->xb, w->xt, (size_t)n * sizeof(double));
    memcpy(w->xdb, w->xdt, (size_t)n * sizeof(double));
    memcpy(w->wkb, w->wk, (size_t)nc * sizeof(double));
}

/* w->J = dR/d(dF) by forward differences of step FD_STEP scale / h in each live column (dead
 * columns: the held impulse's -h on the diagonal). */
static int jacobian(VvVehicle *veh, const VvMotion *m, double t, double h, long n_sub, const VvResponse *b,
                    const double *F0, const double *dF, ImplicitWork *w, const int *live, double scale, char *err,
                    size_t errlen)
{
    const int nc = veh->nc;
    const double eps = FD_STEP * scale / h;
    for (size_t i = 0; i < (size_t)nc * nc; i++)
        w->J[i] = 0.0;
    for (int k = 0; k < nc; k++)
        w->J[(size_t)k * nc + k] = -h;
    for (int l = 0; l < nc; l++) {
        if (!live[l])
            continue;
        memcpy(w->step, dF, (size_t)nc * sizeof(double));
        w->step[l] = w->step[l] + eps;
        if (run(veh, m, t, h, n_sub, b, F0, w->step, w, err, errlen) != VV_OK)
            return VV_ERROR;
        for (int k = 0; k < nc; k++)
            w->J[(size_t)k * nc + l] = (w->Rt[k] - w->R[k]) / eps;
    }
    return VV_OK;
}

int vv_step_implicit(VvVehicle *veh, const VvMotion *m, double *x, double *xd, double t, double h, const VvResponse *b,
                     const double *F0, const double *guess, double *dF, double *work, int *iwork, int *iterations,
                     double *work_error, char *err, size_t errlen)
{
    if (!veh || !m || !x || !xd || !b || !b->uz || !b->duz || !b->uz_end || !b->duz_end || !b->C || !b->Cv || !F0 ||
        !guess || !dF || !work || !iwork || !iterations || !work_error)
        return VV_ERROR;
    const int n = veh->n, nc = veh->nc;
    *iterations = 0;
    if (n == 0 || h <= 0.0) { /* prescribed forces: the held force is the load */
        for (int k = 0; k < nc; k++) {
            dF[k] = veh->load[k] - F0[k];
            work_error[k] = 0.0;
        }
        return VV_OK;
    }
    long n_sub = vv_substeps(veh, m, t, h);
    if (n_sub == 0) {
        if (err)
            snprintf(err, errlen,
                     "a communication step of h = %g s needs more than %ld RK4 substeps: "
                     "expected a shorter step",
                     h, VV_MAX_SUBSTEPS);
        return VV_ERROR;
    }
    ImplicitWork w = layout(work, n, nc);
    int *live = iwork, *piv = iwork + nc;
    memcpy(w.x0, x, (size_t)n * sizeof(double));
    memcpy(w.xd0, xd, (size_t)n * sizeof(double));
    const double scale = residual_scale(veh, F0, nc, h);
    const double tol = TOLERANCE * scale;
    live_columns(b, nc, live);
    memcpy(dF, guess, (size_t)nc * sizeof(double));
    if (run(veh, m, t, h, n_sub, b, F0, dF, &w, err, errlen) != VV_OK)
        return VV_ERROR;
    keep_trial(&w, n, nc);
    int have_jac = 0;
    for (int it = 0; it <= MAX_ITERATIONS; it++) {
        if (max_abs(w.R, nc) <= tol) {
            memcpy(x, w.xb, (size_t)n * sizeof(double));
            memcpy(xd, w.xdb, (size_t)n * sizeof(double));
            if (vv_state_finite(x, xd, n, t, h, err, errlen) != VV_OK)
                return VV_ERROR;
            work_error_of(b, nc, F0, dF, w.wkb, work_error);
            *iterations = it;
            return VV_OK;
        }
        if (it == MAX_ITERATIONS || !(max_abs(w.R, nc) < HUGE_VAL)) /* NaN, inf: no way on */
            break;
        if (!have_jac) {
            if (jacobian(veh, m, t, h, n_sub, b, F0, dF, &w, live, scale, err, errlen) != VV_OK)
                return VV_ERROR;
            have_jac = 1;
        }
        memcpy(w.Jlu, w.J, (size_t)nc * nc * sizeof(double));
        memcpy(w.step, w.R, (size_t)nc * sizeof(double));
        if (vv_lu_solve(w.Jlu, nc, w.step, piv) != VV_OK)
            break;
        for (int k = 0; k < nc; k++)
            w.step[k] = dF[k] - w.step[k];
        if (run(veh, m, t, h, n_sub, b, F0, w.step, &w, err, errlen) != VV_OK)
            return VV_ERROR;
        if (max_abs(w.Rt, nc) > 0.5 * max_abs(w.R, nc))
            have_jac = 0; /* slow or no progress (a contact opened or closed): a fresh Jacobian */
        memcpy(dF, w.step, (size_t)nc * sizeof(double));
        keep_trial(&w, n, nc);
    }
    if (err)
        snprintf(err, errlen,
                 "implicit contacts: no contact force found for the step from t = %.17g s (h = %g s) "
                 "after %d Newton iterations (impulse residual %g N s): expected a shorter step",
                 t, h, MAX_ITERATIONS, max_abs(w.R, nc));
    return VV_ERROR;
}
