/*
 * bridge_model.c - the bridge FMU's model for the FMI 2.0 wrapper
 * (vbi_common/native/fmi2): ports, state and one exchange step, over the numerics
 * of bridge_core.c and the model data of bridge_data.c.
 *
 * Semantics (the same as bridge_fmu/vbi_bridge_slave.py and ../shared/INTERFACE.md):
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
 *   the modes through the longitudinal shapes Psi(s): p += Psi(s)^T Fx;
 * - monitor twist = twist rows . q; a support reaction = rows . (q, qd, qdd) plus the
 *   influence lines of the forces the accelerations follow (f_eval: the inputs before
 *   the first step, Fz + dFz h after a step) at the contacts' s_eval.
 */
#include <errno.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "bridge_core.h"
#include "bridge_data.h"
#include "vbi_model.h"

/* How many step sizes keep their transition coefficients (first in, first out). */
#define COEFFICIENT_CACHE_SIZE 16

typedef struct {
    const VbiEnv *env;
    unsigned char *file; /* the model file's bytes; the data points into them */
    BridgeData data;
    size_t nm, nc, nmon, nv, nr;
    VbiVariable *vars;
    double *two_zeta_omega, *omega2;
    unsigned int *vr_of[ROLE_COUNT]; /* value reference of each role, per contact or monitor */

    /* the state: one block of doubles, copied whole by get_state / set_state */
    double *state;
    size_t state_len;
    double *values;        /* nv: every variable's current value */
    double *q, *qd, *qdd;  /* nm */
    double *s_eval;        /* nc: where outputs are evaluated */
    double *dfz_slope;     /* nc: d(Fz)/dt set by fmi2SetRealInputDerivatives */
    double *dfx_slope;     /* nc: d(Fx)/dt set by fmi2SetRealInputDerivatives */
    double *f_eval;        /* nc: Fz the modal accelerations follow (for reactions) */
    double *fx_eval;       /* nc: Fx likewise */
    double *dfz_slope_set; /* nc: 1 when dfz_slope holds for the next step (flags from here on) */
    double *dfx_slope_set; /* nc: 1 when dfx_slope holds for the next step */
    double *started;       /* 1: 1 after the first step */

    /* scratch */
    double *p0, *p1, *q1, *qd1, *qdd1; /* nm */
    double *s0, *f0, *s1, *f1;         /* nc */
    double *x0, *x1;                   /* nc: Fx at the start and end of the step */
    double *tmp;                       /* max(nm, nr): shape values of extra tables */
    double *reac;                      /* max(nm, nr): reactions being summed */
    double *coef;                      /* COEFFICIENT_CACHE_SIZE x VBI_MODAL_NCOEF x nm */
    double cache_h[COEFFICIENT_CACHE_SIZE];
    int cache_n, cache_next, cache_last;
    double *rows; /* nc x 3 x nm: phi, dphi, ddphi of contact k at row_s[k] */
    double *row_s;
    size_t *row_seg;
    unsigned char *row_valid, *row_on;
    int dirty; /* outputs out of date */
} Bridge;

/* ---- shapes at the contacts ---------------------------------------------------- */

/* Shape rows of contact k at s (cached per contact), NULL when s is off its path.
 * full = 0: only phi is needed (the row of p0); full = 1: phi, dphi, ddphi. Both
 * compute phi with the same expression, so a cached phi equals a recomputed one. */
static const double *rows_at(Bridge *b, size_t k, double s, int full)
{
    const unsigned char need = full ? 2 : 1;
    if (b->row_valid[k] >= need && b->row_s[k] == s) return b->row_on[k] ? b->rows + 3 * b->nm * k : NULL;
    const VbiPathShapes *path = &b->data.paths[b->data.contact_path[k]];
    size_t seg;
    double x;
    b->row_valid[k] = need;
    b->row_s[k] = s;
    b->row_on[k] = (unsigned char)vbi_path_locate(path, s, b->row_seg[k], &seg, &x);
    if (!b->row_on[k]) {
        b->row_valid[k] = 2; /* off the path: nothing more to compute */
        return NULL;
    }
    b->row_seg[k] = seg;
    double *r = b->rows + 3 * b->nm * k;
    const double *c = path->coef + seg * 4 * b->nm;
    if (full) vbi_shape_rows(b->nm, c, x, r, r + b->nm, r + 2 * b->nm);
    else vbi_shape_values(b->nm, c, x, r);
    return r;
}

/* out += F * (values of the per-path table `tables` with n columns at contact k's s);
 * nothing when s is off the path. */
static void add_table(Bridge *b, size_t k, double s, const double *const *tables, size_t n, double F, double *out)
{
    const size_t path_index = b->data.contact_path[k];
    const VbiPathShapes *path = &b->data.paths[path_index];
    size_t seg;
    double x;
    if (F == 0.0 || !vbi_path_locate(path, s, b->row_seg[k], &seg, &x)) return;
    vbi_shape_values(n, tables[path_index] + seg * 4 * n, x, b->tmp);
    vbi_axpy(n, F, b->tmp, out);
}

/* p = Phi(s)^T F (+ Psi(s)^T Fx) over all contacts (off-path contacts add nothing). */
static void generalized_force(Bridge *b, const double *s, const double *F, const double *Fx, double *p, int full)
{
    memset(p, 0, b->nm * sizeof *p);
    for (size_t k = 0; k < b->nc; k++) {
        const double *r = rows_at(b, k, s[k], full);
        if (r && F[k] != 0.0) vbi_axpy(b->nm, F[k], r, p);
        if (r && Fx) add_table(b, k, s[k], b->data.fx_coef, b->nm, Fx[k], p);
    }
}

static double input(const Bridge *b, BridgeRole role, size_t k) { return b->values[b->vr_of[role][k]]; }

static const double *coefficients(Bridge *b, double h)
{
    const size_t block = VBI_MODAL_NCOEF * b->nm;
    if (b->cache_n > 0 && b->cache_h[b->cache_last] == h) return b->coef + block * (size_t)b->cache_last;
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

static VbiStatus compute_outputs(Bridge *b)
{
    const size_t nm = b->nm;
    if (*b->started == 0.0) {
        const int hz = b->data.counts.horizontal;
        for (size_t k = 0; k < b->nc; k++) {
            b->s0[k] = input(b, ROLE_S, k);
            b->f0[k] = input(b, ROLE_FZ, k);
            b->f_eval[k] = b->f0[k];
            b->x0[k] = b->fx_eval[k] = hz ? input(b, ROLE_FX, k) : 0.0;
        }
        generalized_force(b, b->s0, b->f0, hz ? b->x0 : NULL, b->p0, 0);
        vbi_modal_acceleration(nm, b->two_zeta_omega, b->omega2, b->q, b->qd, b->p0, b->qdd);
    }
    double *val = b->values;
    for (size_t k = 0; k < b->nc; k++) {
        const double *r = rows_at(b, k, b->s_eval[k], 1);
        double uz = 0.0, duz = 0.0, dduz = 0.0;
        if (r) {
            double dots[6];
            vbi_contact_dots(nm, r, r + nm, r + 2 * nm, b->q, b->qd, b->qdd, dots);
            vbi_contact_outputs(dots, input(b, ROLE_V, k), &uz, &duz, &dduz);
        }
        val[b->vr_of[ROLE_UZ][k]] = uz;
        val[b->vr_of[ROLE_DUZ][k]] = duz;
        val[b->vr_of[ROLE_DDUZ][k]] = dduz;
    }
    for (size_t m = 0; m < b->nmon; m++) {
        const double *phi = b->data.monitor_phi + nm * m;
        val[b->vr_of[ROLE_MONITOR_UZ][m]] = vbi_dot(nm, phi, b->q);
        val[b->vr_of[ROLE_MONITOR_AZ][m]] = vbi_dot(nm, phi, b->qdd);
        if (b->data.counts.has_moment)
            val[b->vr_of[ROLE_MONITOR_MY][m]] = vbi_dot(nm, b->data.monitor_moment + nm * m, b->q);
        if (b->data.monitor_twist)
            val[b->vr_of[ROLE_MONITOR_TWIST][m]] = vbi_dot(nm, b->data.monitor_twist + nm * m, b->q);
    }
    if (b->nr) {
        const double *rows = b->data.reaction_rows;
        for (size_t i = 0; i < b->nr; i++) b->reac[i] = vbi_dot(nm, rows + nm * i, b->q) +
                                                        vbi_dot(nm, rows + nm * (b->nr + i), b->qd) +
                                                        vbi_dot(nm, rows + nm * (2 * b->nr + i), b->qdd);
        for (size_t k = 0; k < b->nc; k++) {
            add_table(b, k, b->s_eval[k], b->data.rz_coef, b->nr, b->f_eval[k], b->reac);
            if (b->data.counts.horizontal) add_table(b, k, b->s_eval[k], b->data.rx_coef, b->nr, b->fx_eval[k], b->reac);
        }
        for (size_t i = 0; i < b->nr; i++) val[b->vr_of[ROLE_REACTION][i]] = b->reac[i];
    }
    for (size_t i = 0; i < b->nv; i++) {
        if (b->vars[i].causality == VBI_OUTPUT && !isfinite(val[i])) {
            vbi_log(b->env, VBI_ERROR, "%s evaluates to %g: the inputs are out of range (e.g. a speed so large "
                    "that v^2 times the curvature overflows)", b->data.names[i], val[i]);
            return VBI_ERROR;
        }
    }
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
                if (st != VBI_OK) return st;
                break;
            }
        }
    }
    for (size_t i = 0; i < n; i++) value[i] = b->values[vr[i]];
    return VBI_OK;
}

static VbiStatus bridge_set_real(void *model, const unsigned int vr[], size_t n, const double value[])
{
    Bridge *b = model;
    for (size_t i = 0; i < n; i++) {
        b->values[vr[i]] = value[i];
        const BridgeVariable *v = &b->data.variables[vr[i]];
        if (v->role == ROLE_S) b->s_eval[v->index] = value[i];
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
    } else {
        vbi_log(b->env, VBI_OK, "derivative of order %d of %s ignored (the bridge takes Fz linear over a step and "
                "moves the contact with v)", order, b->data.names[vr]);
    }
    return VBI_OK;
}

static size_t largest(const Bridge *b, BridgeRole role, double *value)
{
    size_t at = 0;
    for (size_t k = 0; k < b->nc; k++)
        if (fabs(input(b, role, k)) > fabs(input(b, role, at))) at = k;
    *value = input(b, role, at);
    return at;
}

static VbiStatus step_failed(const Bridge *b, double t, double h, const char *what)
{
    double F, v;
    size_t kF = largest(b, ROLE_FZ, &F), kv = largest(b, ROLE_V, &v);
    vbi_log(b->env, VBI_ERROR, "the step from t = %.17g over h = %g s gives %s; the inputs or the step are out "
            "of range (largest |Fz|: contact[%zu].Fz = %g N, largest |v|: contact[%zu].v = %g m/s); "
            "the state is unchanged", t, h, what, kF + 1, F, kv + 1, v);
    return VBI_ERROR;
}

static VbiStatus bridge_do_step(void *model, double t, double h)
{
    Bridge *b = model;
    const size_t nm = b->nm, nc = b->nc;
    for (size_t k = 0; k < nc; k++) {
        const double s = input(b, ROLE_S, k), v = input(b, ROLE_V, k), F = input(b, ROLE_FZ, k);
        /* integrator inputs of the interval (vbi_bridge_slave.py do_step) */
        const double dF = b->dfz_slope_set[k] != 0.0 ? b->dfz_slope[k] : input(b, ROLE_DFZ, k);
        b->s1[k] = s + v * h;
        b->f1[k] = F + dF * h;
        if (b->data.counts.horizontal) {
            const double dFx = b->dfx_slope_set[k] != 0.0 ? b->dfx_slope[k] : input(b, ROLE_DFX, k);
            b->x0[k] = input(b, ROLE_FX, k);
            b->x1[k] = b->x0[k] + dFx * h;
            if (!isfinite(b->x1[k])) {
                vbi_log(b->env, VBI_ERROR, "contact %zu at t = %.17g over h = %g s: Fx + dFx h = %g N must be finite "
                        "(Fx = %g, slope %g); the state is unchanged", k + 1, t, h, b->x1[k], b->x0[k], dFx);
                return VBI_ERROR;
            }
        }
        if (!isfinite(b->s1[k]) || !isfinite(b->f1[k])) {
            vbi_log(b->env, VBI_ERROR, "contact %zu at t = %.17g over h = %g s: s + v h = %g m and Fz + dFz h = %g N "
                    "must be finite (s = %g, v = %g, Fz = %g, slope %g); the state is unchanged", k + 1, t, h,
                    b->s1[k], b->f1[k], s, v, F, dF);
            return VBI_ERROR;
        }
    }
    for (size_t k = 0; k < nc; k++) {
        b->s0[k] = input(b, ROLE_S, k);
        b->f0[k] = input(b, ROLE_FZ, k);
    }
    const int hz = b->data.counts.horizontal;
    generalized_force(b, b->s0, b->f0, hz ? b->x0 : NULL, b->p0, 0);
    generalized_force(b, b->s1, b->f1, hz ? b->x1 : NULL, b->p1, 1);
    if (!vbi_all_finite(nm, b->p0) || !vbi_all_finite(nm, b->p1)) return step_failed(b, t, h, "non-finite generalized forces");
    const double *c = coefficients(b, h);
    vbi_modal_step(nm, c, b->q, b->qd, b->p0, b->p1, b->q1, b->qd1);
    vbi_modal_acceleration(nm, b->two_zeta_omega, b->omega2, b->q1, b->qd1, b->p1, b->qdd1);
    if (!vbi_all_finite(nm, b->q1) || !vbi_all_finite(nm, b->qd1) || !vbi_all_finite(nm, b->qdd1))
        return step_failed(b, t, h, "non-finite modal coordinates");
    memcpy(b->q, b->q1, nm * sizeof *b->q);
    memcpy(b->qd, b->qd1, nm * sizeof *b->qd);
    memcpy(b->qdd, b->qdd1, nm * sizeof *b->qdd);
    memcpy(b->s_eval, b->s1, nc * sizeof *b->s_eval);
    memcpy(b->f_eval, b->f1, nc * sizeof *b->f_eval);
    if (hz) memcpy(b->fx_eval, b->x1, nc * sizeof *b->fx_eval);
    for (size_t k = 0; k < nc; k++) b->dfz_slope_set[k] = b->dfx_slope_set[k] = 0.0;
    *b->started = 1.0;
    b->dirty = 1;
    return VBI_OK;
}

static void bridge_reset(void *model)
{
    Bridge *b = model;
    memset(b->state, 0, b->state_len * sizeof *b->state);
    for (size_t i = 0; i < b->nv; i++) b->values[i] = b->data.variables[i].start;
    for (size_t k = 0; k < b->nc; k++) b->s_eval[k] = input(b, ROLE_S, k);
    b->dirty = 1;
}

static size_t bridge_state_size(const void *model) { return ((const Bridge *)model)->state_len * sizeof(double); }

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
            vbi_log(b->env, VBI_ERROR, "the FMU state holds a flag that is neither 0 nor 1 (entry %zu); "
                    "nothing restored", i);
            return VBI_ERROR;
        }
    }
    memcpy(b->state, buffer, b->state_len * sizeof *b->state);
    b->dirty = 1;
    return VBI_OK;
}

/* ---- life cycle ---------------------------------------------------------------- */

static void bridge_destroy(void *model, const VbiEnv *env)
{
    Bridge *b = model;
    if (!b) return;
    void *blocks[] = {b->file, b->data.paths, b->data.contact_path, b->data.variables, b->data.names,
                      b->data.seen, (void *)b->data.fx_coef, b->vars, b->two_zeta_omega, b->vr_of[0], b->state,
                      b->p0, b->s0, b->tmp, b->coef, b->rows, b->row_s, b->row_seg, b->row_valid};
    for (size_t i = 0; i < sizeof blocks / sizeof blocks[0]; i++) vbi_free(env, blocks[i]);
    vbi_free(env, b);
}

static unsigned char *read_file(const VbiEnv *env, const char *dir, size_t *size)
{
    const size_t n = strlen(dir) + strlen(VBI_BRIDGE_FILE) + 2;
    char *path = vbi_calloc(env, n, 1);
    if (!path) return NULL;
    snprintf(path, n, "%s/%s", dir, VBI_BRIDGE_FILE);
    unsigned char *bytes = NULL;
    FILE *f = fopen(path, "rb");
    if (!f) {
        vbi_log(env, VBI_ERROR, "cannot open the bridge model %s: %s", path, strerror(errno));
        goto done;
    }
    long len = -1;
    if (fseek(f, 0, SEEK_END) == 0) len = ftell(f);
    if (len < 0 || fseek(f, 0, SEEK_SET) != 0) {
        vbi_log(env, VBI_ERROR, "cannot read the bridge model %s", path);
        goto done;
    }
    bytes = vbi_calloc(env, len > 0 ? (size_t)len : 1, 1);
    if (bytes && len > 0 && fread(bytes, 1, (size_t)len, f) != (size_t)len) {
        vbi_log(env, VBI_ERROR, "cannot read the %ld bytes of the bridge model %s", len, path);
        vbi_free(env, bytes);
        bytes = NULL;
    }
    *size = (size_t)len;
done:
    if (f) fclose(f);
    vbi_free(env, path);
    return bytes;
}

#define NEW(ptr, count)                                                                                  \
    do {                                                                                                 \
        (ptr) = vbi_calloc(env, (count), sizeof *(ptr));                                                 \
        if (!(ptr)) goto fail;                                                                           \
    } while (0)

static void *bridge_create(const VbiEnv *env, const char *resource_dir, const char *guid)
{
    Bridge *b = vbi_calloc(env, 1, sizeof *b);
    if (!b) return NULL;
    b->env = env;
    size_t size = 0;
    char err[512];
    b->file = read_file(env, resource_dir, &size);
    if (!b->file) goto fail;
    BridgeData *d = &b->data;
    if (bridge_data_header(b->file, size, &d->counts, err, sizeof err) != 0) {
        vbi_log(env, VBI_ERROR, "%s/%s: %s", resource_dir, VBI_BRIDGE_FILE, err);
        goto fail;
    }
    if (strcmp(d->counts.guid, guid) != 0) {
        vbi_log(env, VBI_ERROR, "the GUID %s passed to fmi2Instantiate is not the model data's %s (%s/%s): "
                "modelDescription.xml and the resources come from different builds", guid, d->counts.guid,
                resource_dir, VBI_BRIDGE_FILE);
        goto fail;
    }
    const size_t nm = d->counts.n_modes, nc = d->counts.n_contacts, nmon = d->counts.n_monitors;
    const size_t nv = d->counts.n_variables, nr = d->counts.n_reactions, np = d->counts.n_paths;
    b->nr = nr;
    b->nm = nm;
    b->nc = nc;
    b->nmon = nmon;
    b->nv = nv;
    NEW(d->paths, d->counts.n_paths);
    NEW(d->contact_path, nc);
    NEW(d->variables, nv);
    NEW(d->names, nv);
    NEW(d->seen, nv);
    NEW(d->fx_coef, 3 * np);
    d->rz_coef = d->fx_coef + np;
    d->rx_coef = d->rz_coef + np;
    if (bridge_data_read(b->file, size, d, err, sizeof err) != 0) {
        vbi_log(env, VBI_ERROR, "%s/%s: %s", resource_dir, VBI_BRIDGE_FILE, err);
        goto fail;
    }
    NEW(b->vars, nv);
    NEW(b->two_zeta_omega, 2 * nm);
    b->omega2 = b->two_zeta_omega + nm;
    for (size_t j = 0; j < nm; j++) {
        b->two_zeta_omega[j] = 2.0 * d->zeta[j] * d->omega[j];
        b->omega2[j] = d->omega[j] * d->omega[j];
    }
    /* one block of value references: per role, one per contact, monitor or reaction */
    size_t per_role[ROLE_COUNT], total = 0;
    for (int r = 0; r < ROLE_COUNT; r++) {
        const BridgeOwner o = bridge_role_owner((unsigned)r);
        per_role[r] = o == OWNER_CONTACT ? nc : o == OWNER_MONITOR ? nmon : nr;
        total += per_role[r];
    }
    NEW(b->vr_of[0], total + 1);
    for (int r = 1; r < ROLE_COUNT; r++) b->vr_of[r] = b->vr_of[r - 1] + per_role[r - 1];
    for (size_t i = 0; i < nv; i++) {
        const BridgeVariable *v = &d->variables[i];
        b->vars[i].causality = bridge_role_is_input(v->role) ? VBI_INPUT : VBI_OUTPUT;
        b->vars[i].variability = VBI_CONTINUOUS;
        b->vr_of[v->role][v->index] = (unsigned int)i;
    }

    b->state_len = nv + 3 * nm + 7 * nc + 1;
    NEW(b->state, b->state_len);
    b->values = b->state;
    b->q = b->values + nv;
    b->qd = b->q + nm;
    b->qdd = b->qd + nm;
    b->s_eval = b->qdd + nm;
    b->dfz_slope = b->s_eval + nc;
    b->dfx_slope = b->dfz_slope + nc;
    b->f_eval = b->dfx_slope + nc;
    b->fx_eval = b->f_eval + nc;
    b->dfz_slope_set = b->fx_eval + nc; /* flags from here to the end (bridge_set_state) */
    b->dfx_slope_set = b->dfz_slope_set + nc;
    b->started = b->dfx_slope_set + nc;

    NEW(b->p0, 5 * nm);
    b->p1 = b->p0 + nm;
    b->q1 = b->p1 + nm;
    b->qd1 = b->q1 + nm;
    b->qdd1 = b->qd1 + nm;
    NEW(b->s0, 6 * nc);
    b->f0 = b->s0 + nc;
    b->s1 = b->f0 + nc;
    b->f1 = b->s1 + nc;
    b->x0 = b->f1 + nc;
    b->x1 = b->x0 + nc;
    NEW(b->tmp, 2 * (nm > nr ? nm : nr));
    b->reac = b->tmp + (nm > nr ? nm : nr);
    NEW(b->coef, (size_t)COEFFICIENT_CACHE_SIZE * VBI_MODAL_NCOEF * nm);
    NEW(b->rows, 3 * nm * nc);
    NEW(b->row_s, nc);
    NEW(b->row_seg, nc);
    NEW(b->row_valid, 2 * nc);
    b->row_on = b->row_valid + nc;
    bridge_reset(b);
    return b;
fail:
    bridge_destroy(b, env);
    return NULL;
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
