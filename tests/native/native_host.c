/*
 * native_host: an FMI 2.0 co-simulation host in C for the native FMUs' tests
 * (extends tests/interop/c_host/vbi_host.c). Needs no environment variables.
 *
 *   native_host [--threads K] [--state] [--reset] FMU_DIR STEP N_STEPS
 *               [NAME=A | NAME=A+B*t ...] [OUTPUT_NAME ...]
 *
 * The loop of vbi_host: for n = 0 .. N_STEPS: t = n STEP; set inputs at t; read the
 * outputs; if n < N_STEPS: fmi2DoStep(t, STEP). CSV (time, outputs, 17 digits) of the
 * first instance on stdout.
 *
 *   --threads K  K instances, each in its own thread, run the loop at the same time;
 *                their outputs must be bit-identical (exit 3 if not).
 *   --state      at step N_STEPS / 2 each instance saves and serialises its state; at
 *                the end it deserialises it, restores it and runs the second half again,
 *                which must give bit-identical outputs (exit 3 if not).
 *   --reset      after fmi2Terminate, fmi2Reset and the whole run again on the same
 *                instance: bit-identical (exit 3 if not).
 * Exit status: 0 success, 1 an FMI call failed (named on stderr), 2 bad usage,
 * 3 a bit-identity check failed. Everything allocated is freed (for valgrind).
 *
 * Build: cc -std=c99 -O2 -I vbi_common/native/fmi2 -o native_host native_host.c -ldl -lpthread -lm
 */
#define _XOPEN_SOURCE 700
#include <limits.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "host_common.h"

#define MAX_VARS 512
#define MAX_THREADS 16

typedef struct {
    char *name;
    fmi2ValueReference vr;
    double a, b; /* input value a + b t */
} Var;

typedef HostFmu Api;

typedef struct {
    const Api *api;
    const char *guid, *resources;
    double h;
    long n_steps;
    int n_in, n_out, state, reset;
    const Var *inputs, *outputs;
    double *result;  /* (n_steps + 1) x n_out */
    double *scratch; /* (n_steps + 1) x n_out */
    int status;      /* 0 ok, 1 FMI failure, 3 mismatch */
    char name[32];
} Job;

#define CHECK(call, what)                                                                           \
    do {                                                                                            \
        fmi2Status st_ = (call);                                                                    \
        if (st_ > fmi2Warning) {                                                                    \
            fprintf(stderr, "native_host: %s: %s returned status %d\n", job->name, what, (int)st_); \
            return 1;                                                                               \
        }                                                                                           \
    } while (0)

/* Steps n0 .. n_steps of the loop, outputs into rows n0 .. n_steps of out. */
static int run_loop(Job *job, fmi2Component c, long n0, double *out, fmi2FMUstate *saved, long save_at)
{
    const Api *api = job->api;
    fmi2ValueReference in_vr[MAX_VARS], out_vr[MAX_VARS];
    fmi2Real in_val[MAX_VARS];
    for (int j = 0; j < job->n_in; j++)
        in_vr[j] = job->inputs[j].vr;
    for (int j = 0; j < job->n_out; j++)
        out_vr[j] = job->outputs[j].vr;
    for (long n = n0; n <= job->n_steps; n++) {
        double t = n * job->h; /* t_n = n h, never accumulated */
        if (saved && n == save_at)
            CHECK(api->get_state(c, saved), "fmi2GetFMUstate");
        for (int j = 0; j < job->n_in; j++)
            in_val[j] = job->inputs[j].a + job->inputs[j].b * t;
        if (job->n_in)
            CHECK(api->set_real(c, in_vr, (size_t)job->n_in, in_val), "fmi2SetReal");
        if (job->n_out)
            CHECK(api->get_real(c, out_vr, (size_t)job->n_out, out + n * job->n_out), "fmi2GetReal");
        if (n < job->n_steps)
            CHECK(api->do_step(c, t, job->h, fmi2True), "fmi2DoStep");
    }
    return 0;
}

static int initialise(Job *job, fmi2Component c)
{
    CHECK(job->api->setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment");
    CHECK(job->api->enter(c), "fmi2EnterInitializationMode");
    CHECK(job->api->exit_init(c), "fmi2ExitInitializationMode");
    return 0;
}

static int same(const double *a, const double *b, size_t n)
{
    return memcmp(a, b, n * sizeof *a) == 0;
}

static int run_job(Job *job)
{
    const Api *api = job->api;
    fmi2CallbackFunctions callbacks = {host_logger, calloc, free, NULL, NULL};
    fmi2Component c =
        api->instantiate(job->name, fmi2CoSimulation, job->guid, job->resources, &callbacks, fmi2False, fmi2False);
    if (!c) {
        fprintf(stderr, "native_host: %s: fmi2Instantiate failed (resources %s)\n", job->name, job->resources);
        return 1;
    }
    const size_t rows = (size_t)job->n_steps + 1, cells = rows * (size_t)job->n_out;
    fmi2FMUstate saved = NULL, restored = NULL;
    fmi2Byte *bytes = NULL;
    const long half = job->n_steps / 2;
    int rc = initialise(job, c);
    if (!rc)
        rc = run_loop(job, c, 0, job->result, job->state ? &saved : NULL, half);
    if (!rc && job->state) {
        size_t size = 0;
        if (api->state_size(c, saved, &size) > fmi2Warning || !(bytes = malloc(size)) ||
            api->serialize(c, saved, bytes, size) > fmi2Warning ||
            api->deserialize(c, bytes, size, &restored) > fmi2Warning || api->set_state(c, restored) > fmi2Warning) {
            fprintf(stderr, "native_host: %s: saving or restoring the FMU state failed\n", job->name);
            rc = 1;
        }
        if (!rc)
            rc = run_loop(job, c, half, job->scratch, NULL, -1);
        if (!rc && !same(job->result + half * job->n_out, job->scratch + half * job->n_out,
                         (rows - (size_t)half) * (size_t)job->n_out)) {
            fprintf(stderr, "native_host: %s: the run from the restored state differs\n", job->name);
            rc = 3;
        }
        api->free_state(c, &saved);
        api->free_state(c, &restored);
        free(bytes);
    }
    if (!rc && api->terminate(c) > fmi2Warning)
        rc = 1;
    if (!rc && job->reset) {
        if (api->reset(c) > fmi2Warning)
            rc = 1;
        if (!rc)
            rc = initialise(job, c);
        if (!rc)
            rc = run_loop(job, c, 0, job->scratch, NULL, -1);
        if (!rc && !same(job->result, job->scratch, cells)) {
            fprintf(stderr, "native_host: %s: the run after fmi2Reset differs\n", job->name);
            rc = 3;
        }
        if (!rc && api->terminate(c) > fmi2Warning)
            rc = 1;
    }
    api->free_instance(c);
    return rc;
}

static void *thread_main(void *arg)
{
    Job *job = arg;
    job->status = run_job(job);
    return NULL;
}

int main(int argc, char **argv)
{
    int threads = 1, state = 0, reset = 0, a = 1;
    for (; a < argc && strncmp(argv[a], "--", 2) == 0; a++) {
        if (strcmp(argv[a], "--threads") == 0 && a + 1 < argc)
            threads = atoi(argv[++a]);
        else if (strcmp(argv[a], "--state") == 0)
            state = 1;
        else if (strcmp(argv[a], "--reset") == 0)
            reset = 1;
        else
            break;
    }
    if (argc - a < 3 || threads < 1 || threads > MAX_THREADS) {
        fprintf(stderr,
                "usage: %s [--threads K] [--state] [--reset] FMU_DIR STEP N_STEPS [NAME=A | NAME=A+B*t ...] "
                "[OUTPUT_NAME ...]\n",
                argv[0]);
        return 2;
    }
    char dir[PATH_MAX];
    if (!realpath(argv[a], dir)) {
        fprintf(stderr, "native_host: no such folder %s\n", argv[a]);
        return 2;
    }
    char *end;
    double h = strtod(argv[a + 1], &end);
    if (*end || !(h > 0)) {
        fprintf(stderr, "native_host: STEP must be a positive number, got %s\n", argv[a + 1]);
        return 2;
    }
    long n_steps = strtol(argv[a + 2], &end, 10);
    if (*end || n_steps < 0) {
        fprintf(stderr, "native_host: N_STEPS must be a whole number >= 0, got %s\n", argv[a + 2]);
        return 2;
    }
    char path[PATH_MAX + 512];
    snprintf(path, sizeof path, "%s/modelDescription.xml", dir);
    char *xml = host_read_file(path);
    if (!xml) {
        fprintf(stderr, "native_host: cannot read %s\n", path);
        return 2;
    }
    int rc = 0;
    char identifier[256], guid[256];
    Var inputs[MAX_VARS], outputs[MAX_VARS];
    int n_in = 0, n_out = 0;
    Api api = {0};
    double *buffers[2 * MAX_THREADS] = {NULL};
    if (!host_identity(xml, identifier, sizeof identifier, guid, sizeof guid)) {
        fprintf(stderr, "native_host: %s has no CoSimulation modelIdentifier or no guid\n", path);
        rc = 2;
        goto done;
    }
    for (int i = a + 3; i < argc; i++) {
        char *arg = strdup(argv[i]), *eq = strchr(arg, '=');
        if (eq)
            *eq = '\0';
        long vr = host_value_reference(xml, arg);
        if (vr < 0 || n_in >= MAX_VARS || n_out >= MAX_VARS) {
            fprintf(stderr, "native_host: %s %s\n", vr < 0 ? "the FMU has no variable" : "too many variables:", arg);
            free(arg);
            rc = 2;
            goto done;
        }
        Var *v = eq ? &inputs[n_in++] : &outputs[n_out++];
        v->name = arg;
        v->vr = (fmi2ValueReference)vr;
        v->a = v->b = 0.0;
        if (eq) {
            v->a = strtod(eq + 1, &end);
            if (*end) {
                v->b = strtod(end, &end);
                if (strcmp(end, "*t") != 0) {
                    fprintf(stderr, "native_host: expected NAME=A or NAME=A+B*t, got %s\n", argv[i]);
                    rc = 2;
                    goto done;
                }
            }
        }
    }
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, identifier);
    if (!host_load(&api, path, "native_host", 1)) {
        rc = 1;
        goto done;
    }
    char resources[PATH_MAX + 32];
    snprintf(resources, sizeof resources, "file://%s/resources", dir);
    const size_t cells = (size_t)(n_steps + 1) * (size_t)(n_out ? n_out : 1);
    Job jobs[MAX_THREADS];
    pthread_t tid[MAX_THREADS];
    for (int k = 0; k < threads; k++) {
        buffers[2 * k] = calloc(cells, sizeof(double));
        buffers[2 * k + 1] = calloc(cells, sizeof(double));
        if (!buffers[2 * k] || !buffers[2 * k + 1]) {
            rc = 1;
            goto done;
        }
        jobs[k] = (Job){&api,    guid,           resources,          h, n_steps, n_in, n_out, state, reset, inputs,
                        outputs, buffers[2 * k], buffers[2 * k + 1], 0, ""};
        snprintf(jobs[k].name, sizeof jobs[k].name, "host%d", k);
    }
    if (threads == 1) {
        jobs[0].status = run_job(&jobs[0]);
    } else {
        for (int k = 0; k < threads; k++)
            if (pthread_create(&tid[k], NULL, thread_main, &jobs[k]) != 0) {
                fprintf(stderr, "native_host: cannot start thread %d\n", k);
                rc = 1;
                threads = k;
                break;
            }
        for (int k = 0; k < threads; k++)
            pthread_join(tid[k], NULL);
    }
    for (int k = 0; k < threads; k++) {
        if (jobs[k].status > rc)
            rc = jobs[k].status;
        if (!jobs[k].status && !same(jobs[k].result, jobs[0].result, cells)) {
            fprintf(stderr, "native_host: instance %d differs from instance 0\n", k);
            rc = 3;
        }
    }
    if (rc == 0) {
        printf("time");
        for (int j = 0; j < n_out; j++)
            printf(",%s", outputs[j].name);
        printf("\n");
        for (long n = 0; n <= n_steps; n++) {
            printf("%.17g", n * h);
            for (int j = 0; j < n_out; j++)
                printf(",%.17g", jobs[0].result[n * n_out + j]);
            printf("\n");
        }
    }
done:
    for (int k = 0; k < 2 * MAX_THREADS; k++)
        free(buffers[k]);
    for (int j = 0; j < n_in; j++)
        free(inputs[j].name);
    for (int j = 0; j < n_out; j++)
        free(outputs[j].name);
    host_unload(&api);
    free(xml);
    fflush(stdout);
    return rc;
}
