/*
 * vehicle_core_shim.c - a flat C API over the vehicle numerics core, for the tests
 * (loaded with ctypes; the FMU itself goes through vehicle_model.c). Test code:
 * allocates with malloc.
 */
#include <stdlib.h>
#include <string.h>

#include "vehicle_core.h"

typedef struct {
    VvVehicle veh;
    VvMotion motion;
    void *block;
    char err[1024];
} Shim;

const char *shim_error(Shim *s)
{
    return s ? s->err : "no vehicle";
}

Shim *shim_create(const unsigned char *buf, size_t len, char *err, size_t errlen)
{
    VvLayout lay;
    if (vv_measure(buf, len, &lay, err, errlen) != VV_OK)
        return NULL;
    Shim *s = calloc(1, sizeof *s);
    s->block = malloc(lay.bytes);
    if (vv_init(&s->veh, s->block, lay.bytes, &lay, buf, len, err, errlen) != VV_OK) {
        free(s->block);
        free(s);
        return NULL;
    }
    return s;
}

void shim_free(Shim *s)
{
    if (s) {
        free(s->block);
        free(s);
    }
}

int shim_sizes(Shim *s, int *out)
{
    out[0] = s->veh.n;
    out[1] = s->veh.nc;
    out[2] = s->veh.ns;
    return 0;
}

int shim_configure(Shim *s, long long seed, double speed, double start, double acceleration)
{
    s->motion.speed = speed;
    s->motion.start = start;
    s->motion.acceleration = acceleration;
    return vv_seed(&s->veh, seed, s->err, sizeof s->err);
}

void shim_profile(Shim *s, const double *x, size_t n, double *r, double *d, double *c)
{
    for (size_t i = 0; i < n; i++) {
        vv_profile_eval(&s->veh, x[i], &r[i], &d[i]);
        c[i] = vv_profile_curvature(&s->veh, x[i]);
    }
}

int shim_initial(Shim *s, const double *uz, double *x, double *xd)
{
    return vv_initial_state(&s->veh, &s->motion, uz, x, xd, s->err, sizeof s->err);
}

int shim_step(Shim *s, double *x, double *xd, double t, double h, const double *uz, const double *duz,
              const double *dduz)
{
    return vv_step(&s->veh, &s->motion, x, xd, t, h, uz, duz, dduz, s->err, sizeof s->err);
}

long shim_substeps(Shim *s, double t, double h)
{
    return vv_substeps(&s->veh, &s->motion, t, h);
}

/* out: s, F, load, r (nc each), v (1), dof, dof_rate, dof_acc (n each), suspension (ns) */
int shim_outputs(Shim *s, const double *x, const double *xd, double t, double tau, const double *uz, const double *duz,
                 const double *dduz, double *out)
{
    int n = s->veh.n, nc = s->veh.nc;
    VvOutputs o;
    o.s = out;
    o.F = out + nc;
    o.load = out + 2 * nc;
    o.r = out + 3 * nc;
    o.dof = out + 4 * nc + 1;
    o.dof_rate = o.dof + n;
    o.dof_acc = o.dof_rate + n;
    o.suspension = o.dof_acc + n;
    o.Fx = NULL;
    int st = vv_outputs_at(&s->veh, &s->motion, x, xd, t, tau, uz, duz, dduz, &o, s->err, sizeof s->err);
    out[4 * nc] = o.v;
    return st;
}
