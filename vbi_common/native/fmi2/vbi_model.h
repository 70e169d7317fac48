/*
 * vbi_model.h - the model API of vbi-cosim's FMI 2.0 co-simulation wrapper.
 *
 * One model-independent wrapper (fmi2Functions.c) implements every FMI 2.0
 * co-simulation entry point: the state machine, argument checks, value-reference
 * and causality checks, FMU-state snapshots and their serialisation, and messages
 * through the host's logger. A model is a VbiModelType table of callbacks, defined
 * once per shared library under the name `vbi_model`:
 *
 *     const VbiModelType vbi_model = { "VbiBridge", bridge_create, ... };
 *
 * and compiled together with fmi2Functions.c into <modelIdentifier>.so.
 *
 * What the wrapper guarantees before it calls the model
 * ------------------------------------------------------
 * - `model` is the pointer `create` returned (never NULL).
 * - getters and setters: every value reference is < the count `variables` reported for that
 *   type; `n > 0`; the arrays are not NULL; for setters: every variable is settable in
 *   the current FMI state (inputs; parameters before fmi2ExitInitializationMode;
 *   tunable parameters also after it); every Real value is finite (NaN and +-Inf are
 *   refused by the wrapper with a message naming the variable); strings not NULL.
 * - set_input_derivative: vr is a Real input, order >= 1, value finite.
 * - get_output_derivative: vr is a Real output, order >= 1.
 * - do_step: t finite, h finite and > 0, t + h finite and > t.
 * - set_state: buffer of exactly state_size(model) bytes written by get_state of an
 *   instance of the same model data (the serialised form carries a check of that).
 *
 * What the model guarantees
 * -------------------------
 * - No global mutable state: everything lives in the object `create` allocates with
 *   vbi_calloc (the host's allocator); nothing is allocated after `create`.
 * - A callback that returns VBI_ERROR or VBI_DISCARD has logged why with vbi_log
 *   (the wrapper prefixes the FMI function's name and turns the status into the FMI
 *   state machine's transition: Error -> error state; Discard from do_step -> the
 *   step failed, state unchanged by the model).
 * - do_step either completes the step (VBI_OK / VBI_WARNING) or leaves the model's
 *   state exactly as it was (VBI_ERROR / VBI_DISCARD): check the new state before you
 *   commit it.
 * - get_real never reports VBI_OK with a non-finite value.
 * - get_state / set_state copy the complete state (a restored instance continues bit
 *   for bit like the one that was saved).
 *
 * Threads: each instance is used by one thread at a time (FMI 2.0); different
 * instances may run concurrently, so callbacks touch only their own object.
 */
#ifndef VBI_MODEL_H
#define VBI_MODEL_H

#include <stddef.h>

#if defined(__GNUC__) && !defined(_WIN32)
/* Internal symbols stay inside the FMU's shared library even when it is built
 * without -fvisibility=hidden (e.g. from sources/ by an importer), so that two of
 * our FMUs loaded RTLD_GLOBAL into one process never bind to each other. */
#define VBI_HIDDEN __attribute__((visibility("hidden")))
#define VBI_PRINTF(f, a) __attribute__((format(printf, f, a)))
#else
#define VBI_HIDDEN
#define VBI_PRINTF(f, a)
#endif

#ifdef __cplusplus
extern "C" {
#endif

/* Status of a model callback; the numbers equal fmi2OK .. fmi2Error. */
typedef enum { VBI_OK = 0, VBI_WARNING = 1, VBI_DISCARD = 2, VBI_ERROR = 3 } VbiStatus;

/* The four FMI 2.0 variable types; each has its own value-reference range 0 .. count-1. */
typedef enum { VBI_REAL = 0, VBI_INTEGER = 1, VBI_BOOLEAN = 2, VBI_STRING = 3, VBI_N_TYPES = 4 } VbiType;

typedef enum {
    VBI_PARAMETER = 0,
    VBI_CALCULATED_PARAMETER = 1,
    VBI_INPUT = 2,
    VBI_OUTPUT = 3,
    VBI_LOCAL = 4,
    VBI_INDEPENDENT = 5
} VbiCausality;

typedef enum { VBI_CONSTANT = 0, VBI_FIXED = 1, VBI_TUNABLE = 2, VBI_DISCRETE = 3, VBI_CONTINUOUS = 4 } VbiVariability;

/* One variable of a type: entry vr of the array `variables` returns. Must agree with
 * modelDescription.xml (the Python packager writes both from one port table). */
typedef struct {
    unsigned char causality;   /* VbiCausality */
    unsigned char variability; /* VbiVariability */
} VbiVariable;

/* The wrapper's services to one instance (opaque; owned by the wrapper). */
typedef struct VbiEnv VbiEnv;

/* Zeroed memory from the host's allocator (fmi2CallbackFunctions.allocateMemory);
 * NULL (after logging) when it fails or count * size overflows. */
VBI_HIDDEN void *vbi_calloc(const VbiEnv *env, size_t count, size_t size);
/* Return memory from vbi_calloc (NULL is ignored). */
VBI_HIDDEN void vbi_free(const VbiEnv *env, void *p);
/* A message through the host's logger, category from the status (logStatusError,
 * logStatusDiscard, logStatusWarning, or logAll for VBI_OK, which is sent only when
 * debug logging is on). The text is prefixed with the FMI function being executed,
 * e.g. "fmi2DoStep: ". Never allocates. */
VBI_HIDDEN void vbi_log(const VbiEnv *env, VbiStatus status, const char *format, ...) VBI_PRINTF(3, 4);
/* The instance name given to fmi2Instantiate. */
VBI_HIDDEN const char *vbi_instance_name(const VbiEnv *env);

/*
 * The model: callbacks the wrapper calls. Optional entries may be NULL; the
 * wrapper then answers the FMI call itself (see each entry).
 */
typedef struct VbiModelType {
    /* Model identifier, for messages (must equal modelIdentifier). */
    const char *name;

    /* fmi2Instantiate: read the model data from resource_dir (a local folder path,
     * without "file://", no trailing slash), check that its GUID equals `guid` (the
     * instantiation token the host took from modelDescription.xml), allocate
     * everything with vbi_calloc. Returns the model object, or NULL after vbi_log. */
    void *(*create)(const VbiEnv *env, const char *resource_dir, const char *guid);
    /* fmi2FreeInstance: release everything create allocated (vbi_free). */
    void (*destroy)(void *model, const VbiEnv *env);
    /* Start values and the initial state (after create and for fmi2Reset). */
    void (*reset)(void *model);

    /* The variables of one type, indexed by value reference; *count receives their
     * number (0: the model has none of that type; may return NULL then). */
    const VbiVariable *(*variables)(const void *model, VbiType type, size_t *count);
    /* Name of variable vr of type `type` (vr < count), for messages. */
    const char *(*variable_name)(const void *model, VbiType type, unsigned int vr);

    /* Values by value reference. Getters may compute outputs on demand. Getters and
     * setters of a type the model has no variables of may be NULL. Booleans are
     * passed as int 0/1. Strings returned by get_string stay valid until the next
     * call into the model. */
    VbiStatus (*get_real)(void *model, const unsigned int vr[], size_t n, double value[]);
    VbiStatus (*set_real)(void *model, const unsigned int vr[], size_t n, const double value[]);
    VbiStatus (*get_integer)(void *model, const unsigned int vr[], size_t n, int value[]);
    VbiStatus (*set_integer)(void *model, const unsigned int vr[], size_t n, const int value[]);
    VbiStatus (*get_boolean)(void *model, const unsigned int vr[], size_t n, int value[]);
    VbiStatus (*set_boolean)(void *model, const unsigned int vr[], size_t n, const int value[]);
    VbiStatus (*get_string)(void *model, const unsigned int vr[], size_t n, const char *value[]);
    VbiStatus (*set_string)(void *model, const unsigned int vr[], size_t n, const char *const value[]);

    /* fmi2SetRealInputDerivatives, one input at a time. NULL: the model cannot
     * interpolate inputs (modelDescription: canInterpolateInputs="false") and the
     * wrapper answers fmi2Error. */
    VbiStatus (*set_input_derivative)(void *model, unsigned int vr, int order, double value);
    /* fmi2GetRealOutputDerivatives, one output at a time. NULL: maxOutputDerivativeOrder
     * is 0 and the wrapper answers fmi2Error. */
    VbiStatus (*get_output_derivative)(void *model, unsigned int vr, int order, double *value);

    /* fmi2EnterInitializationMode (start time t0) and fmi2ExitInitializationMode;
     * may be NULL. Exit is where parameters become final (e.g. generate a profile
     * from a seed). */
    VbiStatus (*enter_initialization)(void *model, double t0);
    VbiStatus (*exit_initialization)(void *model);

    /* fmi2DoStep over [t, t + h]. All or nothing (see the header comment). */
    VbiStatus (*do_step)(void *model, double t, double h);

    /* The complete state as plain bytes: fixed size after create; get_state writes
     * state_size bytes, set_state reads them (and may refuse with VBI_ERROR). */
    size_t (*state_size)(const void *model);
    void (*get_state)(const void *model, void *buffer);
    VbiStatus (*set_state)(void *model, const void *buffer);
} VbiModelType;

/* Defined by the model compiled into this shared library. */
VBI_HIDDEN extern const VbiModelType vbi_model;

/* Size of the wrapper's message buffer (longer messages are truncated). */
#define VBI_MESSAGE_SIZE 1024

#ifdef __cplusplus
}
#endif

#endif /* VBI_MODEL_H */
