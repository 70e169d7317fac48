/*
 * fmi3Functions.c - vbi-cosim's model-independent FMI 3.0 co-simulation wrapper, beside the
 * FMI 2.0 one (../fmi2/fmi2Functions.c) over the same model API (vbi_model.h), the same
 * instance, state bits, argument checks and FMU-state snapshots (vbi_instance.c,
 * vbi_fmustate.c).
 *
 * Written from the FMI 3.0 standard (co-simulation). FMI 3.0 Step Mode is the state bit
 * stepComplete; a discarded step leaves the instance in stepFailed (only getters,
 * fmi3SetFMUState, fmi3Reset, fmi3Terminate and fmi3FreeInstance then). The model's Real
 * variables are Float64, Integer Int32, Boolean and String as they are; every other type,
 * event mode, clocks, model exchange and scheduled execution are refused by name. FMI 3.0
 * has no input derivatives: a model that interpolates inputs takes their slopes as inputs
 * of their own (the bridge's contact[k].dFz). fmi3GetOutputDerivatives is answered by the
 * model's get_output_derivative where it has one.
 */
#include <float.h>
#include <math.h>
#include <stdbool.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "vbi_instance3.h"

#define S_ALL                                                                                                 \
    (VBI_S_INSTANTIATED | VBI_S_INITIALIZATION | VBI_S_STEP_COMPLETE | VBI_S_STEP_FAILED | VBI_S_TERMINATED | \
     VBI_S_ERROR)
#define S_GET (VBI_S_INITIALIZATION | VBI_S_STEP_COMPLETE | VBI_S_STEP_FAILED | VBI_S_TERMINATED | VBI_S_ERROR)
#define S_SET (VBI_S_INSTANTIATED | VBI_S_INITIALIZATION | VBI_S_STEP_COMPLETE)

typedef enum {
    G_SetDebugLogging,
    G_FreeInstance,
    G_EnterInitializationMode,
    G_ExitInitializationMode,
    G_Terminate,
    G_Reset,
    G_Get,
    G_Set,
    G_State,
    G_OutputDerivatives,
    G_DoStep,
    G_Unsupported,
    G_COUNT
} Fmi3Group;

static const unsigned int ALLOWED[G_COUNT] = {
    [G_SetDebugLogging] = S_ALL,
    [G_FreeInstance] = S_ALL,
    [G_EnterInitializationMode] = VBI_S_INSTANTIATED,
    [G_ExitInitializationMode] = VBI_S_INITIALIZATION,
    [G_Terminate] = VBI_S_STEP_COMPLETE | VBI_S_STEP_FAILED,
    [G_Reset] = S_ALL,
    [G_Get] = S_GET,
    [G_Set] = S_SET,
    [G_State] = S_ALL,
    [G_OutputDerivatives] = VBI_S_STEP_COMPLETE | VBI_S_STEP_FAILED | VBI_S_TERMINATED | VBI_S_ERROR,
    [G_DoStep] = VBI_S_STEP_COMPLETE,
    [G_Unsupported] = S_ALL,
};

/* The instance behind `instance` if it is ours and `function` (of group g) may be called in
 * its state; else NULL after a message. */
static VbiInstance *begin(fmi3Instance instance, Fmi3Group g, const char *function)
{
    VbiInstance *inst = (VbiInstance *)instance;
    if (!inst || inst->magic != VBI_INSTANCE_MAGIC)
        return NULL;
    inst->env.function = function;
    if (!(inst->state & ALLOWED[g])) {
        char allowed[256];
        vbi_state_list(ALLOWED[g], allowed, sizeof allowed);
        vbi_log(&inst->env, VBI_ERROR, "not allowed in state %s (allowed in: %s)", vbi_state_name(inst->state),
                allowed);
        return NULL;
    }
    return inst;
}

static fmi3Status from_model(VbiInstance *inst, VbiStatus st)
{
    if (st >= VBI_ERROR) {
        inst->state = VBI_S_ERROR;
        return fmi3Error;
    }
    return (fmi3Status)st;
}

static fmi3Status refuse(VbiInstance *inst, const char *what)
{
    vbi_log(&inst->env, VBI_ERROR, "%s", what);
    return fmi3Error;
}

/* ---- life cycle ---------------------------------------------------------------- */

static void emit(const VbiEnv *env, VbiStatus status, const char *category, const char *message)
{
    const VbiInstance3 *inst = env->emit_context;
    if (inst && inst->log)
        inst->log(inst->host, (fmi3Status)status, category, message);
}

static void release(VbiInstance *inst)
{
    if (inst->model)
        vbi_model.destroy(inst->model, &inst->env);
    free(inst->env.instance_name);
    free(inst->env.message);
    free(inst->env.escaped);
    inst->magic = 0;
    free(inst);
}

static void restart(VbiInstance *inst)
{
    vbi_model.reset(inst->model);
    inst->state = VBI_S_INSTANTIATED;
    inst->start_time = inst->last_successful_time = inst->stop_time = 0.0;
    inst->stop_time_defined = 0;
    inst->last_step_status = fmi2OK;
}

/* The resource folder without its trailing separator (FMI 3.0 passes a path, not a URI). */
static char *resource_dir(const VbiEnv *env, const char *path)
{
    size_t n = strlen(path);
    while (n > 1 && (path[n - 1] == '/' || path[n - 1] == '\\'))
        n--;
    if (n == 0) {
        vbi_log(env, VBI_ERROR, "resourcePath is empty; pass the path of the FMU's resources folder");
        return NULL;
    }
    char *dir = vbi_calloc(env, n + 1, 1);
    if (dir)
        memcpy(dir, path, n);
    return dir;
}

static VbiInstance3 *allocate(const char *name, fmi3InstanceEnvironment host, fmi3LogMessageCallback log)
{
    VbiInstance3 *inst3 = calloc(1, sizeof *inst3);
    if (!inst3)
        return NULL;
    VbiInstance *inst = &inst3->base;
    inst3->host = host;
    inst3->log = log;
    inst->env.callbacks.allocateMemory = calloc;
    inst->env.callbacks.freeMemory = free;
    inst->env.emit = emit;
    inst->env.emit_context = inst3;
    inst->env.function = "fmi3InstantiateCoSimulation";
    inst->env.categories = VBI_LOG_EVERYTHING;
    inst->env.message = calloc(VBI_MESSAGE_SIZE, 1);
    inst->env.escaped = calloc(2 * VBI_MESSAGE_SIZE, 1);
    inst->env.instance_name = calloc(strlen(name) + 1, 1);
    inst->magic = VBI_INSTANCE_MAGIC;
    if (!inst->env.message || !inst->env.escaped || !inst->env.instance_name) {
        release(inst);
        return NULL;
    }
    memcpy(inst->env.instance_name, name, strlen(name) + 1);
    return inst3;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken,
                                         fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                         fmi3Boolean eventModeUsed, fmi3Boolean earlyReturnAllowed,
                                         const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables,
                                         fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
                                         fmi3IntermediateUpdateCallback intermediateUpdate)
{
    (void)visible;
    (void)earlyReturnAllowed; /* a step always completes: there is no early return */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    VbiInstance3 *inst3 = allocate(instanceName ? instanceName : "", instanceEnvironment, logMessage);
    if (!inst3)
        return NULL;
    VbiInstance *inst = &inst3->base;
    inst->env.logging_on = loggingOn ? 1 : 0;
    const char *why = !instanceName || !instanceName[0] ? "instanceName must be a non-empty string"
                      : !instantiationToken ? "instantiationToken is NULL; pass the one of modelDescription.xml"
                      : !resourcePath       ? "resourcePath is NULL; pass the path of the FMU's resources folder"
                      : eventModeUsed       ? "eventModeUsed = true: this FMU has no event mode (hasEventMode = false)"
                      : nRequiredIntermediateVariables > 0 ? "this FMU provides no intermediate updates"
                                                           : NULL;
    if (why) {
        vbi_log(&inst->env, VBI_ERROR, "%s", why);
        release(inst);
        return NULL;
    }
    char *dir = resource_dir(&inst->env, resourcePath);
    inst->model = dir ? vbi_model.create(&inst->env, dir, instantiationToken) : NULL;
    vbi_free(&inst->env, dir);
    if (!inst->model) {
        release(inst);
        return NULL;
    }
    for (int t = 0; t < VBI_N_TYPES; t++) {
        size_t n = 0;
        inst->variables[t] = vbi_model.variables(inst->model, (VbiType)t, &n);
        inst->count[t] = inst->variables[t] ? n : 0;
    }
    inst->model_state_size = vbi_model.state_size(inst->model);
    inst->guid_hash = vbi_hash(instantiationToken);
    restart(inst);
    vbi_log(&inst->env, VBI_OK, "instantiated %s from %s", vbi_model.name, resourcePath);
    return inst;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken,
                                          fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                          fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage)
{
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateModelExchange: this FMU supports co-simulation only");
    (void)instanceName;
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken,
                                               fmi3String resourcePath, fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment,
                                               fmi3LogMessageCallback logMessage, fmi3ClockUpdateCallback clockUpdate,
                                               fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption)
{
    (void)instanceName;
    (void)instantiationToken;
    (void)resourcePath;
    (void)visible;
    (void)loggingOn;
    (void)clockUpdate;
    (void)lockPreemption;
    (void)unlockPreemption;
    if (logMessage)
        logMessage(instanceEnvironment, fmi3Error, "logStatusError",
                   "fmi3InstantiateScheduledExecution: this FMU supports co-simulation only");
    return NULL;
}

const char *fmi3GetVersion(void)
{
    return fmi3Version;
}

fmi3Status fmi3SetDebugLogging(fmi3Instance instance, fmi3Boolean loggingOn, size_t nCategories,
                               const fmi3String categories[])
{
    static const char *const NAMES[] = {"logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal",
                                        "logAll"};
    VbiInstance *inst = begin(instance, G_SetDebugLogging, "fmi3SetDebugLogging");
    if (!inst)
        return fmi3Error;
    if (nCategories > 0 && !categories)
        return refuse(inst, "categories is NULL but nCategories > 0");
    unsigned int mask = nCategories == 0 ? VBI_LOG_EVERYTHING : 0;
    for (size_t i = 0; i < nCategories; i++) {
        size_t k = 0;
        while (k < 5 && (!categories[i] || strcmp(categories[i], NAMES[k]) != 0))
            k++;
        if (k == 5) {
            vbi_log(&inst->env, VBI_ERROR, "unknown log category '%s'", categories[i] ? categories[i] : "(NULL)");
            return fmi3Error;
        }
        mask |= k == 4 ? VBI_LOG_EVERYTHING : (1u << k);
    }
    inst->env.logging_on = loggingOn ? 1 : 0;
    inst->env.categories = mask;
    return fmi3OK;
}

void fmi3FreeInstance(fmi3Instance instance)
{
    VbiInstance *inst = begin(instance, G_FreeInstance, "fmi3FreeInstance");
    if (inst)
        release(inst);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance instance, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime)
{
    (void)toleranceDefined;
    (void)tolerance; /* the models' steps have no tolerance to control */
    VbiInstance *inst = begin(instance, G_EnterInitializationMode, "fmi3EnterInitializationMode");
    if (!inst)
        return fmi3Error;
    if (!isfinite(startTime) || (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime))) {
        vbi_log(&inst->env, VBI_ERROR, "startTime = %g, stopTime = %g: finite numbers, stopTime >= startTime",
                startTime, stopTime);
        return fmi3Error;
    }
    inst->start_time = inst->last_successful_time = startTime;
    inst->stop_time_defined = stopTimeDefined ? 1 : 0;
    inst->stop_time = stopTimeDefined ? stopTime : 0.0;
    fmi3Status st = fmi3OK;
    if (vbi_model.enter_initialization)
        st = from_model(inst, vbi_model.enter_initialization(inst->model, startTime));
    if (st <= fmi3Warning)
        inst->state = VBI_S_INITIALIZATION;
    return st;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance instance)
{
    VbiInstance *inst = begin(instance, G_ExitInitializationMode, "fmi3ExitInitializationMode");
    if (!inst)
        return fmi3Error;
    fmi3Status st = fmi3OK;
    if (vbi_model.exit_initialization)
        st = from_model(inst, vbi_model.exit_initialization(inst->model));
    if (st <= fmi3Warning)
        inst->state = VBI_S_STEP_COMPLETE; /* Step Mode */
    return st;
}

fmi3Status fmi3Terminate(fmi3Instance instance)
{
    VbiInstance *inst = begin(instance, G_Terminate, "fmi3Terminate");
    if (!inst)
        return fmi3Error;
    inst->state = VBI_S_TERMINATED;
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance instance)
{
    VbiInstance *inst = begin(instance, G_Reset, "fmi3Reset");
    if (!inst)
        return fmi3Error;
    restart(inst);
    return fmi3OK;
}

/* ---- values: Float64 = Real, Int32 = Integer, Boolean, String -------------------- */

static int scalars(VbiInstance *inst, size_t nvr, size_t nValues)
{
    if (nvr == nValues)
        return 1;
    vbi_log(&inst->env, VBI_ERROR, "nValues = %zu but nValueReferences = %zu (every variable is a scalar)", nValues,
            nvr);
    return 0;
}

/* The independent variable FMI 3.0 requires in every modelDescription.xml (vbi_common/packaging/fmi3.py
 * declares it as "time"): answered by the wrapper, the model does not know it. */
#define VBI_TIME_VR 2147483647u

static int asks_time(const fmi3ValueReference vr[], size_t nvr)
{
    for (size_t i = 0; vr && i < nvr; i++)
        if (vr[i] == VBI_TIME_VR)
            return 1;
    return 0;
}

fmi3Status fmi3GetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[],
                          size_t nValues)
{
    VbiInstance *inst = begin(instance, G_Get, "fmi3GetFloat64");
    if (!inst || !scalars(inst, nvr, nValues))
        return fmi3Error;
    if (asks_time(vr, nvr)) { /* element by element, the time from the wrapper */
        fmi3Status worst = fmi3OK;
        for (size_t i = 0; i < nvr && worst <= fmi3Warning; i++) {
            fmi3Status st = fmi3OK;
            if (vr[i] == VBI_TIME_VR)
                values[i] = inst->last_successful_time;
            else
                st = fmi3GetFloat64(instance, &vr[i], 1, &values[i], 1);
            worst = st > worst ? st : worst;
        }
        return worst;
    }
    if (!vbi_check_access(inst, VBI_REAL, vr, nvr, values, 0))
        return fmi3Error;
    if (nvr == 0)
        return fmi3OK;
    fmi3Status st = from_model(inst, vbi_model.get_real(inst->model, vr, nvr, values));
    for (size_t i = 0; st <= fmi3Warning && i < nvr; i++)
        if (!isfinite(values[i])) {
            vbi_log(&inst->env, VBI_ERROR, "%s evaluates to %g", vbi_model.variable_name(inst->model, VBI_REAL, vr[i]),
                    values[i]);
            inst->state = VBI_S_ERROR;
            return fmi3Error;
        }
    return st;
}

fmi3Status fmi3SetFloat64(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[],
                          size_t nValues)
{
    VbiInstance *inst = begin(instance, G_Set, "fmi3SetFloat64");
    if (!inst || !scalars(inst, nvr, nValues) || !vbi_check_access(inst, VBI_REAL, vr, nvr, values, 1))
        return fmi3Error;
    for (size_t i = 0; i < nvr; i++)
        if (!isfinite(values[i])) {
            vbi_log(&inst->env, VBI_ERROR, "%s = %g is not a finite number; nothing was set",
                    vbi_model.variable_name(inst->model, VBI_REAL, vr[i]), values[i]);
            return fmi3Error;
        }
    return nvr ? from_model(inst, vbi_model.set_real(inst->model, vr, nvr, values)) : fmi3OK;
}

/* Int32 and Boolean element by element through the model's int API (no allocation). */
fmi3Status fmi3GetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Int32 values[],
                        size_t nValues)
{
    VbiInstance *inst = begin(instance, G_Get, "fmi3GetInt32");
    if (!inst || !scalars(inst, nvr, nValues) || !vbi_check_access(inst, VBI_INTEGER, vr, nvr, values, 0))
        return fmi3Error;
    if (nvr && !vbi_model.get_integer)
        return refuse(inst, "the model has no get_integer callback");
    fmi3Status worst = fmi3OK;
    for (size_t i = 0; i < nvr && worst <= fmi3Warning; i++) {
        int v = 0;
        fmi3Status st = from_model(inst, vbi_model.get_integer(inst->model, &vr[i], 1, &v));
        values[i] = (fmi3Int32)v;
        worst = st > worst ? st : worst;
    }
    return worst;
}

fmi3Status fmi3SetInt32(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 values[],
                        size_t nValues)
{
    VbiInstance *inst = begin(instance, G_Set, "fmi3SetInt32");
    if (!inst || !scalars(inst, nvr, nValues) || !vbi_check_access(inst, VBI_INTEGER, vr, nvr, values, 1))
        return fmi3Error;
    if (nvr && !vbi_model.set_integer)
        return refuse(inst, "the model has no set_integer callback");
    fmi3Status worst = fmi3OK;
    for (size_t i = 0; i < nvr && worst <= fmi3Warning; i++) {
        const int v = (int)values[i];
        fmi3Status st = from_model(inst, vbi_model.set_integer(inst->model, &vr[i], 1, &v));
        worst = st > worst ? st : worst;
    }
    return worst;
}

fmi3Status fmi3GetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Boolean values[],
                          size_t nValues)
{
    VbiInstance *inst = begin(instance, G_Get, "fmi3GetBoolean");
    if (!inst || !scalars(inst, nvr, nValues) || !vbi_check_access(inst, VBI_BOOLEAN, vr, nvr, values, 0))
        return fmi3Error;
    if (nvr && !vbi_model.get_boolean)
        return refuse(inst, "the model has no get_boolean callback");
    fmi3Status worst = fmi3OK;
    for (size_t i = 0; i < nvr && worst <= fmi3Warning; i++) {
        int v = 0;
        fmi3Status st = from_model(inst, vbi_model.get_boolean(inst->model, &vr[i], 1, &v));
        values[i] = v != 0;
        worst = st > worst ? st : worst;
    }
    return worst;
}

fmi3Status fmi3SetBoolean(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Boolean values[],
                          size_t nValues)
{
    VbiInstance *inst = begin(instance, G_Set, "fmi3SetBoolean");
    if (!inst || !scalars(inst, nvr, nValues) || !vbi_check_access(inst, VBI_BOOLEAN, vr, nvr, values, 1))
        return fmi3Error;
    if (nvr && !vbi_model.set_boolean)
        return refuse(inst, "the model has no set_boolean callback");
    fmi3Status worst = fmi3OK;
    for (size_t i = 0; i < nvr && worst <= fmi3Warning; i++) {
        const int v = values[i] ? 1 : 0;
        fmi3Status st = from_model(inst, vbi_model.set_boolean(inst->model, &vr[i], 1, &v));
        worst = st > worst ? st : worst;
    }
    return worst;
}

fmi3Status fmi3GetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3String values[],
                         size_t nValues)
{
    VbiInstance *inst = begin(instance, G_Get, "fmi3GetString");
    if (!inst || !scalars(inst, nvr, nValues) || !vbi_check_access(inst, VBI_STRING, vr, nvr, values, 0))
        return fmi3Error;
    if (nvr && !vbi_model.get_string)
        return refuse(inst, "the model has no get_string callback");
    return nvr ? from_model(inst, vbi_model.get_string(inst->model, vr, nvr, values)) : fmi3OK;
}

fmi3Status fmi3SetString(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3String values[],
                         size_t nValues)
{
    VbiInstance *inst = begin(instance, G_Set, "fmi3SetString");
    if (!inst || !scalars(inst, nvr, nValues) || !vbi_check_access(inst, VBI_STRING, vr, nvr, values, 1))
        return fmi3Error;
    for (size_t i = 0; i < nvr; i++)
        if (!values[i])
            return refuse(inst, "a string value is NULL");
    if (nvr && !vbi_model.set_string)
        return refuse(inst, "the model has no set_string callback");
    return nvr ? from_model(inst, vbi_model.set_string(inst->model, vr, nvr, values)) : fmi3OK;
}

/* ---- FMU state ------------------------------------------------------------------ */

static fmi3Status state_status(VbiStatus st)
{
    return st > VBI_WARNING ? fmi3Error : (fmi3Status)st;
}

fmi3Status fmi3GetFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    VbiInstance *inst = begin(instance, G_State, "fmi3GetFMUState");
    return inst ? state_status(vbi_snapshot_get(inst, FMUState)) : fmi3Error;
}

fmi3Status fmi3SetFMUState(fmi3Instance instance, fmi3FMUState FMUState)
{
    VbiInstance *inst = begin(instance, G_State, "fmi3SetFMUState");
    return inst ? state_status(vbi_snapshot_set(inst, FMUState)) : fmi3Error;
}

fmi3Status fmi3FreeFMUState(fmi3Instance instance, fmi3FMUState *FMUState)
{
    VbiInstance *inst = begin(instance, G_State, "fmi3FreeFMUState");
    return inst ? state_status(vbi_snapshot_free(inst, FMUState)) : fmi3Error;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance instance, fmi3FMUState FMUState, size_t *size)
{
    VbiInstance *inst = begin(instance, G_State, "fmi3SerializedFMUStateSize");
    return inst ? state_status(vbi_snapshot_size(inst, FMUState, size)) : fmi3Error;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance instance, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size)
{
    VbiInstance *inst = begin(instance, G_State, "fmi3SerializeFMUState");
    return inst ? state_status(vbi_snapshot_serialize(inst, FMUState, serializedState, size)) : fmi3Error;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance instance, const fmi3Byte serializedState[], size_t size,
                                   fmi3FMUState *FMUState)
{
    VbiInstance *inst = begin(instance, G_State, "fmi3DeserializeFMUState");
    return inst ? state_status(vbi_snapshot_deserialize(inst, serializedState, size, FMUState)) : fmi3Error;
}

/* ---- stepping ------------------------------------------------------------------- */

fmi3Status fmi3GetOutputDerivatives(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr,
                                    const fmi3Int32 orders[], fmi3Float64 values[], size_t nValues)
{
    VbiInstance *inst = begin(instance, G_OutputDerivatives, "fmi3GetOutputDerivatives");
    if (!inst || !scalars(inst, nvr, nValues))
        return fmi3Error;
    if (!vbi_model.get_output_derivative)
        return refuse(inst, "this FMU provides no output derivatives (maxOutputDerivativeOrder = 0)");
    if (nvr && !orders)
        return refuse(inst, "orders is NULL");
    if (!vbi_check_access(inst, VBI_REAL, vr, nvr, values, 0))
        return fmi3Error;
    fmi3Status worst = fmi3OK;
    for (size_t i = 0; i < nvr && worst <= fmi3Warning; i++) {
        const char *name = vbi_model.variable_name(inst->model, VBI_REAL, vr[i]);
        if (inst->variables[VBI_REAL][vr[i]].causality != VBI_OUTPUT || orders[i] < 1) {
            vbi_log(&inst->env, VBI_ERROR, "%s, order %d: derivatives of order >= 1 of outputs only", name,
                    (int)orders[i]);
            return fmi3Error;
        }
        fmi3Status st = from_model(inst, vbi_model.get_output_derivative(inst->model, vr[i], orders[i], &values[i]));
        worst = st > worst ? st : worst;
    }
    return worst;
}

/* The step's arguments (the FMI 2.0 wrapper's rules, fmi2Functions.c: the step starts at
 * the instance's time to round-off, h > 0, t + h > t, not beyond stopTime); 0 after a message. */
static int step_ok(VbiInstance *inst, double t, double h)
{
    const double tol = 64.0 * DBL_EPSILON * fmax(fabs(t), fabs(inst->last_successful_time));
    if (!isfinite(t) || fabs(t - inst->last_successful_time) > tol) {
        vbi_log(&inst->env, VBI_ERROR,
                "currentCommunicationPoint = %.17g, but the FMU is at t = %.17g (the start time, the end of the "
                "last step or the time of the FMU state set): a step must start there",
                t, inst->last_successful_time);
        return 0;
    }
    if (!(isfinite(h) && h > 0.0 && isfinite(t + h) && t + h > t)) {
        vbi_log(&inst->env, VBI_ERROR,
                "communicationStepSize = %g at t = %.17g: a finite number > 0 that advances "
                "the time",
                h, t);
        return 0;
    }
    if (inst->stop_time_defined && t + h > inst->stop_time + 1e-9 * fmax(1.0, fabs(inst->stop_time))) {
        vbi_log(&inst->env, VBI_ERROR, "the step from t = %.17g by %.17g s goes beyond stopTime = %.17g", t, h,
                inst->stop_time);
        return 0;
    }
    return 1;
}

fmi3Status fmi3DoStep(fmi3Instance instance, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    VbiInstance *inst = begin(instance, G_DoStep, "fmi3DoStep");
    if (!inst)
        return fmi3Error;
    if (!eventHandlingNeeded || !terminateSimulation || !earlyReturn || !lastSuccessfulTime)
        return refuse(inst, "eventHandlingNeeded, terminateSimulation, earlyReturn and lastSuccessfulTime must not "
                            "be NULL");
    const double t = currentCommunicationPoint, h = communicationStepSize;
    if (!step_ok(inst, t, h))
        return fmi3Error;
    if (vbi_debug_on(&inst->env))
        vbi_log(&inst->env, VBI_OK, "t = %.17g, h = %.17g", t, h);
    fmi3Status st = from_model(inst, vbi_model.do_step(inst->model, t, h));
    inst->last_step_status = (fmi2Status)st;
    if (st <= fmi3Warning)
        inst->last_successful_time = t + h;
    else if (st == fmi3Discard)
        inst->state = VBI_S_STEP_FAILED;
    *eventHandlingNeeded = false;
    *terminateSimulation = false;
    *earlyReturn = false;
    *lastSuccessfulTime = inst->last_successful_time;
    return st;
}

/* ---- what this FMU does not have: refused by name -------------------------------- */

static fmi3Status unsupported(fmi3Instance instance, const char *function, const char *why)
{
    VbiInstance *inst = begin(instance, G_Unsupported, function);
    return inst ? refuse(inst, why) : fmi3Error;
}

/* Getters and setters of a type the models have no variables of: nothing to do for none. */
#define NO_TYPE(Type, CType)                                                                                         \
    fmi3Status fmi3Get##Type(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, CType values[],       \
                             size_t nValues)                                                                         \
    {                                                                                                                \
        (void)vr;                                                                                                    \
        (void)values;                                                                                                \
        (void)nValues;                                                                                               \
        return nvr == 0 && instance ? fmi3OK                                                                         \
                                    : unsupported(instance, "fmi3Get" #Type, "this FMU has no " #Type " variables"); \
    }                                                                                                                \
    fmi3Status fmi3Set##Type(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const CType values[], \
                             size_t nValues)                                                                         \
    {                                                                                                                \
        (void)vr;                                                                                                    \
        (void)values;                                                                                                \
        (void)nValues;                                                                                               \
        return nvr == 0 && instance ? fmi3OK                                                                         \
                                    : unsupported(instance, "fmi3Set" #Type, "this FMU has no " #Type " variables"); \
    }

NO_TYPE(Float32, fmi3Float32)
NO_TYPE(Int8, fmi3Int8)
NO_TYPE(UInt8, fmi3UInt8)
NO_TYPE(Int16, fmi3Int16)
NO_TYPE(UInt16, fmi3UInt16)
NO_TYPE(UInt32, fmi3UInt32)
NO_TYPE(Int64, fmi3Int64)
NO_TYPE(UInt64, fmi3UInt64)

fmi3Status fmi3GetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues)
{
    (void)vr;
    (void)nvr;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return unsupported(instance, "fmi3GetBinary", "this FMU has no Binary variables");
}

fmi3Status fmi3SetBinary(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues)
{
    (void)vr;
    (void)nvr;
    (void)valueSizes;
    (void)values;
    (void)nValues;
    return unsupported(instance, "fmi3SetBinary", "this FMU has no Binary variables");
}

fmi3Status fmi3GetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[])
{
    (void)vr;
    (void)nvr;
    (void)values;
    return unsupported(instance, "fmi3GetClock", "this FMU has no clocks");
}

fmi3Status fmi3SetClock(fmi3Instance instance, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[])
{
    (void)vr;
    (void)nvr;
    (void)values;
    return unsupported(instance, "fmi3SetClock", "this FMU has no clocks");
}

fmi3Status fmi3EnterEventMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterEventMode", "this FMU has no event mode (hasEventMode = false)");
}

fmi3Status fmi3GetNumberOfVariableDependencies(fmi3Instance instance, fmi3ValueReference valueReference,
                                               size_t *nDependencies)
{
    (void)valueReference;
    (void)nDependencies;
    return unsupported(instance, "fmi3GetNumberOfVariableDependencies",
                       "this FMU provides no variable dependencies at run time (read ModelStructure)");
}

fmi3Status fmi3GetVariableDependencies(fmi3Instance instance, fmi3ValueReference dependent,
                                       size_t elementIndicesOfDependent[], fmi3ValueReference independents[],
                                       size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
                                       size_t nDependencies)
{
    (void)dependent;
    (void)elementIndicesOfDependent;
    (void)independents;
    (void)elementIndicesOfIndependents;
    (void)dependencyKinds;
    (void)nDependencies;
    return unsupported(instance, "fmi3GetVariableDependencies",
                       "this FMU provides no variable dependencies at run time (read ModelStructure)");
}

fmi3Status fmi3GetDirectionalDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                        const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                        size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, "fmi3GetDirectionalDerivative",
                       "this FMU provides no directional derivatives (providesDirectionalDerivatives = false)");
}

fmi3Status fmi3GetAdjointDerivative(fmi3Instance instance, const fmi3ValueReference unknowns[], size_t nUnknowns,
                                    const fmi3ValueReference knowns[], size_t nKnowns, const fmi3Float64 seed[],
                                    size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
{
    (void)unknowns;
    (void)nUnknowns;
    (void)knowns;
    (void)nKnowns;
    (void)seed;
    (void)nSeed;
    (void)sensitivity;
    (void)nSensitivity;
    return unsupported(instance, "fmi3GetAdjointDerivative",
                       "this FMU provides no adjoint derivatives (providesAdjointDerivatives = false)");
}

fmi3Status fmi3EnterConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterConfigurationMode",
                       "this FMU has no structural parameters (no configuration mode)");
}

fmi3Status fmi3ExitConfigurationMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3ExitConfigurationMode",
                       "this FMU has no structural parameters (no configuration mode)");
}

fmi3Status fmi3GetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, fmi3Float64 intervals[], fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)intervals;
    (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalDecimal", "this FMU has no clocks");
}

fmi3Status fmi3GetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
                                   fmi3IntervalQualifier qualifiers[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)counters;
    (void)resolutions;
    (void)qualifiers;
    return unsupported(instance, "fmi3GetIntervalFraction", "this FMU has no clocks");
}

fmi3Status fmi3GetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, fmi3Float64 shifts[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)shifts;
    return unsupported(instance, "fmi3GetShiftDecimal", "this FMU has no clocks");
}

fmi3Status fmi3GetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)counters;
    (void)resolutions;
    return unsupported(instance, "fmi3GetShiftFraction", "this FMU has no clocks");
}

fmi3Status fmi3SetIntervalDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                  size_t nValueReferences, const fmi3Float64 intervals[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)intervals;
    return unsupported(instance, "fmi3SetIntervalDecimal", "this FMU has no clocks");
}

fmi3Status fmi3SetIntervalFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                   size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)counters;
    (void)resolutions;
    return unsupported(instance, "fmi3SetIntervalFraction", "this FMU has no clocks");
}

fmi3Status fmi3SetShiftDecimal(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                               size_t nValueReferences, const fmi3Float64 shifts[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)shifts;
    return unsupported(instance, "fmi3SetShiftDecimal", "this FMU has no clocks");
}

fmi3Status fmi3SetShiftFraction(fmi3Instance instance, const fmi3ValueReference valueReferences[],
                                size_t nValueReferences, const fmi3UInt64 counters[], const fmi3UInt64 resolutions[])
{
    (void)valueReferences;
    (void)nValueReferences;
    (void)counters;
    (void)resolutions;
    return unsupported(instance, "fmi3SetShiftFraction", "this FMU has no clocks");
}

fmi3Status fmi3EvaluateDiscreteStates(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EvaluateDiscreteStates", "this FMU has no event mode (hasEventMode = false)");
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance instance, fmi3Boolean *discreteStatesNeedUpdate,
                                    fmi3Boolean *terminateSimulation, fmi3Boolean *nominalsOfContinuousStatesChanged,
                                    fmi3Boolean *valuesOfContinuousStatesChanged, fmi3Boolean *nextEventTimeDefined,
                                    fmi3Float64 *nextEventTime)
{
    (void)discreteStatesNeedUpdate;
    (void)terminateSimulation;
    (void)nominalsOfContinuousStatesChanged;
    (void)valuesOfContinuousStatesChanged;
    (void)nextEventTimeDefined;
    (void)nextEventTime;
    return unsupported(instance, "fmi3UpdateDiscreteStates", "this FMU has no event mode (hasEventMode = false)");
}

fmi3Status fmi3EnterContinuousTimeMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterContinuousTimeMode",
                       "this FMU supports co-simulation only (no model exchange)");
}

fmi3Status fmi3CompletedIntegratorStep(fmi3Instance instance, fmi3Boolean noSetFMUStatePriorToCurrentPoint,
                                       fmi3Boolean *enterEventMode, fmi3Boolean *terminateSimulation)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    (void)enterEventMode;
    (void)terminateSimulation;
    return unsupported(instance, "fmi3CompletedIntegratorStep",
                       "this FMU supports co-simulation only (no model exchange)");
}

fmi3Status fmi3SetTime(fmi3Instance instance, fmi3Float64 time)
{
    (void)time;
    return unsupported(instance, "fmi3SetTime", "this FMU supports co-simulation only (no model exchange)");
}

fmi3Status fmi3SetContinuousStates(fmi3Instance instance, const fmi3Float64 continuousStates[],
                                   size_t nContinuousStates)
{
    (void)continuousStates;
    (void)nContinuousStates;
    return unsupported(instance, "fmi3SetContinuousStates", "this FMU supports co-simulation only (no model exchange)");
}

fmi3Status fmi3GetContinuousStateDerivatives(fmi3Instance instance, fmi3Float64 derivatives[], size_t nContinuousStates)
{
    (void)derivatives;
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetContinuousStateDerivatives",
                       "this FMU supports co-simulation only (no model exchange)");
}

fmi3Status fmi3GetEventIndicators(fmi3Instance instance, fmi3Float64 eventIndicators[], size_t nEventIndicators)
{
    (void)eventIndicators;
    (void)nEventIndicators;
    return unsupported(instance, "fmi3GetEventIndicators", "this FMU supports co-simulation only (no model exchange)");
}

fmi3Status fmi3GetContinuousStates(fmi3Instance instance, fmi3Float64 continuousStates[], size_t nContinuousStates)
{
    (void)continuousStates;
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetContinuousStates", "this FMU supports co-simulation only (no model exchange)");
}

fmi3Status fmi3GetNominalsOfContinuousStates(fmi3Instance instance, fmi3Float64 nominals[], size_t nContinuousStates)
{
    (void)nominals;
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNominalsOfContinuousStates",
                       "this FMU supports co-simulation only (no model exchange)");
}

fmi3Status fmi3GetNumberOfEventIndicators(fmi3Instance instance, size_t *nEventIndicators)
{
    (void)nEventIndicators;
    return unsupported(instance, "fmi3GetNumberOfEventIndicators",
                       "this FMU supports co-simulation only (no model exchange)");
}

fmi3Status fmi3GetNumberOfContinuousStates(fmi3Instance instance, size_t *nContinuousStates)
{
    (void)nContinuousStates;
    return unsupported(instance, "fmi3GetNumberOfContinuousStates",
                       "this FMU supports co-simulation only (no model exchange)");
}

fmi3Status fmi3EnterStepMode(fmi3Instance instance)
{
    return unsupported(instance, "fmi3EnterStepMode",
                       "this FMU has no event mode (hasEventMode = false): it is in Step Mode after initialization");
}

fmi3Status fmi3ActivateModelPartition(fmi3Instance instance, fmi3ValueReference clockReference,
                                      fmi3Float64 activationTime)
{
    (void)clockReference;
    (void)activationTime;
    return unsupported(instance, "fmi3ActivateModelPartition",
                       "this FMU supports co-simulation only (no scheduled execution)");
}
