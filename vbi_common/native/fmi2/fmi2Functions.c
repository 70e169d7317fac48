/*
 * fmi2Functions.c - vbi-cosim's model-independent FMI 2.0 co-simulation wrapper.
 *
 * Written from the FMI 2.0 standard (co-simulation, sections 2 and 4). Every entry
 * point begins with the same check: the instance is ours and the FMI state machine
 * is in one of the states the function may be called in (the FUNCTIONS table below:
 * one bit mask of VbiMachineState per function). A call in the wrong state is
 * refused with a message naming the function, the state and the allowed states.
 *
 * Refused calls (wrong state, NULL or out-of-range arguments, a non-finite Real,
 * an output that is set, a step that is not > 0 or does not start at the instance's
 * time) return fmi2Error and change nothing: the instance keeps its state and values.
 * A model callback that fails (VBI_ERROR) puts the instance into the error state
 * (FMI 2.0: then only getters, fmi2SetFMUstate, fmi2Reset and fmi2FreeInstance are
 * allowed); a step the model discards (VBI_DISCARD) puts it into stepFailed with the
 * state unchanged.
 *
 * The model is the table `vbi_model` (vbi_model.h) compiled into the same library.
 */
#include <float.h>
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "fmi2Functions.h"
#include "vbi_instance.h"

/* ---- the state machine as data ------------------------------------------------ */

#define S_ANY_INSTANCE                                                                                              \
    (VBI_S_INSTANTIATED | VBI_S_INITIALIZATION | VBI_S_STEP_COMPLETE | VBI_S_STEP_IN_PROGRESS | VBI_S_STEP_FAILED | \
     VBI_S_STEP_CANCELED | VBI_S_TERMINATED | VBI_S_ERROR)
#define S_FREE                                                                                                   \
    (VBI_S_INSTANTIATED | VBI_S_INITIALIZATION | VBI_S_STEP_COMPLETE | VBI_S_STEP_FAILED | VBI_S_STEP_CANCELED | \
     VBI_S_TERMINATED | VBI_S_ERROR)
#define S_GET                                                                                                  \
    (VBI_S_INITIALIZATION | VBI_S_STEP_COMPLETE | VBI_S_STEP_FAILED | VBI_S_STEP_CANCELED | VBI_S_TERMINATED | \
     VBI_S_ERROR)
#define S_SET (VBI_S_INSTANTIATED | VBI_S_INITIALIZATION | VBI_S_STEP_COMPLETE)
#define S_STATUS (VBI_S_STEP_COMPLETE | VBI_S_STEP_IN_PROGRESS | VBI_S_STEP_FAILED | VBI_S_TERMINATED)

static const struct {
    const char *name;
    unsigned int allowed; /* VbiMachineState bits */
} FUNCTIONS[F_COUNT] = {
    [F_SetDebugLogging] = {"fmi2SetDebugLogging", S_ANY_INSTANCE},
    [F_FreeInstance] = {"fmi2FreeInstance", S_FREE},
    [F_SetupExperiment] = {"fmi2SetupExperiment", VBI_S_INSTANTIATED},
    [F_EnterInitializationMode] = {"fmi2EnterInitializationMode", VBI_S_INSTANTIATED},
    [F_ExitInitializationMode] = {"fmi2ExitInitializationMode", VBI_S_INITIALIZATION},
    [F_Terminate] = {"fmi2Terminate", VBI_S_STEP_COMPLETE | VBI_S_STEP_FAILED},
    [F_Reset] = {"fmi2Reset", S_FREE},
    [F_GetReal] = {"fmi2GetReal", S_GET},
    [F_GetInteger] = {"fmi2GetInteger", S_GET},
    [F_GetBoolean] = {"fmi2GetBoolean", S_GET},
    [F_GetString] = {"fmi2GetString", S_GET},
    [F_SetReal] = {"fmi2SetReal", S_SET},
    [F_SetInteger] = {"fmi2SetInteger", S_SET},
    [F_SetBoolean] = {"fmi2SetBoolean", S_SET},
    [F_SetString] = {"fmi2SetString", S_SET},
    [F_GetFMUstate] = {"fmi2GetFMUstate", S_FREE},
    [F_SetFMUstate] = {"fmi2SetFMUstate", S_FREE},
    [F_FreeFMUstate] = {"fmi2FreeFMUstate", S_FREE},
    [F_SerializedFMUstateSize] = {"fmi2SerializedFMUstateSize", S_FREE},
    [F_SerializeFMUstate] = {"fmi2SerializeFMUstate", S_FREE},
    [F_DeSerializeFMUstate] = {"fmi2DeSerializeFMUstate", S_FREE},
    [F_GetDirectionalDerivative] = {"fmi2GetDirectionalDerivative", S_GET},
    [F_SetRealInputDerivatives] = {"fmi2SetRealInputDerivatives", S_SET},
    [F_GetRealOutputDerivatives] = {"fmi2GetRealOutputDerivatives", VBI_S_STEP_COMPLETE | VBI_S_STEP_FAILED |
                                                                        VBI_S_STEP_CANCELED | VBI_S_TERMINATED |
                                                                        VBI_S_ERROR},
    [F_DoStep] = {"fmi2DoStep", VBI_S_STEP_COMPLETE},
    [F_CancelStep] = {"fmi2CancelStep", VBI_S_STEP_IN_PROGRESS},
    [F_GetStatus] = {"fmi2GetStatus", S_STATUS},
    [F_GetRealStatus] = {"fmi2GetRealStatus", S_STATUS},
    [F_GetIntegerStatus] = {"fmi2GetIntegerStatus", S_STATUS},
    [F_GetBooleanStatus] = {"fmi2GetBooleanStatus", S_STATUS},
    [F_GetStringStatus] = {"fmi2GetStringStatus", S_STATUS},
};

VbiInstance *vbi_begin(fmi2Component c, VbiFunctionId f)
{
    VbiInstance *inst = (VbiInstance *)c;
    if (!inst || inst->magic != VBI_INSTANCE_MAGIC)
        return NULL;
    inst->env.function = FUNCTIONS[f].name;
    if (!(inst->state & FUNCTIONS[f].allowed)) {
        char allowed[256];
        vbi_state_list(FUNCTIONS[f].allowed, allowed, sizeof allowed);
        vbi_log(&inst->env, VBI_ERROR, "not allowed in state %s (allowed in: %s)", vbi_state_name(inst->state),
                allowed);
        return NULL;
    }
    return inst;
}

/* vbi_begin inlined into the calls made every exchange step (get, set, step): the accepted call's test,
 * vbi_begin itself (and its message) for every other case. */
static inline VbiInstance *begin_hot(fmi2Component c, VbiFunctionId f)
{
    VbiInstance *inst = (VbiInstance *)c;
    if (inst && inst->magic == VBI_INSTANCE_MAGIC && (inst->state & FUNCTIONS[f].allowed)) {
        inst->env.function = FUNCTIONS[f].name;
        return inst;
    }
    return vbi_begin(c, f);
}

fmi2Status vbi_from_model(VbiInstance *inst, VbiStatus status)
{
    switch (status) {
    case VBI_OK:
        return fmi2OK;
    case VBI_WARNING:
        return fmi2Warning;
    case VBI_DISCARD:
        return fmi2Discard;
    default:
        inst->state = VBI_S_ERROR;
        return fmi2Error;
    }
}

fmi2Status vbi_refuse(VbiInstance *inst, const char *what)
{
    vbi_log(&inst->env, VBI_ERROR, "%s", what);
    return fmi2Error;
}

/* ---- platform, logging, life cycle -------------------------------------------- */

const char *fmi2GetTypesPlatform(void)
{
    return fmi2TypesPlatform;
}

const char *fmi2GetVersion(void)
{
    return fmi2Version;
}

static const char *const CATEGORY_NAMES[] = {"logStatusWarning", "logStatusDiscard", "logStatusError", "logStatusFatal",
                                             "logAll"};
#define N_CATEGORIES (sizeof CATEGORY_NAMES / sizeof CATEGORY_NAMES[0])

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[])
{
    VbiInstance *inst = vbi_begin(c, F_SetDebugLogging);
    if (!inst)
        return fmi2Error;
    if (nCategories > 0 && !categories)
        return vbi_refuse(inst, "categories is NULL but nCategories > 0");
    unsigned int mask = nCategories == 0 ? VBI_LOG_EVERYTHING : 0;
    for (size_t i = 0; i < nCategories; i++) {
        size_t k = 0;
        while (k < N_CATEGORIES && (!categories[i] || strcmp(categories[i], CATEGORY_NAMES[k]) != 0))
            k++;
        if (k == N_CATEGORIES) {
            vbi_log(&inst->env, VBI_ERROR,
                    "unknown log category '%s' (known: logStatusWarning, logStatusDiscard, logStatusError, "
                    "logStatusFatal, logAll)",
                    categories[i] ? categories[i] : "(NULL)");
            return fmi2Error;
        }
        mask |= (k == N_CATEGORIES - 1) ? VBI_LOG_EVERYTHING : (1u << k);
    }
    inst->env.logging_on = loggingOn ? 1 : 0;
    inst->env.categories = mask;
    return fmi2OK;
}

static void release(VbiInstance *inst)
{
    const VbiEnv *env = &inst->env;
    fmi2CallbackFreeMemory free_memory = env->callbacks.freeMemory;
    if (inst->model)
        vbi_model.destroy(inst->model, env);
    free_memory(inst->env.instance_name);
    free_memory(inst->env.message);
    free_memory(inst->env.escaped);
    inst->magic = 0;
    free_memory(inst);
}

static void read_variables(VbiInstance *inst)
{
    for (int t = 0; t < VBI_N_TYPES; t++) {
        size_t n = 0;
        inst->variables[t] = vbi_model.variables(inst->model, (VbiType)t, &n);
        inst->count[t] = inst->variables[t] ? n : 0;
    }
}

static void restart(VbiInstance *inst)
{
    vbi_model.reset(inst->model);
    inst->state = VBI_S_INSTANTIATED;
    inst->start_time = inst->last_successful_time = 0.0;
    inst->stop_time = 0.0;
    inst->stop_time_defined = 0;
    inst->last_step_status = fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)visible;
    if (!functions)
        return NULL;
    const char *name = instanceName ? instanceName : "";
    if (!functions->allocateMemory || !functions->freeMemory) {
        if (functions->logger)
            functions->logger(functions->componentEnvironment, name, fmi2Error, "logStatusError",
                              "fmi2Instantiate: the callback functions allocateMemory and freeMemory are required");
        return NULL;
    }
    VbiInstance *inst = functions->allocateMemory(1, sizeof *inst);
    if (!inst)
        return NULL;
    memset(inst, 0, sizeof *inst);
    inst->env.callbacks = *functions;
    inst->env.function = "fmi2Instantiate";
    inst->env.logging_on = loggingOn ? 1 : 0;
    inst->env.categories = VBI_LOG_EVERYTHING;
    inst->env.message = functions->allocateMemory(VBI_MESSAGE_SIZE, 1);
    inst->env.escaped = functions->allocateMemory(2 * VBI_MESSAGE_SIZE, 1);
    inst->magic = VBI_INSTANCE_MAGIC;
    if (!inst->env.message || !inst->env.escaped) {
        release(inst);
        return NULL;
    }
    inst->env.message[0] = inst->env.escaped[0] = '\0';
    inst->env.instance_name = vbi_strdup(&inst->env, name);
    if (!inst->env.instance_name)
        goto fail;
    if (!instanceName || !instanceName[0]) {
        vbi_log(&inst->env, VBI_ERROR, "instanceName must be a non-empty string");
        goto fail;
    }
    if (fmuType != fmi2CoSimulation) {
        vbi_log(&inst->env, VBI_ERROR, "%s supports co-simulation only (fmuType = fmi2CoSimulation), got fmuType %d",
                vbi_model.name, (int)fmuType);
        goto fail;
    }
    if (!fmuGUID) {
        vbi_log(&inst->env, VBI_ERROR, "fmuGUID is NULL; pass the guid of modelDescription.xml");
        goto fail;
    }
    if (!fmuResourceLocation) {
        vbi_log(&inst->env, VBI_ERROR, "fmuResourceLocation is NULL; pass the URI of the FMU's resources folder");
        goto fail;
    }
    char *path = vbi_resource_path(&inst->env, fmuResourceLocation);
    if (!path)
        goto fail;
    inst->model = vbi_model.create(&inst->env, path, fmuGUID);
    vbi_free(&inst->env, path);
    if (!inst->model)
        goto fail;
    read_variables(inst);
    inst->model_state_size = vbi_model.state_size(inst->model);
    inst->guid_hash = vbi_hash(fmuGUID);
    restart(inst);
    vbi_log(&inst->env, VBI_OK, "instantiated %s from %s", vbi_model.name, fmuResourceLocation);
    return inst;
fail:
    release(inst);
    return NULL;
}

void fmi2FreeInstance(fmi2Component c)
{
    VbiInstance *inst = vbi_begin(c, F_FreeInstance);
    if (inst)
        release(inst);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance, fmi2Real startTime,
                               fmi2Boolean stopTimeDefined, fmi2Real stopTime)
{
    (void)toleranceDefined;
    (void)tolerance; /* the modal step is exact: there is no tolerance to control */
    VbiInstance *inst = vbi_begin(c, F_SetupExperiment);
    if (!inst)
        return fmi2Error;
    if (!isfinite(startTime)) {
        vbi_log(&inst->env, VBI_ERROR, "startTime = %g is not a finite number", startTime);
        return fmi2Error;
    }
    if (stopTimeDefined && !(isfinite(stopTime) && stopTime >= startTime)) {
        vbi_log(&inst->env, VBI_ERROR, "stopTime = %g must be a finite number >= startTime = %.17g", stopTime,
                startTime);
        return fmi2Error;
    }
    inst->start_time = inst->last_successful_time = startTime;
    inst->stop_time_defined = stopTimeDefined ? 1 : 0;
    inst->stop_time = stopTimeDefined ? stopTime : 0.0;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c)
{
    VbiInstance *inst = vbi_begin(c, F_EnterInitializationMode);
    if (!inst)
        return fmi2Error;
    fmi2Status st = fmi2OK;
    if (vbi_model.enter_initialization)
        st = vbi_from_model(inst, vbi_model.enter_initialization(inst->model, inst->start_time));
    if (st <= fmi2Warning)
        inst->state = VBI_S_INITIALIZATION;
    return st;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c)
{
    VbiInstance *inst = vbi_begin(c, F_ExitInitializationMode);
    if (!inst)
        return fmi2Error;
    fmi2Status st = fmi2OK;
    if (vbi_model.exit_initialization)
        st = vbi_from_model(inst, vbi_model.exit_initialization(inst->model));
    if (st <= fmi2Warning)
        inst->state = VBI_S_STEP_COMPLETE;
    return st;
}

fmi2Status fmi2Terminate(fmi2Component c)
{
    VbiInstance *inst = vbi_begin(c, F_Terminate);
    if (!inst)
        return fmi2Error;
    inst->state = VBI_S_TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c)
{
    VbiInstance *inst = vbi_begin(c, F_Reset);
    if (!inst)
        return fmi2Error;
    restart(inst);
    return fmi2OK;
}

/* ---- values ------------------------------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[])
{
    VbiInstance *inst = begin_hot(c, F_GetReal);
    if (!inst || !vbi_check_access(inst, VBI_REAL, vr, nvr, value, 0))
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    fmi2Status st = vbi_from_model(inst, vbi_model.get_real(inst->model, vr, nvr, value));
    if (st > fmi2Warning)
        return st;
    for (size_t i = 0; i < nvr; i++) {
        if (!isfinite(value[i])) {
            vbi_log(&inst->env, VBI_ERROR, "%s evaluates to %g", vbi_model.variable_name(inst->model, VBI_REAL, vr[i]),
                    value[i]);
            inst->state = VBI_S_ERROR;
            return fmi2Error;
        }
    }
    return st;
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[])
{
    VbiInstance *inst = begin_hot(c, F_SetReal);
    if (!inst || !vbi_check_access(inst, VBI_REAL, vr, nvr, value, 1))
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    for (size_t i = 0; i < nvr; i++) {
        if (!isfinite(value[i])) {
            vbi_log(&inst->env, VBI_ERROR, "%s = %g is not a finite number; nothing was set",
                    vbi_model.variable_name(inst->model, VBI_REAL, vr[i]), value[i]);
            return fmi2Error;
        }
    }
    return vbi_from_model(inst, vbi_model.set_real(inst->model, vr, nvr, value));
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[])
{
    VbiInstance *inst = vbi_begin(c, F_GetInteger);
    if (!inst || !vbi_check_access(inst, VBI_INTEGER, vr, nvr, value, 0))
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (!vbi_model.get_integer)
        return vbi_refuse(inst, "the model has no get_integer callback");
    return vbi_from_model(inst, vbi_model.get_integer(inst->model, vr, nvr, value));
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[])
{
    VbiInstance *inst = vbi_begin(c, F_SetInteger);
    if (!inst || !vbi_check_access(inst, VBI_INTEGER, vr, nvr, value, 1))
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (!vbi_model.set_integer)
        return vbi_refuse(inst, "the model has no set_integer callback");
    return vbi_from_model(inst, vbi_model.set_integer(inst->model, vr, nvr, value));
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[])
{
    VbiInstance *inst = vbi_begin(c, F_GetBoolean);
    if (!inst || !vbi_check_access(inst, VBI_BOOLEAN, vr, nvr, value, 0))
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (!vbi_model.get_boolean)
        return vbi_refuse(inst, "the model has no get_boolean callback");
    return vbi_from_model(inst, vbi_model.get_boolean(inst->model, vr, nvr, value));
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[])
{
    VbiInstance *inst = vbi_begin(c, F_SetBoolean);
    if (!inst || !vbi_check_access(inst, VBI_BOOLEAN, vr, nvr, value, 1))
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (!vbi_model.set_boolean)
        return vbi_refuse(inst, "the model has no set_boolean callback");
    return vbi_from_model(inst, vbi_model.set_boolean(inst->model, vr, nvr, value));
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[])
{
    VbiInstance *inst = vbi_begin(c, F_GetString);
    if (!inst || !vbi_check_access(inst, VBI_STRING, vr, nvr, value, 0))
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    if (!vbi_model.get_string)
        return vbi_refuse(inst, "the model has no get_string callback");
    return vbi_from_model(inst, vbi_model.get_string(inst->model, vr, nvr, value));
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[])
{
    VbiInstance *inst = vbi_begin(c, F_SetString);
    if (!inst || !vbi_check_access(inst, VBI_STRING, vr, nvr, value, 1))
        return fmi2Error;
    if (nvr == 0)
        return fmi2OK;
    for (size_t i = 0; i < nvr; i++)
        if (!value[i]) {
            vbi_log(&inst->env, VBI_ERROR, "value[%zu] (%s) is NULL", i,
                    vbi_model.variable_name(inst->model, VBI_STRING, vr[i]));
            return fmi2Error;
        }
    if (!vbi_model.set_string)
        return vbi_refuse(inst, "the model has no set_string callback");
    return vbi_from_model(inst, vbi_model.set_string(inst->model, vr, nvr, value));
}

/* ---- input and output derivatives, directional derivatives -------------------- */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[])
{
    VbiInstance *inst = vbi_begin(c, F_SetRealInputDerivatives);
    if (!inst)
        return fmi2Error;
    if (!vbi_model.set_input_derivative)
        return vbi_refuse(inst, "this FMU does not interpolate inputs (canInterpolateInputs = false)");
    if (nvr == 0)
        return fmi2OK;
    if (!order)
        return vbi_refuse(inst, "order is NULL");
    if (!vbi_check_access(inst, VBI_REAL, vr, nvr, value, 0))
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        const char *name = vbi_model.variable_name(inst->model, VBI_REAL, vr[i]);
        if (inst->variables[VBI_REAL][vr[i]].causality != VBI_INPUT) {
            vbi_log(&inst->env, VBI_ERROR, "%s is not an input; derivatives can be set for inputs only", name);
            return fmi2Error;
        }
        if (order[i] < 1) {
            vbi_log(&inst->env, VBI_ERROR, "order %d for %s: the order of a derivative is >= 1", (int)order[i], name);
            return fmi2Error;
        }
        if (!isfinite(value[i])) {
            vbi_log(&inst->env, VBI_ERROR, "derivative of order %d of %s = %g is not a finite number; nothing was set",
                    (int)order[i], name, value[i]);
            return fmi2Error;
        }
    }
    fmi2Status worst = fmi2OK;
    for (size_t i = 0; i < nvr; i++) {
        fmi2Status st =
            vbi_from_model(inst, vbi_model.set_input_derivative(inst->model, vr[i], (int)order[i], value[i]));
        if (st > worst)
            worst = st;
        if (st == fmi2Error)
            break;
    }
    return worst;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[])
{
    VbiInstance *inst = vbi_begin(c, F_GetRealOutputDerivatives);
    if (!inst)
        return fmi2Error;
    if (!vbi_model.get_output_derivative)
        return vbi_refuse(inst, "this FMU provides no output derivatives (maxOutputDerivativeOrder = 0)");
    if (nvr == 0)
        return fmi2OK;
    if (!order)
        return vbi_refuse(inst, "order is NULL");
    if (!vbi_check_access(inst, VBI_REAL, vr, nvr, value, 0))
        return fmi2Error;
    for (size_t i = 0; i < nvr; i++) {
        const char *name = vbi_model.variable_name(inst->model, VBI_REAL, vr[i]);
        if (inst->variables[VBI_REAL][vr[i]].causality != VBI_OUTPUT) {
            vbi_log(&inst->env, VBI_ERROR, "%s is not an output", name);
            return fmi2Error;
        }
        if (order[i] < 1) {
            vbi_log(&inst->env, VBI_ERROR, "order %d for %s: the order of a derivative is >= 1", (int)order[i], name);
            return fmi2Error;
        }
    }
    fmi2Status worst = fmi2OK;
    for (size_t i = 0; i < nvr; i++) {
        fmi2Status st =
            vbi_from_model(inst, vbi_model.get_output_derivative(inst->model, vr[i], (int)order[i], &value[i]));
        if (st > worst)
            worst = st;
        if (st > fmi2Warning)
            break;
        if (!isfinite(value[i])) {
            vbi_log(&inst->env, VBI_ERROR, "derivative of %s evaluates to %g",
                    vbi_model.variable_name(inst->model, VBI_REAL, vr[i]), value[i]);
            inst->state = VBI_S_ERROR;
            return fmi2Error;
        }
    }
    return worst;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
                                        const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[])
{
    (void)vUnknown_ref;
    (void)nUnknown;
    (void)vKnown_ref;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    VbiInstance *inst = vbi_begin(c, F_GetDirectionalDerivative);
    if (!inst)
        return fmi2Error;
    return vbi_refuse(inst, "this FMU provides no directional derivatives (providesDirectionalDerivative = false)");
}

/* ---- stepping and status ------------------------------------------------------ */

/* The instance's time is the setup experiment's startTime, then the end t + h of each
 * step that succeeded (with the master's own t and h), and what fmi2SetFMUstate /
 * fmi2Reset restore; fmi2DoStep must start there (FMI 2.0: currentCommunicationPoint
 * is where the previous step ended, or the time of the FMU state set since).
 *
 * Round-off criterion: |t - time| <= TIME_ROUND_OFF * DBL_EPSILON * max(|t|, |time|).
 * The instance re-synchronises on the master's t at every step (time := t + h), so no
 * error accumulates over the steps: the two can differ only by how the master forms
 * its next point - t0 + (n + 1) H, integer nanoseconds times 1e-9, t + (t_next - t)
 * - against the one rounding of t + h, a few units in the last place. 64 DBL_EPSILON
 * (about 32 to 64 ulps, 1.4e-14 relative) leaves a wide margin for that and is still
 * orders of magnitude below any real step (a step of 1e-9 s at t = 1e3 s is 1e-12
 * relative), so a step from a wrong time is never taken for round-off. At time 0 the
 * tolerance is 0: every master passes the start time itself. */
#define TIME_ROUND_OFF 64.0

static int at_time(double t, double time)
{
    return fabs(t - time) <= TIME_ROUND_OFF * DBL_EPSILON * fmax(fabs(t), fabs(time));
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint)
{
    (void)noSetFMUStatePriorToCurrentPoint;
    VbiInstance *inst = begin_hot(c, F_DoStep);
    if (!inst)
        return fmi2Error;
    double t = currentCommunicationPoint, h = communicationStepSize;
    if (!isfinite(t)) {
        vbi_log(&inst->env, VBI_ERROR, "currentCommunicationPoint = %g is not a finite number", t);
        return fmi2Error;
    }
    if (!at_time(t, inst->last_successful_time)) {
        vbi_log(&inst->env, VBI_ERROR,
                "currentCommunicationPoint = %.17g, but the FMU is at t = %.17g (the start "
                "time, the end of the last step or the time of the FMU state set): a step must start there",
                t, inst->last_successful_time);
        return fmi2Error;
    }
    if (!(isfinite(h) && h > 0.0)) {
        vbi_log(&inst->env, VBI_ERROR,
                "communicationStepSize = %g at t = %.17g: the step size must be a finite "
                "number > 0",
                h, t);
        return fmi2Error;
    }
    if (!(isfinite(t + h) && t + h > t)) {
        vbi_log(&inst->env, VBI_ERROR, "communicationStepSize = %g at t = %.17g does not advance the time", h, t);
        return fmi2Error;
    }
    if (inst->stop_time_defined && t + h > inst->stop_time + 1e-9 * fmax(1.0, fabs(inst->stop_time))) {
        vbi_log(&inst->env, VBI_ERROR, "the step from t = %.17g by %.17g s goes beyond stopTime = %.17g", t, h,
                inst->stop_time);
        return fmi2Error;
    }
    if (vbi_debug_on(&inst->env))
        vbi_log(&inst->env, VBI_OK, "t = %.17g, h = %.17g", t, h);
    fmi2Status st = vbi_from_model(inst, vbi_model.do_step(inst->model, t, h));
    inst->last_step_status = st;
    if (st <= fmi2Warning) {
        inst->last_successful_time = t + h;
    } else if (st == fmi2Discard) {
        inst->state = VBI_S_STEP_FAILED;
        inst->last_successful_time = t;
    }
    return st;
}

fmi2Status fmi2CancelStep(fmi2Component c)
{
    /* fmi2DoStep always completes before it returns: there is never a step to cancel,
     * so the state check refuses every call. */
    return vbi_begin(c, F_CancelStep) ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value)
{
    VbiInstance *inst = vbi_begin(c, F_GetStatus);
    if (!inst)
        return fmi2Error;
    if (!value)
        return vbi_refuse(inst, "value is NULL");
    if (s != fmi2DoStepStatus) {
        vbi_log(&inst->env, VBI_DISCARD, "status kind %d is not a fmi2Status (only fmi2DoStepStatus is)", (int)s);
        return fmi2Discard;
    }
    *value = inst->last_step_status;
    return fmi2OK;
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value)
{
    VbiInstance *inst = vbi_begin(c, F_GetRealStatus);
    if (!inst)
        return fmi2Error;
    if (!value)
        return vbi_refuse(inst, "value is NULL");
    if (s != fmi2LastSuccessfulTime) {
        vbi_log(&inst->env, VBI_DISCARD, "status kind %d is not a Real (only fmi2LastSuccessfulTime is)", (int)s);
        return fmi2Discard;
    }
    *value = inst->last_successful_time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value)
{
    VbiInstance *inst = vbi_begin(c, F_GetIntegerStatus);
    if (!inst)
        return fmi2Error;
    if (!value)
        return vbi_refuse(inst, "value is NULL");
    vbi_log(&inst->env, VBI_DISCARD, "status kind %d: FMI 2.0 defines no Integer status", (int)s);
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value)
{
    VbiInstance *inst = vbi_begin(c, F_GetBooleanStatus);
    if (!inst)
        return fmi2Error;
    if (!value)
        return vbi_refuse(inst, "value is NULL");
    if (s != fmi2Terminated) {
        vbi_log(&inst->env, VBI_DISCARD, "status kind %d is not a Boolean (only fmi2Terminated is)", (int)s);
        return fmi2Discard;
    }
    *value = fmi2False; /* a discarded step can be retried from a saved state */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value)
{
    VbiInstance *inst = vbi_begin(c, F_GetStringStatus);
    if (!inst)
        return fmi2Error;
    if (!value)
        return vbi_refuse(inst, "value is NULL");
    vbi_log(&inst->env, VBI_DISCARD, "status kind %d: there is no pending asynchronous step to describe", (int)s);
    return fmi2Discard;
}
