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
#define _XOPEN_SOURCE 700
#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <time.h>

#include "../tests/native/host_common.h" /* file, XML and dlopen helpers shared by the C hosts */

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
    HostFmu fmu;
    if (!host_load(&fmu, argv[1], "vehicle_native_step", 0))
        return 1;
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

    fmi2CallbackFunctions cb = {host_logger, calloc, free, NULL, NULL};

    for (int rep = 0; rep < repeats; rep++) {
        fmi2Component c = fmu.instantiate("bench", fmi2CoSimulation, guid, uri, &cb, fmi2False, fmi2False);
        if (!c)
            return 1;
        CHECK(fmu.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0));
        CHECK(fmu.enter(c));
        CHECK(fmu.exit_init(c));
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
            CHECK(fmu.set_real(c, vin, (size_t)n_in, in));
            CHECK(fmu.get_real(c, vout, (size_t)n_out, out));
            CHECK(fmu.do_step(c, t, h, fmi2True));
        }
        clock_gettime(CLOCK_MONOTONIC, &t1);
        double us =
            ((double)(t1.tv_sec - t0.tv_sec) * 1e6 + (double)(t1.tv_nsec - t0.tv_nsec) * 1e-3) / (double)n_steps;
        printf("us_per_step %.4f\n", us);
        fmu.free_instance(c);
    }
    printf("last %.17g\n", out[0]);
    free(in);
    free(out);
    free(vin);
    free(vout);
    host_unload(&fmu);
    return 0;
}
