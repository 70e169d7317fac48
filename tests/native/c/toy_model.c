/*
 * A toy model for the FMI 2.0 wrapper's unit test (and an example of the model API of
 * vbi_common/native/fmi2/vbi_model.h): y = k u + g T, T the time integrated so far.
 *
 *   Real    0 u (input), 1 y (output), 2 k (fixed parameter, 2), 3 g (tunable parameter, 0)
 *   Integer 0 mode (input), Boolean 0 discard (input: do_step answers VBI_DISCARD),
 *   String  0 label (fixed parameter, "toy")
 */
#include <math.h>
#include <string.h>

#include "vbi_model.h"

typedef struct {
    const VbiEnv *env;
    double state[5]; /* u, y(unused), k, g, T */
    int mode, discard;
    char label[32];
} Toy;

static const VbiVariable REALS[4] = {{VBI_INPUT, VBI_CONTINUOUS},
                                     {VBI_OUTPUT, VBI_CONTINUOUS},
                                     {VBI_PARAMETER, VBI_FIXED},
                                     {VBI_PARAMETER, VBI_TUNABLE}};
static const VbiVariable ONE_INPUT[1] = {{VBI_INPUT, VBI_DISCRETE}};
static const VbiVariable LABEL[1] = {{VBI_PARAMETER, VBI_FIXED}};
static const char *const REAL_NAMES[4] = {"u", "y", "k", "g"};

static void *toy_create(const VbiEnv *env, const char *dir, const char *guid)
{
    (void)dir;
    if (strcmp(guid, "{toy}") != 0) {
        vbi_log(env, VBI_ERROR, "the GUID %s is not the toy's {toy}", guid);
        return NULL;
    }
    Toy *t = vbi_calloc(env, 1, sizeof *t);
    if (t)
        t->env = env;
    return t;
}

static void toy_destroy(void *m, const VbiEnv *env)
{
    vbi_free(env, m);
}

static void toy_reset(void *m)
{
    Toy *t = m;
    memset(t->state, 0, sizeof t->state);
    t->state[2] = 2.0;
    t->mode = t->discard = 0;
    strcpy(t->label, "toy");
}

static const VbiVariable *toy_variables(const void *m, VbiType type, size_t *count)
{
    (void)m;
    switch (type) {
    case VBI_REAL:
        *count = 4;
        return REALS;
    case VBI_INTEGER:
    case VBI_BOOLEAN:
        *count = 1;
        return ONE_INPUT;
    case VBI_STRING:
        *count = 1;
        return LABEL;
    default:
        *count = 0;
        return NULL;
    }
}

static const char *toy_name(const void *m, VbiType type, unsigned vr)
{
    (void)m;
    if (type == VBI_REAL)
        return REAL_NAMES[vr];
    return type == VBI_INTEGER ? "mode" : type == VBI_BOOLEAN ? "discard" : "label";
}

static VbiStatus toy_get_real(void *m, const unsigned vr[], size_t n, double v[])
{
    Toy *t = m;
    for (size_t i = 0; i < n; i++)
        v[i] = vr[i] == 1 ? t->state[2] * t->state[0] + t->state[3] * t->state[4] : t->state[vr[i]];
    return VBI_OK;
}

static VbiStatus toy_set_real(void *m, const unsigned vr[], size_t n, const double v[])
{
    Toy *t = m;
    for (size_t i = 0; i < n; i++)
        t->state[vr[i]] = v[i];
    return VBI_OK;
}

static VbiStatus toy_get_int(void *m, const unsigned vr[], size_t n, int v[])
{
    (void)vr;
    for (size_t i = 0; i < n; i++)
        v[i] = ((Toy *)m)->mode;
    return VBI_OK;
}

static VbiStatus toy_set_int(void *m, const unsigned vr[], size_t n, const int v[])
{
    (void)vr;
    if (n)
        ((Toy *)m)->mode = v[n - 1];
    return VBI_OK;
}

static VbiStatus toy_get_bool(void *m, const unsigned vr[], size_t n, int v[])
{
    (void)vr;
    for (size_t i = 0; i < n; i++)
        v[i] = ((Toy *)m)->discard;
    return VBI_OK;
}

static VbiStatus toy_set_bool(void *m, const unsigned vr[], size_t n, const int v[])
{
    (void)vr;
    if (n)
        ((Toy *)m)->discard = v[n - 1] != 0;
    return VBI_OK;
}

static VbiStatus toy_get_string(void *m, const unsigned vr[], size_t n, const char *v[])
{
    (void)vr;
    for (size_t i = 0; i < n; i++)
        v[i] = ((Toy *)m)->label;
    return VBI_OK;
}

static VbiStatus toy_set_string(void *m, const unsigned vr[], size_t n, const char *const v[])
{
    Toy *t = m;
    (void)vr;
    if (n && strlen(v[n - 1]) >= sizeof t->label) {
        vbi_log(t->env, VBI_ERROR, "label '%s' is longer than %zu characters", v[n - 1], sizeof t->label - 1);
        return VBI_ERROR;
    }
    if (n)
        strcpy(t->label, v[n - 1]);
    return VBI_OK;
}

static VbiStatus toy_do_step(void *m, double time, double h)
{
    Toy *t = m;
    (void)time;
    if (t->discard) {
        vbi_log(t->env, VBI_DISCARD, "discard requested (the step of %g s is not taken)", h);
        return VBI_DISCARD;
    }
    t->state[4] += h;
    vbi_log(t->env, VBI_OK, "progress 100%% of %g s", h);
    return VBI_OK;
}

static size_t toy_state_size(const void *m)
{
    (void)m;
    return sizeof(Toy) - offsetof(Toy, state);
}

static void toy_get_state(const void *m, void *buf)
{
    memcpy(buf, &((const Toy *)m)->state, toy_state_size(m));
}

static VbiStatus toy_set_state(void *m, const void *buf)
{
    memcpy(&((Toy *)m)->state, buf, toy_state_size(m));
    return VBI_OK;
}

const VbiModelType vbi_model = {
    .name = "Toy",
    .create = toy_create,
    .destroy = toy_destroy,
    .reset = toy_reset,
    .variables = toy_variables,
    .variable_name = toy_name,
    .get_real = toy_get_real,
    .set_real = toy_set_real,
    .get_integer = toy_get_int,
    .set_integer = toy_set_int,
    .get_boolean = toy_get_bool,
    .set_boolean = toy_set_bool,
    .get_string = toy_get_string,
    .set_string = toy_set_string,
    .do_step = toy_do_step,
    .state_size = toy_state_size,
    .get_state = toy_get_state,
    .set_state = toy_set_state,
};
