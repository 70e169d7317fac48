/*
 * bridge_model.c - the bridge FMU's model for the FMI 2.0 wrapper
 * (vbi_common/native/fmi2): ports, state and one exchange step, over the numerics
 * of bridge_core.c and the model data of bridge_data.c.
 *
 * Semantics (the same as bridge_fmu/routes/modal/vbi_bridge_slave.py and docs/interface.md):
 * - over [t, t + h] the generalized force is linear from p0 = Phi(s)^T Fz to
 *   p1 = Phi(s + v h)^T (Fz + dFz h); every mode is advanced exactly;
 * - the force slope of contact k is the first derivative of contact[k].Fz set with
 *   fmi2SetRealInputDerivatives for this step, else the input contact[k].dFz; a
 *   derivative is used by the next fmi2DoStep only (cleared after it and by reset);
 *   derivatives of every other input are accepted and ignored (the bridge moves the
 *   point with v itself), as are derivatives of order >= 2;
 * - outputs are evaluated at the contacts' s, and after a step at the predicted
 *   s + v h until the master sets s; a contact off its path is on rigid ground
 *   (it loads nothing and sees zero deflection);
 * - before the first step the modal accelerations follow the inputs:
 *   qdd = Phi(s)^T Fz - 2 zeta w qd - w^2 q;
 * - bridges with longitudinal forces (flag of the model file) take contact[k].Fx linear
 *   over the interval with contact[k].dFx (or the derivative of Fx, as for Fz) and load
 *   the modes through the longitudinal shapes Psi(s): p += Psi(s)^T Fx; the same shapes give
 *   the outputs contact[k].ux = Psi(s) q and contact[k].dux = Psi(s) qd + v Psi'(s) q (flag bit 4);
 * - bridges with lateral DOFs (flag bit 7) take contact[k].Fy likewise (slope dFy or its
 *   derivative) through the lateral shapes Chi(s): p += Chi(s)^T Fy; the same shapes give
 *   contact[k].uy, duy, dduy as Phi gives uz, duz, dduz;
 * - monitor twist = twist rows . q; a support reaction = rows . (q, qd, qdd) plus the
 *   influence lines of the forces the accelerations follow (f_eval: the inputs before
 *   the first step, Fz + dFz h after a step) at the contacts' s_eval;
 * - contact compliance (flag bit 3 of the model file; docs/interface.md, "Contact compliance
 *   of the bridge"): contact[k].C[l] = Phi(s'_k) diag(c1q(H)) Phi(s'_l)^T with H = compliance_step
 *   and s' = s_eval + v H + a H^2/2, the derivative d uz_k(t + H) / d Fz_l(t + H) of the next
 *   step of length H (Fz ramped from its value at t); flag bit 5: the held-force end values
 *   uz_end, duz_end and Cv = d duz(t + H) / d Fz(t + H); all zero while compliance_step = 0
 *   (bridge_compliance.c, bridge_fmu/routes/modal/compliance.py).
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "bridge_model.h"

/* ---- shapes at the contacts ---------------------------------------------------- */

/* The coefficients of the segment contact k's s lies on, its local coordinate *x; NULL when s is off
 * the contact's path (rigid ground). The segment is kept as the next search's first guess. */
const double *bridge_segment_at(Bridge *b, size_t k, double s, double *x)
{
    const VbiPathShapes *path = &b->data.paths[b->data.contact_path[k]];
    size_t seg;
    if (!vbi_path_locate(path, s, b->row_seg[k], &seg, x))
        return NULL;
    b->row_seg[k] = seg;
    return path->coef + seg * 4 * b->nm;
}

/* out += F * (values of the per-path table `tables` with n columns at contact k's s);
 * nothing when s is off the path. */
void bridge_add_table(Bridge *b, size_t k, double s, const double *const *tables, size_t n, double F, double *out)
{
    const size_t path_index = b->data.contact_path[k];
    const VbiPathShapes *path = &b->data.paths[path_index];
    size_t seg;
    double x;
    if (F == 0.0 || !vbi_path_locate(path, s, b->row_seg[k], &seg, &x))
        return;
    vbi_shape_values(n, tables[path_index] + seg * 4 * n, x, b->tmp);
    vbi_axpy(n, F, b->tmp, out);
}

/* The generalized forces of every contact from one end of a step (e0) and, unless e1 is NULL (then
 * p1 is untouched), from the other: p0 = Phi(s0)^T F0 + Psi(s0)^T X0 + Chi(s0)^T Y0, p1 likewise at
 * e1. The Fz loads of all contacts first, in one pass over the coefficients per contact where both
 * ends lie on one segment (the usual case: a step moves a contact by v h), then each contact's Fx
 * and Fy tables. Every caller that must reproduce a step's forces calls this (the compliance's end
 * values, the forces before the first step): the same numbers. A zero force adds nothing. */
/* b->loads of every contact from e0 and e1 (NULL: no p1 loads), and with e1 b->at, the segments at its
 * ends (where the outputs are after a step). */
static void prepare_loads(Bridge *b, const BridgeEnd *e0, const BridgeEnd *e1)
{
    for (size_t k = 0; k < b->nc; k++) {
        VbiContactLoad *L = &b->loads[k];
        L->F0 = e0->F[k];
        L->c0 = bridge_segment_at(b, k, e0->s[k], &L->x0);
        if (L->F0 == 0.0)
            L->c0 = NULL;
        L->c1 = NULL;
        if (e1) {
            L->F1 = e1->F[k];
            L->c1 = b->at[k].coef = bridge_segment_at(b, k, e1->s[k], &L->x1);
            b->at[k].x = L->x1;
            if (L->F1 == 0.0)
                L->c1 = NULL;
        }
    }
}

void bridge_loads(Bridge *b, const BridgeEnd *e0, const BridgeEnd *e1, double *p0, double *p1)
{
    const size_t nm = b->nm, nc = b->nc;
    memset(p0, 0, nm * sizeof *p0);
    if (e1)
        memset(p1, 0, nm * sizeof *p1);
    prepare_loads(b, e0, e1);
    vbi_contact_loads(nm, nc, b->loads, p0, e1 ? p1 : b->tmp); /* tmp: not touched without e1 */
    for (size_t k = 0; k < nc; k++) {
        if (e0->X)
            bridge_add_table(b, k, e0->s[k], b->data.fx_coef, nm, e0->X[k], p0);
        if (e1 && e1->X)
            bridge_add_table(b, k, e1->s[k], b->data.fx_coef, nm, e1->X[k], p1);
        if (e0->Y)
            bridge_add_table(b, k, e0->s[k], b->data.fy_coef, nm, e0->Y[k], p0);
        if (e1 && e1->Y)
            bridge_add_table(b, k, e1->s[k], b->data.fy_coef, nm, e1->Y[k], p1);
    }
}

/* Which of a failed step's numbers is not finite: -1 a generalized force (p0 or p1), else -2 a modal
 * coordinate. A non-finite p0 or p1 always makes q1, qd1 or qdd1 non-finite (each enters them through
 * a product and a sum, and 0 x is NaN for a non-finite x), so the state's probe catches both and the
 * forces are looked at only when it fails. */
static int step_state_failure(const Bridge *b)
{
    return vbi_all_finite(2 * b->nm, b->p0) ? -2 : -1; /* p0 and p1 */
}

/* A step's numbers block by block where no Fx or Fy tables load the modes: per block of modes the
 * loads of every contact, the modal step and accelerations of the block, then the contact dots of
 * the block at the step's end (b->at) while its coefficients are still in the cache: the end outputs'
 * dots (b->dots, b->eager = 1) come with the step instead of from a second pass over the
 * coefficients. The same numbers as bridge_loads, vbi_modal_step and vbi_contact_dots; -1 when a
 * generalized force is not finite, -2 when a modal coordinate is not (checked over all blocks). */
static int step_blocks(Bridge *b, const BridgeEnd *e0, const BridgeEnd *e1, const double *c)
{
    const size_t nm = b->nm, nc = b->nc;
    double probe = 0.0;
    memset(b->p0, 0, 2 * nm * sizeof *b->p0); /* p0 and p1 */
    prepare_loads(b, e0, e1);
    for (size_t jb = 0; jb < nm; jb += VBI_MODE_BLOCK) {
        const size_t m = vbi_mode_block(nm, jb);
        vbi_contact_loads_block(nm, jb, m, nc, b->loads, b->p0, b->p1);
        vbi_modal_step_block(nm, jb, m, c, b->q, b->qd, b->p0, b->p1, b->q1, b->qd1);
        probe += vbi_modal_acceleration(m, b->two_zeta_omega + jb, b->omega2 + jb, b->q1 + jb, b->qd1 + jb, b->p1 + jb,
                                        b->qdd1 + jb);
        vbi_contact_dots_block(nm, jb, m, nc, b->at, b->q1, b->qd1, b->qdd1, b->sums);
    }
    if (probe != 0.0) /* NaN: a state value is not finite */
        return step_state_failure(b);
    vbi_contact_dots_finish(nc, b->at, b->sums, b->dots);
    return 0;
}

const double *bridge_coefficients(Bridge *b, double h)
{
    const size_t block = VBI_MODAL_NCOEF * b->nm;
    if (b->cache_n > 0 && b->cache_h[b->cache_last] == h)
        return b->coef + block * (size_t)b->cache_last;
    for (int i = 0; i < b->cache_n; i++)
        if (b->cache_h[i] == h) {
            b->cache_last = i;
            return b->coef + block * (size_t)i;
        }
    int slot;
    if (b->cache_n < COEFFICIENT_CACHE_SIZE) {
        slot = b->cache_n++;
    } else {
        slot = b->cache_next;
        b->cache_next = (b->cache_next + 1) % COEFFICIENT_CACHE_SIZE;
    }
    double *c = b->coef + block * (size_t)slot;
    vbi_modal_coefficients(b->nm, b->data.omega, b->data.zeta, h, c);
    b->cache_h[slot] = h;
    b->cache_last = slot;
    return c;
}

/* ---- outputs ------------------------------------------------------------------- */

/* contact[k].ux = Psi(s) q, the longitudinal displacement of the deck surface at the contact,
 * and its total time derivative dux = Psi(s) qd + v Psi'(s) q; both 0 off the path. */
static void longitudinal(Bridge *b, size_t k, double s, double *ux, double *dux)
{
    const size_t nm = b->nm, path_index = b->data.contact_path[k];
    size_t seg;
    double x;
    *ux = *dux = 0.0;
    if (!vbi_path_locate(&b->data.paths[path_index], s, b->row_seg[k], &seg, &x))
        return;
    double *psi = b->xrow, *dpsi = b->xrow + nm;
    vbi_shape_rows(nm, b->data.fx_coef[path_index] + seg * 4 * nm, x, psi, dpsi, b->xrow + 2 * nm);
    *ux = vbi_dot(nm, psi, b->q);
    *dux = vbi_dot(nm, psi, b->qd) + bridge_input(b, ROLE_V, k) * vbi_dot(nm, dpsi, b->q);
}

/* contact[k].uy = Chi(s) q and its total time derivatives (as uz from Phi); all 0 off the path. */
static void lateral(Bridge *b, size_t k, double s, double *uy, double *duy, double *dduy)
{
    const size_t nm = b->nm, path_index = b->data.contact_path[k];
    size_t seg;
    double x, dots[6];
    *uy = *duy = *dduy = 0.0;
    if (!vbi_path_locate(&b->data.paths[path_index], s, b->row_seg[k], &seg, &x))
        return;
    const VbiContactAt at = {b->data.fy_coef[path_index] + seg * 4 * nm, x};
    double sums[48];
    vbi_contact_dots(nm, 1, &at, b->q, b->qd, b->qdd, sums, dots);
    vbi_contact_outputs(dots, bridge_input(b, ROLE_V, k), uy, duy, dduy);
    const double a = bridge_input(b, ROLE_A, k);
    if (a != 0.0)
        *dduy = *dduy + a * dots[3];
}

/* 1 if every output value is finite, else 0 after a message naming the first that is not. Every value
 * first (a probe without a branch per value); the outputs one by one only when one is not. */
static int outputs_finite(const Bridge *b)
{
    const double *val = b->values;
    if (vbi_all_finite(b->nv, val))
        return 1;
    for (size_t i = 0; i < b->nv; i++) {
        if (b->vars[i].causality == VBI_OUTPUT && !isfinite(val[i])) {
            vbi_log(b->env, VBI_ERROR,
                    "%s evaluates to %g: the inputs are out of range (e.g. a speed so large "
                    "that v^2 times the curvature overflows)",
                    b->data.names[i], val[i]);
            return 0;
        }
    }
    return 1;
}

static VbiStatus compute_outputs(Bridge *b)
{
    const size_t nm = b->nm;
    if (*b->started == 0.0) {
        const int hz = b->data.counts.horizontal, ly = b->data.counts.lateral;
        for (size_t k = 0; k < b->nc; k++) {
            b->s0[k] = bridge_input(b, ROLE_S, k);
            b->f0[k] = bridge_input(b, ROLE_FZ, k);
            b->f_eval[k] = b->f0[k];
            b->x0[k] = b->fx_eval[k] = hz ? bridge_input(b, ROLE_FX, k) : 0.0;
            b->y0[k] = b->fy_eval[k] = ly ? bridge_input(b, ROLE_FY, k) : 0.0;
        }
        const BridgeEnd e0 = {b->s0, b->f0, hz ? b->x0 : NULL, ly ? b->y0 : NULL};
        bridge_loads(b, &e0, NULL, b->p0, NULL);
        (void)vbi_modal_acceleration(nm, b->two_zeta_omega, b->omega2, b->q, b->qd, b->p0, b->qdd);
    }
    double *val = b->values;
    if (!b->eager) { /* else the step's own dots at s_eval hold (step_blocks) */
        for (size_t k = 0; k < b->nc; k++)
            b->at[k].coef = bridge_segment_at(b, k, b->s_eval[k], &b->at[k].x);
        vbi_contact_dots(nm, b->nc, b->at, b->q, b->qd, b->qdd, b->sums, b->dots);
    }
    for (size_t k = 0; k < b->nc; k++) {
        double uz = 0.0, duz = 0.0, dduz = 0.0;
        if (b->at[k].coef) {
            const double *dots = b->dots + 6 * k;
            vbi_contact_outputs(dots, bridge_input(b, ROLE_V, k), &uz, &duz, &dduz);
            const double a = bridge_input(b, ROLE_A, k);
            if (a != 0.0) /* the path acceleration's term s'' Phi' q; none at constant speed */
                dduz = dduz + a * dots[3];
        }
        val[b->vr_of[ROLE_UZ][k]] = uz;
        val[b->vr_of[ROLE_DUZ][k]] = duz;
        val[b->vr_of[ROLE_DDUZ][k]] = dduz;
        if (b->data.counts.longitudinal)
            longitudinal(b, k, b->s_eval[k], &val[b->vr_of[ROLE_UX][k]], &val[b->vr_of[ROLE_DUX][k]]);
        if (b->data.counts.lateral)
            lateral(b, k, b->s_eval[k], &val[b->vr_of[ROLE_UY][k]], &val[b->vr_of[ROLE_DUY][k]],
                    &val[b->vr_of[ROLE_DDUY][k]]);
    }
    for (size_t m = 0; m < b->nmon; m++) {
        const double *phi = b->data.monitor_phi + nm * m;
        val[b->vr_of[ROLE_MONITOR_UZ][m]] = vbi_dot(nm, phi, b->q);
        val[b->vr_of[ROLE_MONITOR_AZ][m]] = vbi_dot(nm, phi, b->qdd);
        if (b->data.counts.has_moment)
            val[b->vr_of[ROLE_MONITOR_MY][m]] = vbi_dot(nm, b->data.monitor_moment + nm * m, b->q);
        if (b->data.monitor_twist)
            val[b->vr_of[ROLE_MONITOR_TWIST][m]] = vbi_dot(nm, b->data.monitor_twist + nm * m, b->q);
        if (b->data.monitor_pad) { /* a track: rail pad and ballast forces of the nearest seat */
            val[b->vr_of[ROLE_MONITOR_PAD][m]] = vbi_dot(nm, b->data.monitor_pad + nm * m, b->q);
            val[b->vr_of[ROLE_MONITOR_BALLAST][m]] = vbi_dot(nm, b->data.monitor_ballast + nm * m, b->q);
        }
    }
    if (b->nr) {
        const double *rows = b->data.reaction_rows;
        for (size_t i = 0; i < b->nr; i++)
            b->reac[i] = vbi_dot(nm, rows + nm * i, b->q) + vbi_dot(nm, rows + nm * (b->nr + i), b->qd) +
                         vbi_dot(nm, rows + nm * (2 * b->nr + i), b->qdd);
        for (size_t k = 0; k < b->nc; k++) {
            bridge_add_table(b, k, b->s_eval[k], b->data.rz_coef, b->nr, b->f_eval[k], b->reac);
            if (b->data.counts.horizontal)
                bridge_add_table(b, k, b->s_eval[k], b->data.rx_coef, b->nr, b->fx_eval[k], b->reac);
        }
        for (size_t i = 0; i < b->nr; i++)
            val[b->vr_of[ROLE_REACTION][i]] = b->reac[i];
    }
    if (b->data.counts.compliance)
        bridge_compliance(b);
    if (!outputs_finite(b))
        return VBI_ERROR;
    b->dirty = 0;
    return VBI_OK;
}

/* ---- model callbacks ----------------------------------------------------------- */

static const VbiVariable *bridge_variables(const void *model, VbiType type, size_t *count)
{
    const Bridge *b = model;
    *count = type == VBI_REAL ? b->nv : 0;
    return type == VBI_REAL ? b->vars : NULL;
}

static const char *bridge_variable_name(const void *model, VbiType type, unsigned int vr)
{
    const Bridge *b = model;
    return type == VBI_REAL && vr < b->nv ? b->data.names[vr] : "(no such variable)";
}

static VbiStatus bridge_get_real(void *model, const unsigned int vr[], size_t n, double value[])
{
    Bridge *b = model;
    if (b->dirty) {
        for (size_t i = 0; i < n; i++) {
            if (b->vars[vr[i]].causality == VBI_OUTPUT) {
                VbiStatus st = compute_outputs(b);
                if (st != VBI_OK)
                    return st;
                break;
            }
        }
    }
    for (size_t i = 0; i < n; i++)
        value[i] = b->values[vr[i]];
    return VBI_OK;
}

static VbiStatus bridge_set_real(void *model, const unsigned int vr[], size_t n, const double value[])
{
    Bridge *b = model;
    for (size_t i = 0; i < n; i++)
        if (b->data.variables[vr[i]].role == ROLE_COMPLIANCE_STEP && !(value[i] >= 0.0)) {
            vbi_log(b->env, VBI_ERROR,
                    "compliance_step = %g s: expected >= 0 (0: no compliance computed); "
                    "nothing set",
                    value[i]);
            return VBI_ERROR;
        }
    for (size_t i = 0; i < n; i++) {
        b->values[vr[i]] = value[i];
        const BridgeVariable *v = &b->data.variables[vr[i]];
        if (v->role == ROLE_S) {
            if (!(value[i] == b->s_eval[v->index]))
                b->eager = 0; /* the step's dots were at the position it predicted */
            b->s_eval[v->index] = value[i];
        }
    }
    b->dirty = 1;
    return VBI_OK;
}

static VbiStatus bridge_set_input_derivative(void *model, unsigned int vr, int order, double value)
{
    Bridge *b = model;
    const BridgeVariable *v = &b->data.variables[vr];
    if (v->role == ROLE_FZ && order == 1) {
        b->dfz_slope[v->index] = value;
        b->dfz_slope_set[v->index] = 1.0;
    } else if (v->role == ROLE_FX && order == 1) {
        b->dfx_slope[v->index] = value;
        b->dfx_slope_set[v->index] = 1.0;
    } else if (v->role == ROLE_FY && order == 1) {
        b->dfy_slope[v->index] = value;
        b->dfy_slope_set[v->index] = 1.0;
    } else {
        vbi_log(b->env, VBI_OK,
                "derivative of order %d of %s ignored (the bridge takes Fz linear over a step and "
                "moves the contact with v)",
                order, b->data.names[vr]);
    }
    return VBI_OK;
}

static size_t largest(const Bridge *b, BridgeRole role, double *value)
{
    size_t at = 0;
    for (size_t k = 0; k < b->nc; k++)
        if (fabs(bridge_input(b, role, k)) > fabs(bridge_input(b, role, at)))
            at = k;
    *value = bridge_input(b, role, at);
    return at;
}

static VbiStatus step_failed(const Bridge *b, double t, double h, const char *what)
{
    double F, v;
    size_t kF = largest(b, ROLE_FZ, &F), kv = largest(b, ROLE_V, &v);
    vbi_log(b->env, VBI_ERROR,
            "the step from t = %.17g over h = %g s gives %s; the inputs or the step are out "
            "of range (largest |Fz|: contact[%zu].Fz = %g N, largest |v|: contact[%zu].v = %g m/s); "
            "the state is unchanged",
            t, h, what, kF + 1, F, kv + 1, v);
    return VBI_ERROR;
}

static VbiStatus bridge_do_step(void *model, double t, double h)
{
    Bridge *b = model;
    const size_t nm = b->nm, nc = b->nc;
    for (size_t k = 0; k < nc; k++) {
        const double s = bridge_input(b, ROLE_S, k), v = bridge_input(b, ROLE_V, k), F = bridge_input(b, ROLE_FZ, k);
        /* integrator inputs of the interval (vbi_bridge_slave.py do_step) */
        const double dF = b->dfz_slope_set[k] != 0.0 ? b->dfz_slope[k] : bridge_input(b, ROLE_DFZ, k);
        b->s0[k] = s;
        b->s1[k] = bridge_predicted(s, v, bridge_input(b, ROLE_A, k), h); /* s + v h + a h^2 / 2 */
        b->f1[k] = F + dF * h;
        if (b->data.counts.horizontal) {
            const double dFx = b->dfx_slope_set[k] != 0.0 ? b->dfx_slope[k] : bridge_input(b, ROLE_DFX, k);
            b->x0[k] = bridge_input(b, ROLE_FX, k);
            b->x1[k] = b->x0[k] + dFx * h;
            if (!isfinite(b->x1[k])) {
                vbi_log(b->env, VBI_ERROR,
                        "contact %zu at t = %.17g over h = %g s: Fx + dFx h = %g N must be finite "
                        "(Fx = %g, slope %g); the state is unchanged",
                        k + 1, t, h, b->x1[k], b->x0[k], dFx);
                return VBI_ERROR;
            }
        }
        if (b->data.counts.lateral) {
            const double dFy = b->dfy_slope_set[k] != 0.0 ? b->dfy_slope[k] : bridge_input(b, ROLE_DFY, k);
            b->y0[k] = bridge_input(b, ROLE_FY, k);
            b->y1[k] = b->y0[k] + dFy * h;
            if (!isfinite(b->y1[k])) {
                vbi_log(b->env, VBI_ERROR,
                        "contact %zu at t = %.17g over h = %g s: Fy + dFy h = %g N must be finite "
                        "(Fy = %g, slope %g); the state is unchanged",
                        k + 1, t, h, b->y1[k], b->y0[k], dFy);
                return VBI_ERROR;
            }
        }
        if (!isfinite(b->s1[k]) || !isfinite(b->f1[k])) {
            vbi_log(b->env, VBI_ERROR,
                    "contact %zu at t = %.17g over h = %g s: s + v h = %g m and Fz + dFz h = %g N "
                    "must be finite (s = %g, v = %g, Fz = %g, slope %g); the state is unchanged",
                    k + 1, t, h, b->s1[k], b->f1[k], s, v, F, dF);
            return VBI_ERROR;
        }
    }
    const int hz = b->data.counts.horizontal, ly = b->data.counts.lateral;
    for (size_t k = 0; k < nc; k++)
        b->f0[k] = bridge_input(b, ROLE_FZ, k);
    const BridgeEnd e0 = {b->s0, b->f0, hz ? b->x0 : NULL, ly ? b->y0 : NULL};
    const BridgeEnd e1 = {b->s1, b->f1, hz ? b->x1 : NULL, ly ? b->y1 : NULL};
    const double *c = bridge_coefficients(b, h);
    b->eager = 0; /* b->dots are the scratch of this step from here on */
    if (!hz && !ly) {
        const int st = step_blocks(b, &e0, &e1, c);
        if (st)
            return step_failed(b, t, h, st == -1 ? "non-finite generalized forces" : "non-finite modal coordinates");
    } else {
        bridge_loads(b, &e0, &e1, b->p0, b->p1);
        if (!vbi_all_finite(nm, b->p0) || !vbi_all_finite(nm, b->p1))
            return step_failed(b, t, h, "non-finite generalized forces");
        vbi_modal_step(nm, c, b->q, b->qd, b->p0, b->p1, b->q1, b->qd1);
        if (vbi_modal_acceleration(nm, b->two_zeta_omega, b->omega2, b->q1, b->qd1, b->p1, b->qdd1) != 0.0)
            return step_failed(b, t, h, "non-finite modal coordinates");
    }
    memcpy(b->q, b->q1, nm * sizeof *b->q);
    memcpy(b->qd, b->qd1, nm * sizeof *b->qd);
    memcpy(b->qdd, b->qdd1, nm * sizeof *b->qdd);
    memcpy(b->s_eval, b->s1, nc * sizeof *b->s_eval);
    memcpy(b->f_eval, b->f1, nc * sizeof *b->f_eval);
    if (hz)
        memcpy(b->fx_eval, b->x1, nc * sizeof *b->fx_eval);
    if (b->data.counts.lateral)
        memcpy(b->fy_eval, b->y1, nc * sizeof *b->fy_eval);
    for (size_t k = 0; k < nc; k++)
        b->dfz_slope_set[k] = b->dfx_slope_set[k] = b->dfy_slope_set[k] = 0.0;
    *b->started = 1.0;
    b->eager = !hz && !ly; /* the dots at s_eval = s1 of the state just reached */
    b->dirty = 1;
    return VBI_OK;
}

void bridge_reset(void *model)
{
    Bridge *b = model;
    memset(b->state, 0, b->state_len * sizeof *b->state);
    for (size_t i = 0; i < b->nv; i++)
        b->values[i] = b->data.variables[i].start;
    for (size_t k = 0; k < b->nc; k++)
        b->s_eval[k] = bridge_input(b, ROLE_S, k);
    b->eager = 0;
    b->dirty = 1;
}

static size_t bridge_state_size(const void *model)
{
    return ((const Bridge *)model)->state_len * sizeof(double);
}

static void bridge_get_state(const void *model, void *buffer)
{
    const Bridge *b = model;
    memcpy(buffer, b->state, b->state_len * sizeof *b->state);
}

static VbiStatus bridge_set_state(void *model, const void *buffer)
{
    Bridge *b = model;
    const unsigned char *bytes = buffer;
    for (size_t i = 0; i < b->state_len; i++) {
        double x;
        memcpy(&x, bytes + i * sizeof x, sizeof x);
        if (!isfinite(x)) {
            vbi_log(b->env, VBI_ERROR, "the FMU state holds a non-finite number (entry %zu); nothing restored", i);
            return VBI_ERROR;
        }
    }
    const size_t flags = (size_t)(b->dfz_slope_set - b->state);
    for (size_t i = flags; i < b->state_len; i++) {
        double x;
        memcpy(&x, bytes + i * sizeof x, sizeof x);
        if (x != 0.0 && x != 1.0) {
            vbi_log(b->env, VBI_ERROR,
                    "the FMU state holds a flag that is neither 0 nor 1 (entry %zu); "
                    "nothing restored",
                    i);
            return VBI_ERROR;
        }
    }
    memcpy(b->state, buffer, b->state_len * sizeof *b->state);
    b->eager = 0;
    b->dirty = 1;
    return VBI_OK;
}

const VbiModelType vbi_model = {
    .name = "VbiBridge",
    .create = bridge_create,
    .destroy = bridge_destroy,
    .reset = bridge_reset,
    .variables = bridge_variables,
    .variable_name = bridge_variable_name,
    .get_real = bridge_get_real,
    .set_real = bridge_set_real,
    .set_input_derivative = bridge_set_input_derivative,
    .do_step = bridge_do_step,
    .state_size = bridge_state_size,
    .get_state = bridge_get_state,
    .set_state = bridge_set_state,
};
