/*
 * cosim_internal.h - shared by the loop's C files: the FMI calls with their status
 * checks (the one place a status becomes an error), the weighted stencil sums and the
 * scratch layout. Not part of the library's interface.
 */
#ifndef COSIM_INTERNAL_H
#define COSIM_INTERNAL_H

#include "vbi_cosim.h"

#define VBI_VALID 0x56424931 /* "VBI1": set by vbi_cosim_validate */

/* Scratch buffers, each n_conn long, then one of max_group values. */
enum { SCR_VALUES = 0, SCR_SLOPES, SCR_BEFORE, SCR_X, SCR_G, SCR_R, SCR_R_PREV, SCR_DR, SCR_TYPED, SCR_BUF };

static inline double *scratch(VbiCosim *p, int which)
{
    return p->scratch + (size_t)which * (size_t)p->n_conn;
}

/* sum over the stack rows of weight * value, row 0 first (the order of numpy's
 * (w * stack).sum(axis=0), kept so that results stay bit for bit those of the golden
 * histories). The weights of a connection are contiguous, w[4 j + row] (see
 * VbiCosim.value_weights). */
static inline double weighted(const double *w, const double *stack, int32_t nc, int32_t j)
{
    const double *wj = w + (size_t)VBI_ROWS * (size_t)j;
    const double *sj = stack + (size_t)j;
    const size_t r = (size_t)nc;
    double acc = wj[0] * sj[0];
    acc = acc + wj[1] * sj[r];
    acc = acc + wj[2] * sj[2 * r];
    return acc + wj[3] * sj[3 * r];
}

/* weights for the current history length, [n_conn][VBI_ROWS]; adaptive steps: the
 * interval's own (which = 0 value, 1 slope; VbiCosim.step_weights) */
static inline const double *weights_now(const VbiCosim *p, const double *w, int which)
{
    if (p->adaptive)
        return p->step_weights + (size_t)which * VBI_ROWS * (size_t)p->n_conn;
    int a = p->available < 1 ? 1 : p->available;
    return w + (size_t)(a - 1) * VBI_ROWS * (size_t)p->n_conn;
}

/* the interval a slope is "h times" of: the fixed step (also over a shorter last
 * interval, whose stencils are those of h), or the adaptive interval's length */
static inline double slope_step(const VbiCosim *p)
{
    return p->adaptive ? p->h_now : p->h;
}

int32_t cosim_fail(VbiCosim *p, int32_t outcome, int32_t fmu, int32_t index, double time);
int32_t cosim_fmi(VbiCosim *p, fmi2Status status, int32_t function, int32_t fmu, double time);

/* y[index[k]] = value of vrs[k], one fmi2GetReal */
int32_t cosim_get(VbiCosim *p, const VbiGroup *g, double *into, double time);
/* vrs[k] = from[index[k]] (divided by `divide` when not 1), one fmi2SetReal */
int32_t cosim_set(VbiCosim *p, const VbiGroup *g, const double *from, double divide, double time);
int32_t cosim_set_derivatives(VbiCosim *p, const VbiGroup *g, const double *slopes, double time);
int32_t cosim_do_step(VbiCosim *p, int32_t fmu, double t, double h, fmi2Boolean no_rollback);

/* the connected inputs (values, slopes) of one FMU for the coming interval; skip: no
 * fmi2SetReal for a group whose values equal what settling left (VbiCosim.skip_unchanged) */
int32_t cosim_set_inputs(VbiCosim *p, int32_t fmu, double t, int skip);

/* cosim_loop.c, shared with cosim_adaptive.c */
int32_t cosim_advance(VbiCosim *p, double t, double h, int skip);
/* row: the row this step records (NULL: none), where the groups of VbiCosim.level_records put
 * their recorded values; cosim_record_row's `merged` then says they are there */
int32_t cosim_settle(VbiCosim *p, int reuse, double *row, double time);
int32_t cosim_check_and_push(VbiCosim *p, double time);
int32_t cosim_record_row(VbiCosim *p, int merged, double time);

/* adaptive steps (cosim_adaptive.c) */
void cosim_adaptive_start(VbiCosim *p);
int32_t cosim_adaptive_run(VbiCosim *p, int64_t steps);
int32_t cosim_adaptive_validate(VbiCosim *p, char *message, size_t size);

int32_t cosim_advance_iterative(VbiCosim *p, double t, double h);

/* interface energy (cosim_energy.c) */
void cosim_energy_start(VbiCosim *p);
int32_t cosim_energy_update(VbiCosim *p, double h, double time);
void cosim_energy_row(VbiCosim *p, int64_t row);
void cosim_error_estimate(VbiCosim *p, int short_step, double time);
int32_t cosim_error_check(VbiCosim *p, double time);

#endif
