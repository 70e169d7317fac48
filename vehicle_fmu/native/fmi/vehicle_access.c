/*
 * vehicle_access.c - values by value reference for the native vehicle model: the
 * variable table (vehicle_ports.bin) maps each (type, value reference) to a port;
 * value references are global, so a type's table has holes where the other types sit.
 */
#include "vehicle_model.h"

/* The port behind (type, vr), or -1 after a message (a hole: another type sits there). */
static long port(Vehicle *v, VbiType type, unsigned int vr)
{
    long i = v->pt.port_of_vr[type][vr];
    if (i < 0)
        vbi_log(v->env, VBI_ERROR, "value reference %u is not a %s variable of this FMU", vr,
                type == VBI_REAL      ? "Real"
                : type == VBI_INTEGER ? "Integer"
                                      : "Boolean");
    return i;
}

static VbiStatus fetch(Vehicle *v, VbiType type, const unsigned int vr[], size_t n)
{
    for (size_t i = 0; i < n; i++) {
        long p = port(v, type, vr[i]);
        if (p < 0)
            return VBI_ERROR;
        if (v->dirty && v->pt.ports[p].causality == VBI_OUTPUT) {
            VbiStatus st = vehicle_compute_outputs(v);
            if (st != VBI_OK)
                return st;
        }
    }
    return VBI_OK;
}

VbiStatus vehicle_get_real(void *model, const unsigned int vr[], size_t n, double value[])
{
    Vehicle *v = model;
    VbiStatus st = fetch(v, VBI_REAL, vr, n);
    if (st != VBI_OK)
        return st;
    for (size_t i = 0; i < n; i++)
        value[i] = v->values[v->pt.port_of_vr[VBI_REAL][vr[i]]];
    return VBI_OK;
}

VbiStatus vehicle_get_integer(void *model, const unsigned int vr[], size_t n, int value[])
{
    Vehicle *v = model;
    VbiStatus st = fetch(v, VBI_INTEGER, vr, n);
    if (st != VBI_OK)
        return st;
    for (size_t i = 0; i < n; i++)
        value[i] = (int)v->values[v->pt.port_of_vr[VBI_INTEGER][vr[i]]];
    return VBI_OK;
}

VbiStatus vehicle_get_boolean(void *model, const unsigned int vr[], size_t n, int value[])
{
    Vehicle *v = model;
    VbiStatus st = fetch(v, VBI_BOOLEAN, vr, n);
    if (st != VBI_OK)
        return st;
    for (size_t i = 0; i < n; i++)
        value[i] = v->values[v->pt.port_of_vr[VBI_BOOLEAN][vr[i]]] != 0.0;
    return VBI_OK;
}

VbiStatus vehicle_set_real(void *model, const unsigned int vr[], size_t n, const double value[])
{
    Vehicle *v = model;
    for (size_t i = 0; i < n; i++)
        if (port(v, VBI_REAL, vr[i]) < 0)
            return VBI_ERROR;
    for (size_t i = 0; i < n; i++)
        v->values[v->pt.port_of_vr[VBI_REAL][vr[i]]] = value[i];
    TAU(v) = 0.0;
    if (v->implicit)
        *v->after = 0.0; /* the outputs follow the new inputs */
    v->dirty = 1;
    return VBI_OK;
}

VbiStatus vehicle_set_integer(void *model, const unsigned int vr[], size_t n, const int value[])
{
    Vehicle *v = model;
    for (size_t i = 0; i < n; i++) {
        long p = port(v, VBI_INTEGER, vr[i]);
        if (p < 0)
            return VBI_ERROR;
        if (v->pt.ports[p].role == ROLE_SEED && value[i] < 0) {
            vbi_log(v->env, VBI_ERROR, "irregularity.seed = %d: expected an integer >= 0; nothing was set", value[i]);
            return VBI_ERROR;
        }
    }
    for (size_t i = 0; i < n; i++)
        v->values[v->pt.port_of_vr[VBI_INTEGER][vr[i]]] = (double)value[i];
    v->dirty = 1;
    return VBI_OK;
}

const VbiVariable *vehicle_variables(const void *model, VbiType type, size_t *count)
{
    const Vehicle *v = model;
    if (type > VBI_BOOLEAN) {
        *count = 0;
        return NULL;
    }
    *count = v->pt.count[type];
    return v->pt.count[type] ? v->pt.vars[type] : NULL;
}

const char *vehicle_variable_name(const void *model, VbiType type, unsigned int vr)
{
    const Vehicle *v = model;
    if (type > VBI_BOOLEAN || vr >= v->pt.count[type] || v->pt.port_of_vr[type][vr] < 0)
        return "(no variable of this type at this value reference)";
    return v->pt.ports[v->pt.port_of_vr[type][vr]].name;
}
