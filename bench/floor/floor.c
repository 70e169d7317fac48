/*
 * floor.c - the floor of the master-overhead benchmark: the same FMI calls as the
 * compiled loop, replayed with no coupling logic.
 *
 * A run of the compiled loop is traced by giving it "spy" FMUs: each spy forwards every
 * call to the real FMU's function and logs it (FMU, function, value references, the
 * values set, times, FMU-state slots) into a VbiTrace. vbi_floor_replay then makes the
 * logged calls again, in order, with the logged arguments, on fresh FMUs initialised the
 * same way: the same FMI traffic and FMU work, and none of the loop's stencils, settle
 * logic, checks, history, recording or Aitken arithmetic. Benchmark code: allocates
 * with malloc, is not part of the package.
 */
#include <stdlib.h>
#include <string.h>

#include "vbi_cosim.h"

#define EXPORT VBI_COSIM_EXPORT

typedef struct {
    int32_t fmu, function, n, slot, flag;
    int64_t vrs, values;
    double t, h;
} VbiCall;

typedef struct {
    VbiCall *calls;
    int64_t n_calls, max_calls;
    fmi2ValueReference *vrs;
    int64_t n_vrs, max_vrs;
    double *values;
    int64_t n_values, max_values;
    fmi2FMUstate *slots; /* while tracing: the state pointer of each slot */
    int32_t n_slots, max_slots;
    int32_t recording;
    int32_t overflow;
} VbiTrace;

typedef struct {
    fmi2Component real;
    VbiFmu fns;
    VbiTrace *trace;
    int32_t fmu;
} VbiSpy;

EXPORT VbiTrace *vbi_trace_new(int64_t max_calls, int64_t max_vrs, int64_t max_values, int32_t max_slots)
{
    VbiTrace *t = calloc(1, sizeof(VbiTrace));
    if (t == NULL)
        return NULL;
    t->calls = malloc(sizeof(VbiCall) * (size_t)max_calls);
    t->vrs = malloc(sizeof(fmi2ValueReference) * (size_t)max_vrs);
    t->values = malloc(sizeof(double) * (size_t)max_values);
    t->slots = calloc((size_t)max_slots, sizeof(fmi2FMUstate));
    if (!t->calls || !t->vrs || !t->values || !t->slots) {
        free(t->calls), free(t->vrs), free(t->values), free(t->slots), free(t);
        return NULL;
    }
    t->max_calls = max_calls, t->max_vrs = max_vrs, t->max_values = max_values, t->max_slots = max_slots;
    return t;
}

EXPORT void vbi_trace_free(VbiTrace *t)
{
    if (t == NULL)
        return;
    free(t->calls), free(t->vrs), free(t->values), free(t->slots), free(t);
}

EXPORT void vbi_trace_record(VbiTrace *t, int32_t on)
{
    if (t != NULL)
        t->recording = on;
}

EXPORT int64_t vbi_trace_calls(const VbiTrace *t)
{
    return t == NULL ? -1 : (t->overflow ? -2 : t->n_calls);
}

static VbiCall *log_call(VbiSpy *s, int32_t function, const fmi2ValueReference *vr, size_t n, const double *v)
{
    VbiTrace *t = s->trace;
    if (!t->recording)
        return NULL;
    if (t->n_calls >= t->max_calls || t->n_vrs + (int64_t)n > t->max_vrs ||
        (v != NULL && t->n_values + (int64_t)n > t->max_values)) {
        t->overflow = 1;
        return NULL;
    }
    VbiCall *c = &t->calls[t->n_calls++];
    memset(c, 0, sizeof *c);
    c->fmu = s->fmu, c->function = function, c->n = (int32_t)n, c->vrs = t->n_vrs, c->values = t->n_values;
    if (n > 0 && vr != NULL)
        memcpy(t->vrs + t->n_vrs, vr, sizeof(fmi2ValueReference) * n);
    t->n_vrs += (int64_t)n;
    if (v != NULL) {
        memcpy(t->values + t->n_values, v, sizeof(double) * n);
        t->n_values += (int64_t)n;
    }
    return c;
}

static int32_t slot_of(VbiTrace *t, fmi2FMUstate state)
{
    for (int32_t k = 0; k < t->n_slots; ++k)
        if (t->slots[k] == state)
            return k;
    return -1;
}

#define SPY ((VbiSpy *)c)

static fmi2Status spy_get_real(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    log_call(SPY, VBI_F_GET_REAL, vr, n, NULL);
    return SPY->fns.get_real(SPY->real, vr, n, v);
}
static fmi2Status spy_set_real(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    log_call(SPY, VBI_F_SET_REAL, vr, n, v);
    return SPY->fns.set_real(SPY->real, vr, n, v);
}
static fmi2Status spy_get_integer(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{
    log_call(SPY, VBI_F_GET_INTEGER, vr, n, NULL);
    return SPY->fns.get_integer(SPY->real, vr, n, v);
}
static fmi2Status spy_get_boolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
{
    log_call(SPY, VBI_F_GET_BOOLEAN, vr, n, NULL);
    return SPY->fns.get_boolean(SPY->real, vr, n, v);
}
static fmi2Status spy_set_derivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                      const fmi2Integer order[], const fmi2Real v[])
{
    log_call(SPY, VBI_F_SET_REAL_INPUT_DERIVATIVES, vr, n, v);
    return SPY->fns.set_real_input_derivatives(SPY->real, vr, n, order, v);
}
static fmi2Status spy_do_step(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean flag)
{
    VbiCall *call = log_call(SPY, VBI_F_DO_STEP, NULL, 0, NULL);
    if (call != NULL)
        call->t = t, call->h = h, call->flag = flag;
    return SPY->fns.do_step(SPY->real, t, h, flag);
}
static fmi2Status spy_get_state(fmi2Component c, fmi2FMUstate *state)
{
    VbiCall *call = log_call(SPY, VBI_F_GET_FMU_STATE, NULL, 0, NULL);
    fmi2Status st = SPY->fns.get_fmu_state(SPY->real, state);
    VbiTrace *t = SPY->trace;
    if (call != NULL) {
        int32_t k = slot_of(t, NULL); /* a free slot */
        if (k < 0 && t->n_slots < t->max_slots)
            k = t->n_slots++;
        if (k < 0)
            t->overflow = 1;
        else
            t->slots[k] = *state, call->slot = k;
    }
    return st;
}
static fmi2Status spy_set_state(fmi2Component c, fmi2FMUstate state)
{
    VbiCall *call = log_call(SPY, VBI_F_SET_FMU_STATE, NULL, 0, NULL);
    if (call != NULL)
        call->slot = slot_of(SPY->trace, state);
    return SPY->fns.set_fmu_state(SPY->real, state);
}
static fmi2Status spy_free_state(fmi2Component c, fmi2FMUstate *state)
{
    VbiCall *call = log_call(SPY, VBI_F_FREE_FMU_STATE, NULL, 0, NULL);
    if (call != NULL) {
        call->slot = slot_of(SPY->trace, *state);
        if (call->slot >= 0)
            SPY->trace->slots[call->slot] = NULL;
    }
    return SPY->fns.free_fmu_state(SPY->real, state);
}

/* spies[k] forwards to fmus[k] and logs into trace; spy_fmus[k] is what the loop calls */
EXPORT int32_t vbi_spy_init(VbiSpy *spies, VbiFmu *spy_fmus, const VbiFmu *fmus, int32_t n, VbiTrace *trace)
{
    if (spies == NULL || spy_fmus == NULL || fmus == NULL || trace == NULL)
        return -1;
    for (int32_t k = 0; k < n; ++k) {
        spies[k].real = fmus[k].component, spies[k].fns = fmus[k], spies[k].trace = trace, spies[k].fmu = k;
        spy_fmus[k].component = &spies[k];
        spy_fmus[k].get_real = spy_get_real, spy_fmus[k].set_real = spy_set_real;
        spy_fmus[k].get_integer = fmus[k].get_integer ? spy_get_integer : NULL;
        spy_fmus[k].get_boolean = fmus[k].get_boolean ? spy_get_boolean : NULL;
        spy_fmus[k].set_real_input_derivatives = fmus[k].set_real_input_derivatives ? spy_set_derivatives : NULL;
        spy_fmus[k].do_step = spy_do_step;
        spy_fmus[k].get_fmu_state = fmus[k].get_fmu_state ? spy_get_state : NULL;
        spy_fmus[k].set_fmu_state = fmus[k].set_fmu_state ? spy_set_state : NULL;
        spy_fmus[k].free_fmu_state = fmus[k].free_fmu_state ? spy_free_state : NULL;
    }
    return 0;
}

EXPORT size_t vbi_spy_size(void)
{
    return sizeof(VbiSpy);
}

/* The logged calls again, on `fmus`; returns 0, or 1 + the index of the call that failed. */
EXPORT int64_t vbi_floor_replay(const VbiTrace *t, const VbiFmu *fmus, double *buf, fmi2Integer *ibuf,
                                fmi2FMUstate *slots)
{
    for (int64_t k = 0; k < t->n_calls; ++k) {
        const VbiCall *c = &t->calls[k];
        const VbiFmu *f = &fmus[c->fmu];
        const fmi2ValueReference *vr = t->vrs + c->vrs;
        const double *v = t->values + c->values;
        fmi2Status st;
        switch (c->function) {
        case VBI_F_GET_REAL:
            st = f->get_real(f->component, vr, (size_t)c->n, buf);
            break;
        case VBI_F_SET_REAL:
            st = f->set_real(f->component, vr, (size_t)c->n, v);
            break;
        case VBI_F_GET_INTEGER:
            st = f->get_integer(f->component, vr, (size_t)c->n, ibuf);
            break;
        case VBI_F_GET_BOOLEAN:
            st = f->get_boolean(f->component, vr, (size_t)c->n, ibuf);
            break;
        case VBI_F_SET_REAL_INPUT_DERIVATIVES:
            for (int32_t i = 0; i < c->n; ++i)
                ibuf[i] = 1;
            st = f->set_real_input_derivatives(f->component, vr, (size_t)c->n, ibuf, v);
            break;
        case VBI_F_DO_STEP:
            st = f->do_step(f->component, c->t, c->h, c->flag);
            break;
        case VBI_F_GET_FMU_STATE:
            slots[c->slot] = NULL;
            st = f->get_fmu_state(f->component, &slots[c->slot]);
            break;
        case VBI_F_SET_FMU_STATE:
            st = f->set_fmu_state(f->component, slots[c->slot]);
            break;
        case VBI_F_FREE_FMU_STATE:
            st = f->free_fmu_state(f->component, &slots[c->slot]);
            break;
        default:
            return 1 + k;
        }
        if (st != fmi2OK && st != fmi2Warning)
            return 1 + k;
    }
    return 0;
}
