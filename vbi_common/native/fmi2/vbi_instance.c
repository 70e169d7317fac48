/*
 * vbi_instance.c - services of the FMI 2.0 wrapper to itself and to models:
 * memory from the host's allocator, messages through the host's logger, state
 * names, resource URIs. No global mutable state.
 */
#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "vbi_instance.h"

static const char *const TYPE_NAMES[VBI_N_TYPES] = {"Real", "Integer", "Boolean", "String"};

void *vbi_calloc(const VbiEnv *env, size_t count, size_t size)
{
    if (!env)
        return NULL;
    if (count == 0 || size == 0)
        count = size = 1;
    if (count > (size_t)-1 / size) {
        vbi_log(env, VBI_ERROR, "cannot allocate %zu x %zu bytes (the size overflows)", count, size);
        return NULL;
    }
    void *p = env->callbacks.allocateMemory(count, size);
    if (!p) {
        vbi_log(env, VBI_ERROR, "out of memory (%zu x %zu bytes)", count, size);
        return NULL;
    }
    /* FMI 2.0 asks allocateMemory for zeroed memory (calloc semantics); do not rely on it. */
    memset(p, 0, count * size);
    return p;
}

void vbi_free(const VbiEnv *env, void *p)
{
    if (env && p)
        env->callbacks.freeMemory(p);
}

const char *vbi_instance_name(const VbiEnv *env)
{
    return env && env->instance_name ? env->instance_name : "";
}

static unsigned int category_of(VbiStatus status)
{
    switch (status) {
    case VBI_OK:
        return VBI_LOG_ALL;
    case VBI_WARNING:
        return VBI_LOG_WARNING;
    case VBI_DISCARD:
        return VBI_LOG_DISCARD;
    default:
        return VBI_LOG_ERROR;
    }
}

static const char *category_name(VbiStatus status)
{
    switch (status) {
    case VBI_OK:
        return "logAll";
    case VBI_WARNING:
        return "logStatusWarning";
    case VBI_DISCARD:
        return "logStatusDiscard";
    default:
        return "logStatusError";
    }
}

/* Errors and discards are always reported; warnings unless logging is on with a
 * category list without logStatusWarning; debug messages only when logging is on. */
static int wanted(const VbiEnv *env, VbiStatus status)
{
    unsigned int cat = category_of(status);
    if (status >= VBI_DISCARD)
        return 1;
    if (!env->logging_on)
        return status == VBI_WARNING;
    return (env->categories & cat) != 0;
}

void vbi_log(const VbiEnv *env, VbiStatus status, const char *format, ...)
{
    if (!env || !format || !(env->callbacks.logger || env->emit) || !env->message || !env->escaped)
        return;
    if (!wanted(env, status))
        return;
    int used = 0;
    if (env->function)
        used = snprintf(env->message, VBI_MESSAGE_SIZE, "%s: ", env->function);
    if (used < 0 || used >= VBI_MESSAGE_SIZE)
        used = 0;
    va_list args;
    va_start(args, format);
    vsnprintf(env->message + used, VBI_MESSAGE_SIZE - (size_t)used, format, args);
    va_end(args);
    if (env->emit) {
        env->emit(env, status, category_name(status), env->message);
        return;
    }
    /* The logger's message is a printf format (FMI 2.0): double every '%'. */
    size_t j = 0;
    for (const char *p = env->message; *p && j + 2 < 2 * VBI_MESSAGE_SIZE; p++) {
        env->escaped[j++] = *p;
        if (*p == '%')
            env->escaped[j++] = '%';
    }
    env->escaped[j] = '\0';
    env->callbacks.logger(env->callbacks.componentEnvironment, vbi_instance_name(env), (fmi2Status)status,
                          category_name(status), env->escaped);
}

static const char *const STATE_NAMES[VBI_N_MACHINE_STATES] = {
    "startAndEnd", "instantiated", "initializationMode", "stepComplete", "stepInProgress",
    "stepFailed",  "stepCanceled", "terminated",         "error",        "fatal"};

const char *vbi_state_name(unsigned int state)
{
    for (int i = 0; i < VBI_N_MACHINE_STATES; i++)
        if (state == (1u << i))
            return STATE_NAMES[i];
    return "unknown";
}

void vbi_state_list(unsigned int mask, char *buf, size_t size)
{
    if (!buf || size == 0)
        return;
    buf[0] = '\0';
    size_t used = 0;
    for (int i = 0; i < VBI_N_MACHINE_STATES; i++) {
        if (!(mask & (1u << i)))
            continue;
        int n = snprintf(buf + used, size - used, "%s%s", used ? ", " : "", STATE_NAMES[i]);
        if (n < 0 || (size_t)n >= size - used)
            return;
        used += (size_t)n;
    }
}

uint64_t vbi_hash(const char *text)
{
    uint64_t h = UINT64_C(14695981039346656037);
    for (const unsigned char *p = (const unsigned char *)text; p && *p; p++) {
        h ^= *p;
        h *= UINT64_C(1099511628211);
    }
    return h;
}

char *vbi_strdup(const VbiEnv *env, const char *text)
{
    size_t n = strlen(text);
    char *copy = vbi_calloc(env, n + 1, 1);
    if (copy)
        memcpy(copy, text, n + 1);
    return copy;
}

static int hex_value(char c)
{
    if (c >= '0' && c <= '9')
        return c - '0';
    if (c >= 'a' && c <= 'f')
        return c - 'a' + 10;
    if (c >= 'A' && c <= 'F')
        return c - 'A' + 10;
    return -1;
}

/* The part of a file URI after "file:" that names the path: "///C:/x" and "//localhost/x" -> "/C:/x",
 * "/x"; "//server/share" -> "//server/share" on Windows (a UNC path), refused elsewhere. NULL after a
 * message if the location is no local file URI; plain paths (no scheme) are taken as they are. */
static const char *uri_path_part(const VbiEnv *env, const char *location, int windows)
{
    const char *p = location;
    if (strncmp(p, "file:", 5) != 0) {
        if (strstr(p, "://")) {
            vbi_log(env, VBI_ERROR, "the resource location %s is not a file URI (file:///path/to/resources)", location);
            return NULL;
        }
        return p;
    }
    p += 5;
    if (strncmp(p, "//", 2) != 0)
        return p; /* file:/dir, file:/C:/dir */
    if (strncmp(p + 2, "localhost/", 10) == 0)
        return p + 11;
    if (p[2] == '/')
        return p + 2;
    if (windows && p[2] != '\0')
        return p; /* file://server/share/dir: the UNC path //server/share/dir */
    vbi_log(env, VBI_ERROR,
            "the resource location %s names a remote host; a local file URI "
            "(file:///path/to/resources) is expected",
            location);
    return NULL;
}

static int is_drive(const char *p)
{
    return ((p[0] >= 'A' && p[0] <= 'Z') || (p[0] >= 'a' && p[0] <= 'z')) && (p[1] == ':' || p[1] == '|') &&
           (p[2] == '/' || p[2] == '\\' || p[2] == '\0');
}

/* Percent-decode src into dst (at least strlen(src) + 1 bytes); the decoded length, or -1 on a bad
 * escape or an escaped NUL. */
static long percent_decode(const char *src, char *dst)
{
    long j = 0;
    for (const char *p = src; *p; p++) {
        if (*p != '%') {
            dst[j++] = *p;
            continue;
        }
        int hi = hex_value(p[1]), lo = hi >= 0 ? hex_value(p[2]) : -1;
        if (hi < 0 || lo < 0 || (hi == 0 && lo == 0))
            return -1;
        dst[j++] = (char)(hi * 16 + lo);
        p += 2;
    }
    dst[j] = '\0';
    return j;
}

char *vbi_uri_path(const VbiEnv *env, const char *location, int windows)
{
    const char *p = uri_path_part(env, location, windows);
    if (!p)
        return NULL;
    char *path = vbi_calloc(env, strlen(p) + 1, 1);
    if (!path)
        return NULL;
    long j = percent_decode(p, path);
    if (j < 0) {
        vbi_log(env, VBI_ERROR, "the resource location %s has a bad percent escape", location);
        vbi_free(env, path);
        return NULL;
    }
    if (windows && path[0] == '/' && is_drive(path + 1)) { /* /C:/dir -> C:/dir */
        memmove(path, path + 1, (size_t)j);
        j--;
    }
    if (windows && is_drive(path))
        path[1] = ':';                                   /* the old form C|/dir */
    const long keep = windows && is_drive(path) ? 3 : 1; /* C:/ and / stay */
    while (j > keep && (path[j - 1] == '/' || (windows && path[j - 1] == '\\')))
        j--;
    path[j] = '\0';
    if (j == 0) {
        vbi_log(env, VBI_ERROR, "the resource location '%s' is empty", location);
        vbi_free(env, path);
        return NULL;
    }
    return path;
}

char *vbi_resource_path(const VbiEnv *env, const char *location)
{
#ifdef _WIN32
    return vbi_uri_path(env, location, 1);
#else
    return vbi_uri_path(env, location, 0);
#endif
}

static int refuse_access(VbiInstance *inst, VbiType type, const unsigned int vr[], size_t nvr, size_t first, int set);

/* Check a get/set call's arguments: pointers, value references of `type`, and for a
 * set whether each variable may be set in the current state. */
int vbi_check_access(VbiInstance *inst, VbiType type, const unsigned int vr[], size_t nvr, const void *values, int set)
{
    if (nvr == 0)
        return 1;
    if (!vr || !values) {
        vbi_log(&inst->env, VBI_ERROR, "%s is NULL but nvr = %zu", vr ? "value" : "vr", nvr);
        return 0;
    }
    const size_t count = inst->count[type];
    const VbiVariable *vars = inst->variables[type];
    size_t i = 0; /* the usual calls first: gets of any variable, sets of inputs (none is a constant) */
    if (set)
        while (i < nvr && vr[i] < count && vars[vr[i]].causality == VBI_INPUT &&
               vars[vr[i]].variability != VBI_CONSTANT)
            i++;
    else
        while (i < nvr && vr[i] < count)
            i++;
    return i == nvr || refuse_access(inst, type, vr, nvr, i, set);
}

/* vbi_check_access from vr[first] on, where the usual calls' test stopped: every rule and its message. */
static int refuse_access(VbiInstance *inst, VbiType type, const unsigned int vr[], size_t nvr, size_t first, int set)
{
    const size_t count = inst->count[type];
    for (size_t i = first; i < nvr; i++) {
        if (vr[i] >= count) {
            if (count == 0)
                vbi_log(&inst->env, VBI_ERROR, "value reference %u: this FMU has no %s variables", vr[i],
                        TYPE_NAMES[type]);
            else
                vbi_log(&inst->env, VBI_ERROR, "value reference %u is not a %s variable of this FMU (0 .. %zu)", vr[i],
                        TYPE_NAMES[type], count - 1);
            return 0;
        }
        if (!set)
            continue;
        const VbiVariable *v = &inst->variables[type][vr[i]];
        /* the variable's name is looked up for a refusal's message only, not per accepted set */
        if (v->variability == VBI_CONSTANT) {
            vbi_log(&inst->env, VBI_ERROR, "%s is a constant and cannot be set",
                    vbi_model.variable_name(inst->model, type, vr[i]));
            return 0;
        }
        if (v->causality == VBI_INPUT)
            continue;
        if (v->causality == VBI_PARAMETER) {
            if (v->variability == VBI_TUNABLE || (inst->state & (VBI_S_INSTANTIATED | VBI_S_INITIALIZATION)))
                continue;
            vbi_log(&inst->env, VBI_ERROR,
                    "%s is a fixed parameter: set it before the initialization mode ends "
                    "(the state is %s)",
                    vbi_model.variable_name(inst->model, type, vr[i]), vbi_state_name(inst->state));
            return 0;
        }
        static const char *const CAUSALITY[] = {"parameter", "calculated parameter", "input", "output",
                                                "local",     "independent variable"};
        vbi_log(&inst->env, VBI_ERROR, "%s is %s %s; only inputs and parameters can be set",
                vbi_model.variable_name(inst->model, type, vr[i]),
                v->causality == VBI_INPUT || v->causality == VBI_OUTPUT || v->causality == VBI_INDEPENDENT ? "an" : "a",
                v->causality <= VBI_INDEPENDENT ? CAUSALITY[v->causality] : "unknown");
        return 0;
    }
    return 1;
}
