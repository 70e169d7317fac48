/*
 * The FMI 2.0 wrapper's state check, entry point by entry point: each fmi2* function
 * that some reachable state forbids is called, on a fresh toy-model instance, in such
 * a state; it must return fmi2Error and log "<function>: not allowed in state <state>",
 * and the instance must stay in its state (a call allowed there still succeeds).
 *
 * Not in the table: fmi2SetDebugLogging (allowed in every state), and fmi2FreeInstance,
 * fmi2Reset and the FMU-state functions, refused only in stepInProgress, which a
 * synchronous fmi2DoStep never leaves the instance in.
 * Exit status 0 when every check holds; each failure is printed.
 */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static char last[2048];
static int last_status = -1;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env;
    (void)name;
    (void)category;
    snprintf(last, sizeof last, "%s", message);
    last_status = (int)status;
}

enum { INSTANTIATED, INITIALIZATION, STEP_COMPLETE, STEP_FAILED, TERMINATED };
static const char *const STATE_NAMES[] = {"instantiated", "initializationMode", "stepComplete", "stepFailed",
                                          "terminated"};

static fmi2ValueReference vr0 = 0, vr_u = 0, vr_y = 1;
static fmi2Real real_value = 1.0;
static fmi2Integer int_value = 1;
static fmi2Boolean bool_value = fmi2False;
static fmi2String string_value = "x";

/* one call per entry point, the arguments valid for the toy model */
static fmi2Status setup(fmi2Component c)
{
    return fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0);
}
static fmi2Status enter(fmi2Component c)
{
    return fmi2EnterInitializationMode(c);
}
static fmi2Status exit_init(fmi2Component c)
{
    return fmi2ExitInitializationMode(c);
}
static fmi2Status terminate(fmi2Component c)
{
    return fmi2Terminate(c);
}
static fmi2Status get_real(fmi2Component c)
{
    fmi2Real v;
    return fmi2GetReal(c, &vr_y, 1, &v);
}
static fmi2Status get_integer(fmi2Component c)
{
    fmi2Integer v;
    return fmi2GetInteger(c, &vr0, 1, &v);
}
static fmi2Status get_boolean(fmi2Component c)
{
    fmi2Boolean v;
    return fmi2GetBoolean(c, &vr0, 1, &v);
}
static fmi2Status get_string(fmi2Component c)
{
    fmi2String v;
    return fmi2GetString(c, &vr0, 1, &v);
}
static fmi2Status set_real(fmi2Component c)
{
    return fmi2SetReal(c, &vr_u, 1, &real_value);
}
static fmi2Status set_integer(fmi2Component c)
{
    return fmi2SetInteger(c, &vr0, 1, &int_value);
}
static fmi2Status set_boolean(fmi2Component c)
{
    return fmi2SetBoolean(c, &vr0, 1, &bool_value);
}
static fmi2Status set_string(fmi2Component c)
{
    return fmi2SetString(c, &vr0, 1, &string_value);
}
static fmi2Status directional(fmi2Component c)
{
    fmi2Real dv;
    return fmi2GetDirectionalDerivative(c, &vr_y, 1, &vr_u, 1, &real_value, &dv);
}
static fmi2Status input_derivatives(fmi2Component c)
{
    return fmi2SetRealInputDerivatives(c, &vr_u, 1, &int_value, &real_value);
}
static fmi2Status output_derivatives(fmi2Component c)
{
    fmi2Real v;
    return fmi2GetRealOutputDerivatives(c, &vr_y, 1, &int_value, &v);
}
static fmi2Status do_step(fmi2Component c)
{
    return fmi2DoStep(c, 0.0, 1e-3, fmi2True);
}
static fmi2Status cancel_step(fmi2Component c)
{
    return fmi2CancelStep(c);
}
static fmi2Status get_status(fmi2Component c)
{
    fmi2Status v;
    return fmi2GetStatus(c, fmi2DoStepStatus, &v);
}
static fmi2Status get_real_status(fmi2Component c)
{
    fmi2Real v;
    return fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &v);
}
static fmi2Status get_integer_status(fmi2Component c)
{
    fmi2Integer v;
    return fmi2GetIntegerStatus(c, fmi2DoStepStatus, &v);
}
static fmi2Status get_boolean_status(fmi2Component c)
{
    fmi2Boolean v;
    return fmi2GetBooleanStatus(c, fmi2Terminated, &v);
}
static fmi2Status get_string_status(fmi2Component c)
{
    fmi2String v;
    return fmi2GetStringStatus(c, fmi2PendingStatus, &v);
}

static const struct {
    const char *name;
    fmi2Status (*call)(fmi2Component);
    int state;                          /* a state the function is not allowed in */
    fmi2Status (*still)(fmi2Component); /* allowed there: the refusal left the state as it was */
} CASES[] = {
    {"fmi2SetupExperiment", setup, INITIALIZATION, get_real},
    {"fmi2EnterInitializationMode", enter, STEP_COMPLETE, do_step},
    {"fmi2ExitInitializationMode", exit_init, INSTANTIATED, setup},
    {"fmi2Terminate", terminate, INITIALIZATION, exit_init},
    {"fmi2GetReal", get_real, INSTANTIATED, set_real},
    {"fmi2GetInteger", get_integer, INSTANTIATED, enter},
    {"fmi2GetBoolean", get_boolean, INSTANTIATED, set_boolean},
    {"fmi2GetString", get_string, INSTANTIATED, set_string},
    {"fmi2SetReal", set_real, TERMINATED, get_real},
    {"fmi2SetInteger", set_integer, STEP_FAILED, get_real_status},
    {"fmi2SetBoolean", set_boolean, TERMINATED, get_boolean},
    {"fmi2SetString", set_string, STEP_FAILED, terminate},
    {"fmi2GetDirectionalDerivative", directional, INSTANTIATED, setup},
    {"fmi2SetRealInputDerivatives", input_derivatives, TERMINATED, get_real},
    {"fmi2GetRealOutputDerivatives", output_derivatives, INITIALIZATION, exit_init},
    {"fmi2DoStep", do_step, TERMINATED, get_real},
    {"fmi2CancelStep", cancel_step, STEP_COMPLETE, do_step},
    {"fmi2GetStatus", get_status, INSTANTIATED, enter},
    {"fmi2GetRealStatus", get_real_status, INITIALIZATION, exit_init},
    {"fmi2GetIntegerStatus", get_integer_status, INSTANTIATED, setup},
    {"fmi2GetBooleanStatus", get_boolean_status, INITIALIZATION, get_real},
    {"fmi2GetStringStatus", get_string_status, INSTANTIATED, set_real},
};

/* a fresh instance driven into `state` along the toy model's ordinary path */
static fmi2Component in_state(const fmi2CallbackFunctions *cb, int state)
{
    fmi2Component c = fmi2Instantiate("t", fmi2CoSimulation, "{toy}", "file:///tmp", cb, fmi2False, fmi2False);
    fmi2Boolean discard = fmi2True;
    if (!c || state == INSTANTIATED)
        return c;
    if (setup(c) != fmi2OK || enter(c) != fmi2OK)
        goto fail;
    if (state == INITIALIZATION)
        return c;
    if (exit_init(c) != fmi2OK)
        goto fail;
    if (state == STEP_FAILED && (fmi2SetBoolean(c, &vr0, 1, &discard) != fmi2OK || do_step(c) != fmi2Discard))
        goto fail;
    if (state == TERMINATED && terminate(c) != fmi2OK)
        goto fail;
    return c;
fail:
    fmi2FreeInstance(c);
    return NULL;
}

int main(void)
{
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    int failures = 0;
    size_t i, n = sizeof CASES / sizeof CASES[0];
    for (i = 0; i < n; i++) {
        char want[256];
        fmi2Status st;
        fmi2Component c = in_state(&cb, CASES[i].state);
        if (!c) {
            printf("FAIL %s: cannot reach state %s (last message: %s)\n", CASES[i].name, STATE_NAMES[CASES[i].state],
                   last);
            failures++;
            continue;
        }
        snprintf(want, sizeof want, "%s: not allowed in state %s", CASES[i].name, STATE_NAMES[CASES[i].state]);
        last[0] = '\0';
        last_status = -1;
        st = CASES[i].call(c);
        if (st != fmi2Error || last_status != fmi2Error || strstr(last, want) == NULL) {
            printf("FAIL %s in %s: returned %d, logged %d '%s', expected fmi2Error and '%s'\n", CASES[i].name,
                   STATE_NAMES[CASES[i].state], (int)st, last_status, last, want);
            failures++;
        }
        st = CASES[i].still(c);
        if (st != fmi2OK) {
            printf("FAIL %s in %s: the refusal changed the state: the next allowed call returned %d ('%s')\n",
                   CASES[i].name, STATE_NAMES[CASES[i].state], (int)st, last);
            failures++;
        }
        fmi2FreeInstance(c);
    }
    printf("%u entry points refused in a wrong state\n", (unsigned)n);
    printf("%s (%d failure%s)\n", failures ? "FAILED" : "ok", failures, failures == 1 ? "" : "s");
    return failures ? 1 : 0;
}
