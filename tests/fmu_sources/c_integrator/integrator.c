/* A minimal FMI 2.0 co-simulation FMU in C that integrates its input exactly.
 *
 * x' = u, with u linear over a step: u(t_n + tau) = u + du tau, du from
 * fmi2SetRealInputDerivatives (canInterpolateInputs), so x(t_n + h) = x + u h + du h^2 / 2.
 * Outputs: x (Real), steps (Integer, steps taken), positive (Boolean, x > 0).
 * Full FMU state through fmi2Get/Set/FreeFMUstate. Used by the orchestrator's tests as
 * an FMU that is neither pythonfmu nor ours: derivatives, Integer and Boolean outputs,
 * rollback. Value references: 0 u, 1 x, 2 steps, 3 positive, 4 x0. */
#include "fmi2Functions.h"
#include <stdlib.h>
#include <string.h>

typedef struct {
    fmi2Real u, du, x, x0;
    fmi2Integer steps;
} State;

typedef struct {
    State s;
    const fmi2CallbackFunctions *cb;
} Model;

#define M ((Model *)c)

const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}
const char *fmi2GetVersion(void)
{
    return fmi2Version;
}
fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cats[])
{
    (void)c;
    (void)on;
    (void)n;
    (void)cats;
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String name, fmi2Type type, fmi2String guid, fmi2String res,
                              const fmi2CallbackFunctions *cb, fmi2Boolean vis, fmi2Boolean log)
{
    (void)name;
    (void)type;
    (void)guid;
    (void)res;
    (void)vis;
    (void)log;
    Model *m = (Model *)calloc(1, sizeof(Model));
    if (!m)
        return NULL;
    m->cb = cb;
    return m;
}
void fmi2FreeInstance(fmi2Component c)
{
    free(c);
}
fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean tolDef, fmi2Real tol, fmi2Real t0, fmi2Boolean stopDef,
                               fmi2Real stop)
{
    (void)c;
    (void)tolDef;
    (void)tol;
    (void)t0;
    (void)stopDef;
    (void)stop;
    return fmi2OK;
}
fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    (void)c;
    return fmi2OK;
}
fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    M->s.x = M->s.x0;
    return fmi2OK;
}
fmi2Status fmi2Terminate(fmi2Component c)
{
    (void)c;
    return fmi2OK;
}
fmi2Status fmi2Reset(fmi2Component c)
{
    memset(&M->s, 0, sizeof(State));
    return fmi2OK;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0)
            v[i] = M->s.u;
        else if (vr[i] == 1)
            v[i] = M->s.x;
        else if (vr[i] == 4)
            v[i] = M->s.x0;
        else
            return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 0) {
            M->s.u = v[i];
            M->s.du = 0.0;
        } else if (vr[i] == 4)
            M->s.x0 = v[i];
        else
            return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer v[])
{
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 2)
            v[i] = M->s.steps;
        else
            return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean v[])
{
    for (size_t i = 0; i < n; i++) {
        if (vr[i] == 3)
            v[i] = M->s.x > 0.0 ? fmi2True : fmi2False;
        else
            return fmi2Error;
    }
    return fmi2OK;
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])
{
    (void)c;
    (void)vr;
    (void)v;
    return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer v[])
{
    (void)c;
    (void)vr;
    (void)v;
    return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean v[])
{
    (void)c;
    (void)vr;
    (void)v;
    return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String v[])
{
    (void)c;
    (void)vr;
    (void)v;
    return n ? fmi2Error : fmi2OK;
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    if (s == NULL)
        return fmi2Error;
    if (*s == NULL && (*s = malloc(sizeof(State))) == NULL)
        return fmi2Error;
    memcpy(*s, &M->s, sizeof(State));
    return fmi2OK;
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate s)
{
    if (s == NULL)
        return fmi2Error;
    memcpy(&M->s, s, sizeof(State));
    return fmi2OK;
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *s)
{
    (void)c;
    if (s == NULL)
        return fmi2Error;
    free(*s);
    *s = NULL;
    return fmi2OK;
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate s, size_t *n)
{
    (void)c;
    (void)s;
    (void)n;
    return fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t n)
{
    (void)c;
    (void)s;
    (void)b;
    (void)n;
    return fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte b[], size_t n, fmi2FMUstate *s)
{
    (void)c;
    (void)b;
    (void)n;
    (void)s;
    return fmi2Error;
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                        const fmi2ValueReference z[], size_t nz, const fmi2Real dv[], fmi2Real dz[])
{
    (void)c;
    (void)u;
    (void)nu;
    (void)z;
    (void)nz;
    (void)dv;
    (void)dz;
    return fmi2Error;
}

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real v[])
{
    for (size_t i = 0; i < n; i++) {
        if (vr[i] != 0 || order[i] != 1)
            return fmi2Error;
        M->s.du = v[i];
    }
    return fmi2OK;
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real v[])
{
    (void)c;
    (void)vr;
    (void)order;
    (void)v;
    return n ? fmi2Error : fmi2OK;
}
fmi2Status fmi2DoStep(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean noPrior)
{
    (void)t;
    (void)noPrior;
    M->s.x += M->s.u * h + 0.5 * M->s.du * h * h;
    M->s.steps += 1;
    return fmi2OK;
}
fmi2Status fmi2CancelStep(fmi2Component c)
{
    (void)c;
    return fmi2OK;
}
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind k, fmi2Status *v)
{
    (void)c;
    (void)k;
    (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind k, fmi2Real *v)
{
    (void)c;
    (void)k;
    (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind k, fmi2Integer *v)
{
    (void)c;
    (void)k;
    (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind k, fmi2Boolean *v)
{
    (void)c;
    (void)k;
    (void)v;
    return fmi2Discard;
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind k, fmi2String *v)
{
    (void)c;
    (void)k;
    (void)v;
    return fmi2Discard;
}
