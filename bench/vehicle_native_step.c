/*
 * vehicle_native_step: the cost of one exchange step of a vehicle FMU, driven from C
 * through its FMI 2.0 functions (so no Python call is counted).
 *
 *   vehicle_native_step LIBRARY RESOURCE_URI GUID STEP N_STEPS REPEATS N_IN VR... N_OUT VR...
 *
 * Per exchange step, as the master does: set the N_IN Real inputs (uz, duz, dduz of every
 * contact: a scripted bridge deflection), read the N_OUT Real outputs, fmi2DoStep. The run
 * is repeated REPEATS times on fresh instances; prints one line per repeat:
 * "us_per_step <value>", and the last step's first output ("last <value>") so that the
 * work cannot be optimised away.
 *
 * Build: cc -std=c99 -O2 -I <fmi2 headers> -o vehicle_native_step vehicle_native_step.c -ldl -lm
 */
#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...)
{
    (void)env;
    (void)category;
    if (status == fmi2OK)
        return;
    va_list ap;
    va_start(ap, message);
    fprintf(stderr, "[%s %d] ", name, (int)status);
    vfprintf(stderr, message, ap);
    fprintf(stderr, "\n");
    va_end(ap);
}

static void *sym(void *lib, const char *name)
{
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "missing %s\n", name);
        exit(1);
    }
    return p;
}

#define CHECK(call)                                \
    do {                                           \
        if ((call) > fmi2Warning) {                \
            fprintf(stderr, "%s failed\n", #call); \
            return 1;                              \
        }                                          \
    } while (0)

int main(int argc, char **argv)
{
    if (argc < 9) {
        fprintf(stderr, "usage: %s LIBRARY RESOURCE_URI GUID STEP N_STEPS REPEATS N_IN VR... N_OUT VR...\n", argv[0]);
        return 2;
    }
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "%s\n", dlerror());
        return 1;
    }
    const char *uri = argv[2], *guid = argv[3];
    double h = atof(argv[4]);
    long n_steps = atol(argv[5]);
    int repeats = atoi(argv[6]);
    int a = 7, n_in = atoi(argv[a++]);
    fmi2ValueReference *vin = malloc(sizeof *vin * (size_t)(n_in + 1));
    for (int i = 0; i < n_in; i++)
        vin[i] = (fmi2ValueReference)atol(argv[a++]);
    int n_out = atoi(argv[a++]);
    fmi2ValueReference *vout = malloc(sizeof *vout * (size_t)(n_out + 1));
    for (int i = 0; i < n_out; i++)
        vout[i] = (fmi2ValueReference)atol(argv[a++]);
    double *in = calloc((size_t)n_in + 1, sizeof *in), *out = calloc((size_t)n_out + 1, sizeof *out);

    fmi2InstantiateTYPE *instantiate = (fmi2InstantiateTYPE *)sym(lib, "fmi2Instantiate");
    fmi2SetupExperimentTYPE *setup = (fmi2SetupExperimentTYPE *)sym(lib, "fmi2SetupExperiment");
    fmi2EnterInitializationModeTYPE *enter = (fmi2EnterInitializationModeTYPE *)sym(lib, "fmi2EnterInitializationMode");
    fmi2ExitInitializationModeTYPE *exit_init =
        (fmi2ExitInitializationModeTYPE *)sym(lib, "fmi2ExitInitializationMode");
    fmi2SetRealTYPE *set_real = (fmi2SetRealTYPE *)sym(lib, "fmi2SetReal");
    fmi2GetRealTYPE *get_real = (fmi2GetRealTYPE *)sym(lib, "fmi2GetReal");
    fmi2DoStepTYPE *do_step = (fmi2DoStepTYPE *)sym(lib, "fmi2DoStep");
    fmi2FreeInstanceTYPE *free_instance = (fmi2FreeInstanceTYPE *)sym(lib, "fmi2FreeInstance");
    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};

    for (int rep = 0; rep < repeats; rep++) {
        fmi2Component c = instantiate("bench", fmi2CoSimulation, guid, uri, &cb, fmi2False, fmi2False);
        if (!c)
            return 1;
        CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(enter(c));
        CHECK(exit_init(c));
        struct timespec t0, t1;
        clock_gettime(CLOCK_MONOTONIC, &t0);
        for (long n = 0; n < n_steps; n++) {
            double t = (double)n * h, e = exp(-0.4 * t);
            for (int i = 0; i + 2 < n_in; i += 3) { /* uz, duz, dduz of one contact */
                double w = 2 * 3.141592653589793 * (2.0 + 0.05 * i), s = sin(w * t), co = cos(w * t);
                in[i] = -1.5e-3 * e * s;
                in[i + 1] = -1.5e-3 * e * (w * co - 0.4 * s);
                in[i + 2] = -1.5e-3 * e * ((0.16 - w * w) * s - 0.8 * w * co);
            }
            CHECK(set_real(c, vin, (size_t)n_in, in));
            CHECK(get_real(c, vout, (size_t)n_out, out));
            CHECK(do_step(c, t, h, fmi2True));
        }
        clock_gettime(CLOCK_MONOTONIC, &t1);
        double us =
            ((double)(t1.tv_sec - t0.tv_sec) * 1e6 + (double)(t1.tv_nsec - t0.tv_nsec) * 1e-3) / (double)n_steps;
        printf("us_per_step %.4f\n", us);
        free_instance(c);
    }
    printf("last %.17g\n", out[0]);
    free(in);
    free(out);
    free(vin);
    free(vout);
    dlclose(lib);
    return 0;
}
