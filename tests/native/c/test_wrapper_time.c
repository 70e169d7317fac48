/*
 * Unit test of the FMI 2.0 wrapper's time check (vbi_common/native/fmi2/fmi2Functions.c)
 * with the toy model (toy_model.c): fmi2DoStep refuses a currentCommunicationPoint that
 * is not the instance's time (the startTime, then the end of each successful step) with
 * fmi2Error and a message naming both times, changes nothing when it does, accepts
 * round-off (masters that form t0 + n H or integer nanoseconds), and follows the time
 * of fmi2SetFMUstate (also from serialised bytes into another instance), of a
 * discarded step and of fmi2Reset. Exit status 0 when every check holds.
 */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

static int failures = 0;
static char last[2048];

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env;
    (void)name;
    (void)status;
    (void)category;
    snprintf(last, sizeof last, "%s", message);
}

#include "test_expect.h"

static const fmi2ValueReference U = 0, Y = 1, DISCARD = 0;

static double y_of(fmi2Component c)
{
    double y = NAN;
    STATUS(fmi2GetReal(c, &Y, 1, &y), fmi2OK, "");
    return y;
}

static double last_time(fmi2Component c)
{
    double t = NAN;
    STATUS(fmi2GetRealStatus(c, fmi2LastSuccessfulTime, &t), fmi2OK, "");
    return t;
}

static fmi2Component started(const fmi2CallbackFunctions *cb, const char *name, double t0)
{
    fmi2Component c = fmi2Instantiate(name, fmi2CoSimulation, "{toy}", "file:///tmp", cb, 0, 0);
    EXPECT(c != NULL, "instantiate %s", name);
    if (!c)
        exit(1);
    double g = 1.0, u = 1.0;
    fmi2ValueReference G = 3;
    STATUS(fmi2SetupExperiment(c, 0, 0.0, t0, 0, 0.0), fmi2OK, "");
    STATUS(fmi2EnterInitializationMode(c), fmi2OK, "");
    STATUS(fmi2SetReal(c, &G, 1, &g), fmi2OK, ""); /* y = 2 u + T: T the time stepped */
    STATUS(fmi2SetReal(c, &U, 1, &u), fmi2OK, "");
    STATUS(fmi2ExitInitializationMode(c), fmi2OK, "");
    return c;
}

int main(void)
{
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};

    /* the first step starts at startTime */
    fmi2Component c = started(&cb, "a", 0.5);
    STATUS(fmi2DoStep(c, 0.0, 0.1, 1), fmi2Error, "currentCommunicationPoint = 0, but the FMU is at t = 0.5 ");
    STATUS(fmi2DoStep(c, 1e-300, 0.1, 1), fmi2Error, "but the FMU is at t = 0.5 ");
    STATUS(fmi2DoStep(c, 0.5 * (1.0 + 1e-12), 0.1, 1), fmi2Error, "but the FMU is at t = 0.5 ");
    /* refused: nothing changed, still stepComplete at 0.5 */
    EXPECT(last_time(c) == 0.5 && y_of(c) == 2.0, "refused step changed the instance");
    STATUS(fmi2DoStep(c, 0.5, 0.1, 1), fmi2OK, "");
    EXPECT(fabs(y_of(c) - 2.1) < 1e-15, "y = %.17g after one step", y_of(c));

    /* the same step twice, a skipped step, a step back: refused, naming both times */
    STATUS(fmi2DoStep(c, 0.5, 0.1, 1), fmi2Error,
           "currentCommunicationPoint = 0.5, but the FMU is at t = 0.59999999999999998 ");
    STATUS(fmi2DoStep(c, 0.7, 0.1, 1), fmi2Error,
           "currentCommunicationPoint = 0.69999999999999996, but the FMU "
           "is at t = 0.59999999999999998");
    STATUS(fmi2DoStep(c, 0.6 - 1e-9, 0.1, 1), fmi2Error, "but the FMU is at t = 0.59999999999999998");
    STATUS(fmi2DoStep(c, 0.6 + 1e-12, 0.1, 1), fmi2Error, "but the FMU is at t = 0.59999999999999998");
    /* round-off is not an error: a few ulps either side */
    double t = last_time(c);
    STATUS(fmi2DoStep(c, nextafter(nextafter(t, 1.0), 1.0), 0.1, 1), fmi2OK, "");
    t = last_time(c);
    STATUS(fmi2DoStep(c, nextafter(nextafter(t, 0.0), 0.0), 0.1, 1), fmi2OK, "");

    /* a master that forms t0 + n H (not accumulated) for many steps: every step accepted */
    fmi2Component m = started(&cb, "master", 0.0);
    const double H = 1e-3;
    int refused = 0;
    for (int n = 0; n < 20000; n++)
        if (fmi2DoStep(m, 0.0 + (double)n * H, H, 1) != fmi2OK)
            refused++;
    EXPECT(refused == 0, "%d of the t0 + n H steps refused", refused);
    /* libcosim style: integer nanoseconds, converted to seconds */
    fmi2Component ns = started(&cb, "nanoseconds", 0.0);
    const int64_t dt_ns = 333333; /* 1/3 ms, not a binary fraction */
    refused = 0;
    for (int64_t n = 0; n < 20000; n++)
        if (fmi2DoStep(ns, (double)(n * dt_ns) * 1e-9, (double)dt_ns * 1e-9, 1) != fmi2OK)
            refused++;
    EXPECT(refused == 0, "%d of the nanosecond steps refused", refused);
    fmi2FreeInstance(ns);
    fmi2FreeInstance(m);

    /* rollback: the saved state carries its time */
    fmi2FMUstate s = NULL;
    t = last_time(c);
    STATUS(fmi2GetFMUstate(c, &s), fmi2OK, "");
    double y_saved = y_of(c);
    STATUS(fmi2DoStep(c, t, 0.1, 1), fmi2OK, "");
    STATUS(fmi2DoStep(c, t + 0.1, 0.05, 1), fmi2OK, "");
    STATUS(fmi2SetFMUstate(c, s), fmi2OK, "");
    EXPECT(last_time(c) == t && y_of(c) == y_saved, "SetFMUstate did not restore the time %.17g", t);
    STATUS(fmi2DoStep(c, t + 0.1 + 0.05, 0.1, 1), fmi2Error, "but the FMU is at t = ");
    STATUS(fmi2DoStep(c, t, 0.02, 1), fmi2OK, "");
    EXPECT(fabs(y_of(c) - (y_saved + 0.02)) < 1e-14, "re-step after rollback: y = %.17g", y_of(c));

    /* serialised into another instance started elsewhere: it takes the state's time */
    size_t size = 0;
    STATUS(fmi2SerializedFMUstateSize(c, s, &size), fmi2OK, "");
    fmi2Byte *bytes = malloc(size);
    STATUS(fmi2SerializeFMUstate(c, s, bytes, size), fmi2OK, "");
    fmi2Component b = started(&cb, "b", 3.0);
    fmi2FMUstate s2 = NULL;
    STATUS(fmi2DeSerializeFMUstate(b, bytes, size, &s2), fmi2OK, "");
    EXPECT(last_time(b) == 3.0, "DeSerializeFMUstate alone changed the time");
    STATUS(fmi2SetFMUstate(b, s2), fmi2OK, "");
    STATUS(fmi2DoStep(b, 3.0, 0.1, 1), fmi2Error, "currentCommunicationPoint = 3, but the FMU is at t = ");
    STATUS(fmi2DoStep(b, t, 0.02, 1), fmi2OK, "");
    EXPECT(fabs(y_of(b) - (y_saved + 0.02)) < 1e-14, "deserialised re-step: y = %.17g", y_of(b));
    STATUS(fmi2FreeFMUstate(b, &s2), fmi2OK, "");
    free(bytes);
    fmi2FreeInstance(b);

    /* a discarded step leaves the time where it was; restore and retry from there */
    t = last_time(c);
    STATUS(fmi2GetFMUstate(c, &s), fmi2OK, "");
    fmi2Boolean yes = 1, no = 0;
    STATUS(fmi2SetBoolean(c, &DISCARD, 1, &yes), fmi2OK, "");
    STATUS(fmi2DoStep(c, t, 0.1, 1), fmi2Discard, "discard requested");
    EXPECT(last_time(c) == t, "last successful time %.17g after the discard, expected %.17g", last_time(c), t);
    STATUS(fmi2SetFMUstate(c, s), fmi2OK, "");
    STATUS(fmi2SetBoolean(c, &DISCARD, 1, &no), fmi2OK, "");
    STATUS(fmi2DoStep(c, t + 0.1, 0.1, 1), fmi2Error, "but the FMU is at t = ");
    STATUS(fmi2DoStep(c, t, 0.1, 1), fmi2OK, "");
    STATUS(fmi2FreeFMUstate(c, &s), fmi2OK, "");

    /* fmi2Reset: the time of the new experiment (and 0 without fmi2SetupExperiment) */
    t = last_time(c);
    STATUS(fmi2Reset(c), fmi2OK, "");
    STATUS(fmi2SetupExperiment(c, 0, 0.0, 2.0, 0, 0.0), fmi2OK, "");
    STATUS(fmi2EnterInitializationMode(c), fmi2OK, "");
    STATUS(fmi2ExitInitializationMode(c), fmi2OK, "");
    STATUS(fmi2DoStep(c, t, 0.1, 1), fmi2Error, "but the FMU is at t = 2 ");
    STATUS(fmi2DoStep(c, 2.0, 0.1, 1), fmi2OK, "");
    STATUS(fmi2Reset(c), fmi2OK, "");
    STATUS(fmi2EnterInitializationMode(c), fmi2OK, "");
    STATUS(fmi2ExitInitializationMode(c), fmi2OK, "");
    STATUS(fmi2DoStep(c, 2.1, 0.1, 1), fmi2Error, "but the FMU is at t = 0 ");
    STATUS(fmi2DoStep(c, 0.0, 0.1, 1), fmi2OK, "");
    STATUS(fmi2Terminate(c), fmi2OK, "");
    fmi2FreeInstance(c);

    printf("%s (%d failures)\n", failures ? "FAILED" : "ok", failures);
    return failures ? 1 : 0;
}
