/*
 * Unit test of the FMI 2.0 wrapper (vbi_common/native/fmi2) with the toy model
 * (toy_model.c): state machine, refusals with their messages, parameters by
 * variability, Discard -> stepFailed -> restore, FMU state round trips, logging.
 * Exit status 0 when every check holds; each failure is printed.
 */
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static int failures = 0;
static char last[2048];
static int last_status = -1, n_messages = 0;

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env;
    (void)name;
    (void)category;
    snprintf(last, sizeof last, "%s", message); /* unformatted: '%' escapes visible */
    last_status = (int)status;
    n_messages++;
}

#include "test_expect.h"

int main(void)
{
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2ValueReference u = 0, y = 1, k = 2, g = 3, zero = 0, bad = 7;
    double x, one = 1.0, nan = NAN, three = 3.0;

    EXPECT(fmi2Instantiate("t", fmi2ModelExchange, "{toy}", "file:///tmp", &cb, 0, 0) == NULL, "ME accepted");
    EXPECT(strstr(last, "co-simulation only"), "ME refusal message");
    EXPECT(fmi2Instantiate("t", fmi2CoSimulation, "{other}", "file:///tmp", &cb, 0, 0) == NULL, "bad GUID accepted");
    EXPECT(strstr(last, "not the toy"), "GUID message");
    EXPECT(fmi2Instantiate("t", fmi2CoSimulation, "{toy}", "http://host/x", &cb, 0, 0) == NULL, "http accepted");
    fmi2Component c = fmi2Instantiate("t", fmi2CoSimulation, "{toy}", "file:///tmp/a%20b/", &cb, 0, 0);
    EXPECT(c != NULL, "instantiate failed");
    if (!c)
        return 1;
    EXPECT(strcmp(fmi2GetVersion(), "2.0") == 0 && strcmp(fmi2GetTypesPlatform(), "default") == 0, "version");

    STATUS(fmi2GetReal(c, &y, 1, &x), fmi2Error, "not allowed in state instantiated");
    STATUS(fmi2DoStep(c, 0.0, 1e-3, 1), fmi2Error,
           "fmi2DoStep: not allowed in state instantiated (allowed in: stepComplete)");
    STATUS(fmi2SetReal(c, &k, 1, &three), fmi2OK, "");
    STATUS(fmi2SetReal(c, &y, 1, &one), fmi2Error, "y is an output");
    STATUS(fmi2SetReal(c, &bad, 1, &one), fmi2Error, "value reference 7 is not a Real variable of this FMU (0 .. 3)");
    STATUS(fmi2SetReal(c, &u, 1, &nan), fmi2Error, "u = nan is not a finite number");
    STATUS(fmi2SetString(c, &zero, 1, (const char *[]){"a label that is much too long for the toy"}), fmi2Error,
           "longer than");
    STATUS(fmi2Reset(c), fmi2OK, ""); /* the error came from the model: reset to continue */
    STATUS(fmi2SetReal(c, &k, 1, &three), fmi2OK, "");
    STATUS(fmi2SetString(c, &zero, 1, (const char *[]){"named"}), fmi2OK, "");
    STATUS(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 0.5), fmi2OK, "");
    STATUS(fmi2EnterInitializationMode(c), fmi2OK, "");
    STATUS(fmi2ExitInitializationMode(c), fmi2OK, "");
    STATUS(fmi2SetReal(c, &k, 1, &one), fmi2Error, "k is a fixed parameter");
    STATUS(fmi2SetReal(c, &g, 1, &one), fmi2OK, "");
    STATUS(fmi2SetReal(c, &u, 1, &one), fmi2OK, "");
    STATUS(fmi2DoStep(c, 0.0, 0.0, 1), fmi2Error, "must be a finite number > 0");
    STATUS(fmi2DoStep(c, 0.0, -1.0, 1), fmi2Error, "must be a finite number > 0");
    STATUS(fmi2DoStep(c, 0.0, 1.0, 1), fmi2Error, "beyond stopTime");
    int before = n_messages;
    STATUS(fmi2DoStep(c, 0.0, 0.25, 1), fmi2OK, "");
    EXPECT(n_messages == before, "a debug message was sent with logging off");
    STATUS(fmi2GetReal(c, &y, 1, &x), fmi2OK, "");
    EXPECT(x == 3.0 * 1.0 + 1.0 * 0.25, "y = %g", x);
    const char *label = NULL;
    STATUS(fmi2GetString(c, &zero, 1, &label), fmi2OK, "");
    EXPECT(label && strcmp(label, "named") == 0, "label %s", label ? label : "(null)");

    /* logging: a debug message with '%' arrives escaped as a printf format */
    STATUS(fmi2SetDebugLogging(c, 1, 1, (const char *[]){"nonsense"}), fmi2Error, "unknown log category 'nonsense'");
    STATUS(fmi2SetDebugLogging(c, 1, 1, (const char *[]){"logAll"}), fmi2OK, "");
    STATUS(fmi2DoStep(c, 0.25, 0.05, 1), fmi2OK, "");
    EXPECT(strstr(last, "progress 100%% of") && last_status == fmi2OK, "debug message");
    STATUS(fmi2SetDebugLogging(c, 0, 0, NULL), fmi2OK, "");

    /* state: save, discard a step (stepFailed), restore, go on */
    fmi2FMUstate s = NULL;
    STATUS(fmi2GetFMUstate(c, &s), fmi2OK, "");
    fmi2Boolean yes = 1;
    STATUS(fmi2SetBoolean(c, &zero, 1, &yes), fmi2OK, "");
    STATUS(fmi2DoStep(c, 0.3, 0.1, 1), fmi2Discard, "discard requested");
    double tl = -1;
    STATUS(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &tl), fmi2OK, "");
    EXPECT(tl == 0.3, "last successful time %g", tl);
    STATUS(fmi2DoStep(c, 0.3, 0.1, 1), fmi2Error, "not allowed in state stepFailed");
    STATUS(fmi2SetFMUstate(c, s), fmi2OK, "");
    STATUS(fmi2DoStep(c, 0.3, 0.1, 1), fmi2OK, "");
    STATUS(fmi2GetReal(c, &y, 1, &x), fmi2OK, "");
    EXPECT(fabs(x - (3.0 + 0.4)) < 1e-15, "y after restore = %.17g", x);
    size_t size = 0;
    STATUS(fmi2SerializedFMUstateSize(c, s, &size), fmi2OK, "");
    fmi2Byte *bytes = malloc(size);
    STATUS(fmi2SerializeFMUstate(c, s, bytes, size), fmi2OK, "");
    STATUS(fmi2SerializeFMUstate(c, s, bytes, size - 1), fmi2Error, "too small");
    fmi2FMUstate s2 = NULL;
    STATUS(fmi2DeSerializeFMUstate(c, bytes, size - 8, &s2), fmi2Error, "bytes");
    bytes[0] ^= 1;
    STATUS(fmi2DeSerializeFMUstate(c, bytes, size, &s2), fmi2Error, "not a state of a vbi-cosim FMU");
    bytes[0] ^= 1;
    STATUS(fmi2DeSerializeFMUstate(c, bytes, size, &s2), fmi2OK, "");
    STATUS(fmi2SetFMUstate(c, s2), fmi2OK, "");
    STATUS(fmi2GetReal(c, &y, 1, &x), fmi2OK, "");
    EXPECT(fabs(x - (3.0 + 0.3)) < 1e-15, "y after deserialise = %.17g", x);
    STATUS(fmi2FreeFMUstate(c, &s2), fmi2OK, "");
    STATUS(fmi2FreeFMUstate(c, &s), fmi2OK, "");
    EXPECT(s == NULL, "FreeFMUstate did not clear the pointer");
    free(bytes);

    /* unsupported capabilities say so */
    fmi2Integer order = 1;
    STATUS(fmi2SetRealInputDerivatives(c, &u, 1, &order, &one), fmi2Error, "canInterpolateInputs = false");
    STATUS(fmi2GetRealOutputDerivatives(c, &y, 1, &order, &x), fmi2Error, "maxOutputDerivativeOrder = 0");
    STATUS(fmi2GetDirectionalDerivative(c, &y, 1, &u, 1, &one, &x), fmi2Error, "providesDirectionalDerivative = false");
    STATUS(fmi2CancelStep(c), fmi2Error, "not allowed in state stepComplete");
    fmi2Integer i = -1;
    STATUS(fmi2GetIntegerStatus(c, fmi2DoStepStatus, &i), fmi2Discard, "no Integer status");
    STATUS(fmi2Terminate(c), fmi2OK, "");
    STATUS(fmi2SetReal(c, &u, 1, &one), fmi2Error, "not allowed in state terminated");
    STATUS(fmi2Reset(c), fmi2OK, "");
    STATUS(fmi2SetupExperiment(c, 0, 0.0, 0.0, 0, 0.0), fmi2OK, "");
    STATUS(fmi2EnterInitializationMode(c), fmi2OK, "");
    STATUS(fmi2GetReal(c, &k, 1, &x), fmi2OK, "");
    EXPECT(x == 2.0, "k after reset = %g", x);
    fmi2FreeInstance(c);
    printf("%s (%d failure%s)\n", failures ? "FAILED" : "ok", failures, failures == 1 ? "" : "s");
    return failures ? 1 : 0;
}
