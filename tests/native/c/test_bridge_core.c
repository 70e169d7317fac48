/*
 * Unit tests of the bridge numerics core (bridge_fmu/native/bridge_core.c) against
 * independent references: closed-form SDOF responses, an RK4 integration with tiny
 * steps, the exact rigid-body polynomial, and the path-locate rules of shapes.py.
 * Exit status 0 when every check holds; each failure is printed.
 */
#include <math.h>
#include <stdio.h>

#include "bridge_core.h"

static int failures = 0;

static void check(int ok, const char *what, double got, double want)
{
    if (!ok) {
        printf("FAIL %s: got %.17g, want %.17g\n", what, got, want);
        failures++;
    }
}

static void close_to(const char *what, double got, double want, double rel)
{
    check(fabs(got - want) <= rel * fmax(fabs(want), 1e-300), what, got, want);
}

/* One step of one mode with the core. */
static void core_step(double w, double z, double h, double q0, double v0, double p0, double p1, double *q, double *v)
{
    double c[VBI_MODAL_NCOEF];
    vbi_modal_coefficients(1, &w, &z, h, c);
    vbi_modal_step(1, c, &q0, &v0, &p0, &p1, q, v);
}

/* RK4 of q'' + 2 z w q' + w^2 q = p0 + (p1 - p0) t / h with n substeps. */
static void rk4(double w, double z, double h, double q0, double v0, double p0, double p1, int n, double *q, double *v)
{
    double x = q0, y = v0, dt = h / n;
#define ACC(t, x, y) (p0 + (p1 - p0) * (t) / h - 2 * z * w * (y) - w * w * (x))
    for (int i = 0; i < n; i++) {
        double t = i * dt;
        double k1x = y, k1y = ACC(t, x, y);
        double k2x = y + 0.5 * dt * k1y, k2y = ACC(t + 0.5 * dt, x + 0.5 * dt * k1x, y + 0.5 * dt * k1y);
        double k3x = y + 0.5 * dt * k2y, k3y = ACC(t + 0.5 * dt, x + 0.5 * dt * k2x, y + 0.5 * dt * k2y);
        double k4x = y + dt * k3y, k4y = ACC(t + dt, x + dt * k3x, y + dt * k3y);
        x += dt / 6 * (k1x + 2 * k2x + 2 * k3x + k4x);
        y += dt / 6 * (k1y + 2 * k2y + 2 * k3y + k4y);
    }
#undef ACC
    *q = x;
    *v = y;
}

int main(void)
{
    double q, v;
    /* undamped, constant load from rest: q = p/w^2 (1 - cos wh), q' = p/w sin wh; both branches */
    const double thetas[] = {1e-6, 0.3, 0.5, 0.51, 3.0, 40.0, 1e4};
    for (unsigned i = 0; i < sizeof thetas / sizeof *thetas; i++) {
        const double w = 20.0, h = thetas[i] / w, p = 7.0;
        core_step(w, 0.0, h, 0.0, 0.0, p, p, &q, &v);
        close_to("undamped step load q", q, p / (w * w) * (2 * pow(sin(0.5 * w * h), 2)), 1e-12);
        close_to("undamped step load qd", v, p / w * sin(w * h), 1e-12);
    }
    /* every damping regime, linear load, initial state: against RK4 with 20000 substeps */
    const double zetas[] = {0.0, 0.05, 0.3, 0.999, 1.0, 1.001, 2.5, 50.0};
    const double ths[] = {0.05, 0.45, 2.0, 9.0};
    for (unsigned i = 0; i < sizeof zetas / sizeof *zetas; i++)
        for (unsigned j = 0; j < sizeof ths / sizeof *ths; j++) {
            const double w = 12.0, h = ths[j] / w;
            double qr, vr;
            if (zetas[i] * ths[j] > 50)
                continue; /* RK4 stiff there */
            core_step(w, zetas[i], h, 1e-3, -0.02, 3.0, -1.0, &q, &v);
            rk4(w, zetas[i], h, 1e-3, -0.02, 3.0, -1.0, 20000, &qr, &vr);
            close_to("damped q vs RK4", q, qr, 1e-9);
            close_to("damped qd vs RK4", v, vr, 1e-9);
        }
    /* strongly overdamped at huge theta: finite and at the quasi-static limit */
    core_step(1e3, 50.0, 10.0, 0.0, 0.0, 1.0, 1.0, &q, &v);
    close_to("overdamped quasi-static q", q, 1.0 / 1e6, 1e-6);
    /* rigid mode w = 0: q = q0 + v0 h + p0 h^2/3 + p1 h^2/6, q' = v0 + (p0 + p1) h / 2 */
    core_step(0.0, 0.0, 0.2, 0.5, -1.0, 2.0, 4.0, &q, &v);
    close_to("rigid q", q, 0.5 - 0.2 + 2.0 * 0.04 / 3 + 4.0 * 0.04 / 6, 1e-14);
    close_to("rigid qd", v, -1.0 + 3.0 * 0.2, 1e-14);
    /* the two branches agree across the series limit */
    {
        double w = 1.0, z = 0.2, ca[8], cb[8];
        vbi_modal_coefficients(1, &w, &z, 0.5, ca);
        vbi_modal_coefficients(1, &w, &z, 0.5 * (1 + 1e-12), cb);
        for (int k = 0; k < 8; k++)
            close_to("series vs closed form at the limit", cb[k], ca[k], 1e-10);
    }
    /* locate: the count of interior breaks <= s; ends on the path; outside is rigid ground */
    {
        const double breaks[] = {0.0, 1.0, 2.5, 4.0};
        const double coef[3 * 4] = {0};
        VbiPathShapes p = {3, breaks, coef};
        size_t seg;
        double x;
        struct {
            double s;
            int on;
            size_t seg;
        } cases[] = {{0.0, 1, 0}, {-0.0, 1, 0}, {0.5, 1, 0},    {1.0, 1, 1},       {2.5, 1, 2},
                     {3.9, 1, 2}, {4.0, 1, 2},  {-1e-12, 0, 0}, {4.0000001, 0, 0}, {1e300, 0, 0}};
        for (unsigned i = 0; i < sizeof cases / sizeof *cases; i++)
            for (size_t hint = 0; hint < 5; hint++) {
                int on = vbi_path_locate(&p, cases[i].s, hint, &seg, &x);
                check(on == cases[i].on, "locate on/off", on, cases[i].on);
                if (on) {
                    check(seg == cases[i].seg, "locate segment", (double)seg, (double)cases[i].seg);
                    close_to("locate x", x + breaks[seg], cases[i].s, 0);
                }
            }
    }
    /* shape rows: slopes and curvatures are the derivatives of the cubic; phi-only equals phi */
    {
        const double c[4 * 2] = {0.3, -1.0, 0.7, 2.0, -0.4, 0.5, 0.05, -0.25};
        double phi[2], dphi[2], ddphi[2], only[2], ph[2], dh[2], dd[2], e = 1e-5, x = 0.37;
        vbi_shape_rows(2, c, x, phi, dphi, ddphi);
        vbi_shape_values(2, c, x, only);
        for (int j = 0; j < 2; j++)
            check(only[j] == phi[j], "phi-only bit for bit", only[j], phi[j]);
        vbi_shape_rows(2, c, x + e, ph, dh, dd);
        double pm[2], dm[2], ddm[2];
        vbi_shape_rows(2, c, x - e, pm, dm, ddm);
        for (int j = 0; j < 2; j++) {
            close_to("dphi vs finite difference", dphi[j], (ph[j] - pm[j]) / (2 * e), 1e-8);
            close_to("ddphi vs finite difference", ddphi[j], (dh[j] - dm[j]) / (2 * e), 1e-8);
        }
    }
    /* contact outputs: total derivatives along a moving point */
    {
        const double dots[6] = {1, 2, 3, 4, 5, 6};
        double uz, duz, dduz;
        vbi_contact_outputs(dots, 10.0, &uz, &duz, &dduz);
        check(uz == 1 && duz == 2 + 10 * 4 && dduz == 3 + 2 * 10 * 5 + 100 * 6, "contact outputs", dduz,
              3 + 2 * 10 * 5 + 100 * 6);
    }
    /* modal accelerations and the state's finiteness probe they return: 0 exactly when every q, qd and
     * qdd is finite (odd n: the tail mode too), NaN when one is not; a non-finite force reaches q1 and qd1
     * through the step even where its coefficients are 0 (what the bridge's step relies on) */
    {
        const double tzw[3] = {0.1, 0.2, 0.0}, w2[3] = {4.0, 9.0, 0.0}, q[3] = {1.0, -2.0, 3.0},
                     qd[3] = {0.5, 0.25, -1.0}, p[3] = {10.0, 20.0, 30.0};
        double qdd[3], bad[3];
        check(vbi_modal_acceleration(3, tzw, w2, q, qd, p, qdd) == 0.0, "probe of a finite state", qdd[0], 0.0);
        for (int j = 0; j < 3; j++)
            check(qdd[j] == p[j] - tzw[j] * qd[j] - w2[j] * q[j], "modal acceleration", qdd[j],
                  p[j] - tzw[j] * qd[j] - w2[j] * q[j]);
        for (int j = 0; j < 3; j++)
            for (int which = 0; which < 3; which++) {
                double qq[3] = {q[0], q[1], q[2]}, vv[3] = {qd[0], qd[1], qd[2]}, pp[3] = {p[0], p[1], p[2]};
                double *x = which == 0 ? qq : which == 1 ? vv : pp;
                x[j] = j == 1 ? NAN : (which == 1 ? -INFINITY : INFINITY);
                /* the third mode has tzw = w2 = 0: its q and qd enter qdd only through the probe */
                check(isnan(vbi_modal_acceleration(3, tzw, w2, qq, vv, pp, bad)), "probe of a non-finite state",
                      (double)j, (double)which);
            }
        double c[VBI_MODAL_NCOEF] = {0}, q1, qd1;
        const double inf = INFINITY, zero = 0.0, one = 1.0;
        vbi_modal_step(1, c, &one, &one, &inf, &zero, &q1, &qd1);
        check(!isfinite(q1) && !isfinite(qd1), "a non-finite p0 through zero coefficients", q1, qd1);
    }
    printf("%s (%d failure%s)\n", failures ? "FAILED" : "ok", failures, failures == 1 ? "" : "s");
    return failures ? 1 : 0;
}
