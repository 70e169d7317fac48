/*
 * vbi_host: a minimal FMI 2.0 co-simulation host in C, for running a vbi-cosim
 * FMU (or any FMI 2.0 CS FMU with Real inputs and outputs) outside Python tools.
 *
 *   vbi_host FMU_DIR STEP N_STEPS [NAME=A | NAME=A+B*t ...] [OUTPUT_NAME ...]
 *
 * FMU_DIR is the unzipped FMU (modelDescription.xml, binaries/linux64, resources).
 * Each NAME=... argument sets a Real input before every step, to the constant A or
 * to A + B t; every other argument names a Real variable to print. The loop is
 *
 *   for n = 0 .. N_STEPS:  t = n STEP;  set inputs at t;  print t and the outputs;
 *                          if n < N_STEPS: fmi2DoStep(t, STEP)
 *
 * so row n holds the outputs at t_n with the inputs of t_n. Output: CSV on stdout,
 * header "time,NAME,...", values printed with 17 significant digits.
 * Exit status: 0 success, 1 an FMI call failed (named on stderr), 2 bad usage.
 *
 * A pythonfmu FMU needs the Python runtime's symbols in the process: preload
 * libpython (see docs/fmu_guide.md), e.g.
 *   LD_PRELOAD=/path/to/libpython3.11.so ./vbi_host VbiBridge 0.001 1000 ...
 *
 * Build: cc -std=c99 -O2 -I fmi2 -o vbi_host vbi_host.c -ldl (tests/native/host_common.h is found
 * by its path relative to this file). The fmi2*.h headers are the FMI 2.0.1 standard headers
 * (2-clause BSD, Modelica Association Project FMI).
 */
#define _XOPEN_SOURCE 700
#include <limits.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "../../native/host_common.h" /* file, XML and dlopen helpers shared by the C hosts */

#define MAX_VARS 256

typedef struct {
    const char *name;
    fmi2ValueReference vr;
    double a, b; /* input value a + b t */
} Var;

#define CHECK(call, what)                                                                         \
    do {                                                                                          \
        fmi2Status st_ = (call);                                                                  \
        if (st_ > fmi2Warning) {                                                                  \
            fprintf(stderr, "vbi_host: %s returned status %d at t = %.17g\n", what, (int)st_, t); \
            return 1;                                                                             \
        }                                                                                         \
    } while (0)

int main(int argc, char **argv)
{
    if (argc < 4) {
        fprintf(stderr, "usage: %s FMU_DIR STEP N_STEPS [NAME=A | NAME=A+B*t ...] [OUTPUT_NAME ...]\n", argv[0]);
        return 2;
    }
    char dir[PATH_MAX];
    if (!realpath(argv[1], dir)) {
        fprintf(stderr, "vbi_host: no such folder %s\n", argv[1]);
        return 2;
    }
    char *end;
    double h = strtod(argv[2], &end);
    if (*end || !(h > 0)) {
        fprintf(stderr, "vbi_host: STEP must be a positive number, got %s\n", argv[2]);
        return 2;
    }
    long n_steps = strtol(argv[3], &end, 10);
    if (*end || n_steps < 0) {
        fprintf(stderr, "vbi_host: N_STEPS must be a whole number >= 0, got %s\n", argv[3]);
        return 2;
    }

    char path[PATH_MAX + 512];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    char *xml = host_read_file(path);
    if (!xml) {
        fprintf(stderr, "vbi_host: cannot read %s\n", path);
        return 2;
    }
    char identifier[256], guid[256];
    if (!host_identity(xml, identifier, sizeof identifier, guid, sizeof guid)) {
        fprintf(stderr, "vbi_host: %s has no CoSimulation modelIdentifier or no guid\n", path);
        return 2;
    }

    Var inputs[MAX_VARS], outputs[MAX_VARS];
    int n_in = 0, n_out = 0;
    for (int i = 4; i < argc; i++) {
        char *arg = strdup(argv[i]), *eq = strchr(arg, '=');
        if (eq)
            *eq = '\0';
        long vr = host_value_reference(xml, arg);
        if (vr < 0) {
            fprintf(stderr, "vbi_host: the FMU has no variable %s\n", arg);
            return 2;
        }
        if (n_in >= MAX_VARS || n_out >= MAX_VARS) {
            fprintf(stderr, "vbi_host: too many variables\n");
            return 2;
        }
        if (eq) {
            Var *v = &inputs[n_in++];
            v->name = arg;
            v->vr = (fmi2ValueReference)vr;
            v->a = strtod(eq + 1, &end);
            v->b = 0.0;
            if (*end) {
                v->b = strtod(end, &end);
                if (strcmp(end, "*t") != 0) {
                    fprintf(stderr, "vbi_host: expected NAME=A or NAME=A+B*t, got %s\n", argv[i]);
                    return 2;
                }
            }
        } else {
            outputs[n_out].name = arg;
            outputs[n_out++].vr = (fmi2ValueReference)vr;
        }
    }

    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, identifier);
    HostFmu fmu;
    if (!host_load(&fmu, path, "vbi_host", 0))
        return 1;

    char resources[PATH_MAX + 32];
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    fmi2CallbackFunctions callbacks = {host_logger, calloc, free, NULL, NULL};
    fmi2Component c = fmu.instantiate("vbi_host", fmi2CoSimulation, guid, resources, &callbacks, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "vbi_host: fmi2Instantiate failed (resources %s)\n", resources);
        return 1;
    }

    double t = 0.0;
    CHECK(fmu.setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
    CHECK(fmu.enter(c), "fmi2EnterInitializationMode");
    CHECK(fmu.exit_init(c), "fmi2ExitInitializationMode");

    printf("time");
    for (int j = 0; j < n_out; j++)
        printf(",%s", outputs[j].name);
    printf("\n");
    fmi2ValueReference in_vr[MAX_VARS], out_vr[MAX_VARS];
    fmi2Real in_val[MAX_VARS], out_val[MAX_VARS];
    for (int j = 0; j < n_in; j++)
        in_vr[j] = inputs[j].vr;
    for (int j = 0; j < n_out; j++)
        out_vr[j] = outputs[j].vr;
    for (long n = 0; n <= n_steps; n++) {
        t = n * h; /* t_n = n h, never accumulated */
        for (int j = 0; j < n_in; j++)
            in_val[j] = inputs[j].a + inputs[j].b * t;
        if (n_in)
            CHECK(fmu.set_real(c, in_vr, (size_t)n_in, in_val), "fmi2SetReal");
        if (n_out)
            CHECK(fmu.get_real(c, out_vr, (size_t)n_out, out_val), "fmi2GetReal");
        printf("%.17g", t);
        for (int j = 0; j < n_out; j++)
            printf(",%.17g", out_val[j]);
        printf("\n");
        if (n < n_steps)
            CHECK(fmu.do_step(c, t, h, fmi2True), "fmi2DoStep");
    }
    CHECK(fmu.terminate(c), "fmi2Terminate");
    fmu.free_instance(c);
    host_unload(&fmu);
    fflush(stdout);
    free(xml);
    return 0;
}
