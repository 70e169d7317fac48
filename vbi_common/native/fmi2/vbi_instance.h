/*
 * vbi_instance.h - the wrapper's instance, its FMI state machine and its services
 * (internal to the wrapper: fmi2Functions.c and vbi_instance.c; models include
 * vbi_model.h only).
 */
#ifndef VBI_INSTANCE_H
#define VBI_INSTANCE_H

#include <stdint.h>

#include "fmi2Functions.h"
#include "vbi_model.h"

/* The states of the FMI 2.0 co-simulation state machine, one bit each, so that the
 * states in which a function may be called are one mask (see FUNCTIONS in
 * fmi2Functions.c). StepInProgress and StepCanceled are never entered (fmi2DoStep
 * completes before it returns) but exist so the masks read like the standard. */
typedef enum {
    VBI_S_START_END = 1u << 0,
    VBI_S_INSTANTIATED = 1u << 1,
    VBI_S_INITIALIZATION = 1u << 2,
    VBI_S_STEP_COMPLETE = 1u << 3,
    VBI_S_STEP_IN_PROGRESS = 1u << 4,
    VBI_S_STEP_FAILED = 1u << 5,
    VBI_S_STEP_CANCELED = 1u << 6,
    VBI_S_TERMINATED = 1u << 7,
    VBI_S_ERROR = 1u << 8,
    VBI_S_FATAL = 1u << 9
} VbiMachineState;

#define VBI_N_MACHINE_STATES 10

/* Log categories (modelDescription.xml LogCategories), one bit each. */
enum {
    VBI_LOG_WARNING = 1u << 0, /* logStatusWarning */
    VBI_LOG_DISCARD = 1u << 1, /* logStatusDiscard */
    VBI_LOG_ERROR = 1u << 2,   /* logStatusError */
    VBI_LOG_FATAL = 1u << 3,   /* logStatusFatal */
    VBI_LOG_ALL = 1u << 4,     /* logAll: also debug messages (status OK) */
    VBI_LOG_EVERYTHING = (1u << 5) - 1
};

struct VbiEnv {
    fmi2CallbackFunctions callbacks; /* a copy: the host's struct may go away */
    char *instance_name;             /* own copy */
    const char *function;            /* the FMI function being executed, for messages */
    int logging_on;                  /* fmi2SetDebugLogging / fmi2Instantiate loggingOn */
    unsigned int categories;         /* VBI_LOG_* bits enabled while logging is on */
    char *message;                   /* VBI_MESSAGE_SIZE: formatted text */
    char *escaped;                   /* 2 VBI_MESSAGE_SIZE: text with '%' doubled (a printf format) */
    /* FMI 3.0: the host's logger takes the text as it is (not a format); set by fmi3Functions.c,
     * NULL under FMI 2.0 (callbacks.logger is called). emit_context is its instance. */
    void (*emit)(const struct VbiEnv *env, VbiStatus status, const char *category, const char *message);
    void *emit_context;
};

/* 1 if a debug message (VBI_OK) would be sent: the test vbi_log makes, for a caller that formats one
 * on every call (a step) and should not pay the variadic call when logging is off. */
static inline int vbi_debug_on(const VbiEnv *env)
{
    return env->logging_on && (env->categories & VBI_LOG_ALL);
}

typedef struct {
    VbiEnv env; /* first member */
    uint64_t magic;
    unsigned int state;      /* one VbiMachineState bit */
    void *model;             /* from vbi_model.create */
    uint64_t guid_hash;      /* ties FMU states to this model data */
    size_t model_state_size; /* vbi_model.state_size(model) */
    size_t count[VBI_N_TYPES];
    const VbiVariable *variables[VBI_N_TYPES];
    double start_time, stop_time, last_successful_time; /* the current time is last_successful_time */
    int stop_time_defined;
    fmi2Status last_step_status;
} VbiInstance;

#define VBI_INSTANCE_MAGIC UINT64_C(0x564249464d493249) /* "VBIFMI2I" */

/* A saved FMU state (fmi2FMUstate). Plain data: its bytes are also the serialised
 * form (fmi2SerializeFMUstate copies the whole object). */
typedef struct {
    uint64_t magic;     /* VBI_STATE_MAGIC */
    uint32_t version;   /* VBI_STATE_VERSION */
    uint32_t state;     /* machine state at the time of saving */
    uint64_t guid_hash; /* of the model data the state belongs to */
    uint64_t model_size;
    double start_time, stop_time, last_successful_time;
    int32_t stop_time_defined;
    int32_t last_step_status;
    /* followed by model_size bytes of model state (8-byte aligned) */
} VbiSnapshot;

#define VBI_STATE_MAGIC UINT64_C(0x5642495354415445) /* "VBISTATE" */
#define VBI_STATE_VERSION 2u                         /* 2: without the duplicate of last_successful_time */

/* The FMI functions that take an instance (index of the FUNCTIONS table in
 * fmi2Functions.c: name and allowed states). */
typedef enum {
    F_SetDebugLogging,
    F_FreeInstance,
    F_SetupExperiment,
    F_EnterInitializationMode,
    F_ExitInitializationMode,
    F_Terminate,
    F_Reset,
    F_GetReal,
    F_GetInteger,
    F_GetBoolean,
    F_GetString,
    F_SetReal,
    F_SetInteger,
    F_SetBoolean,
    F_SetString,
    F_GetFMUstate,
    F_SetFMUstate,
    F_FreeFMUstate,
    F_SerializedFMUstateSize,
    F_SerializeFMUstate,
    F_DeSerializeFMUstate,
    F_GetDirectionalDerivative,
    F_SetRealInputDerivatives,
    F_GetRealOutputDerivatives,
    F_DoStep,
    F_CancelStep,
    F_GetStatus,
    F_GetRealStatus,
    F_GetIntegerStatus,
    F_GetBooleanStatus,
    F_GetStringStatus,
    F_COUNT
} VbiFunctionId;

/* The instance behind c if it is ours and function f may be called in its state;
 * else NULL (after a message naming f, the state and the allowed states). */
VBI_HIDDEN VbiInstance *vbi_begin(fmi2Component c, VbiFunctionId f);
/* The FMI status of a model status; VBI_ERROR puts the instance into the error state. */
VBI_HIDDEN fmi2Status vbi_from_model(VbiInstance *inst, VbiStatus status);
/* Log `what` as an error and return fmi2Error, the instance unchanged (a refused call). */
VBI_HIDDEN fmi2Status vbi_refuse(VbiInstance *inst, const char *what);

/* FMU state snapshots (vbi_fmustate.c), for the FMI 2.0 and 3.0 entry points: VBI_OK, or
 * VBI_ERROR after a message (nothing changed). get: *state NULL -> a new snapshot, else that
 * one overwritten. */
VBI_HIDDEN VbiStatus vbi_snapshot_get(VbiInstance *inst, void **state);
VBI_HIDDEN VbiStatus vbi_snapshot_set(VbiInstance *inst, const void *state);
VBI_HIDDEN VbiStatus vbi_snapshot_free(VbiInstance *inst, void **state);
VBI_HIDDEN VbiStatus vbi_snapshot_size(VbiInstance *inst, const void *state, size_t *size);
VBI_HIDDEN VbiStatus vbi_snapshot_serialize(VbiInstance *inst, const void *state, unsigned char *bytes, size_t size);
VBI_HIDDEN VbiStatus vbi_snapshot_deserialize(VbiInstance *inst, const unsigned char *bytes, size_t size, void **state);

/* Check a get/set call's arguments: pointers, value references of `type`, and for a set whether
 * each variable may be set in the current state. 1 if they are fine; else 0 after a message. */
VBI_HIDDEN int vbi_check_access(VbiInstance *inst, VbiType type, const unsigned int vr[], size_t nvr,
                                const void *values, int set);

/* Services (vbi_instance.c). */
VBI_HIDDEN const char *vbi_state_name(unsigned int state);
/* "instantiated, initializationMode" into buf: the names of the states in mask. */
VBI_HIDDEN void vbi_state_list(unsigned int mask, char *buf, size_t size);
/* 64-bit FNV-1a hash of a string. */
VBI_HIDDEN uint64_t vbi_hash(const char *text);
/* Local path of a resource location URI (file:///dir, file://localhost/dir, file:/dir,
 * or a plain path), percent-decoded, without a trailing slash, allocated with the
 * host's allocator; NULL (after logging) if it is not a local file URI. The path follows
 * the conventions of the platform the library is built for (vbi_uri_path, windows = 1
 * under _WIN32). */
VBI_HIDDEN char *vbi_resource_path(const VbiEnv *env, const char *location);
/* vbi_resource_path for either convention. windows = 1: a drive letter after the root slash
 * is the path's start (file:///Z:/tmp/x and file:/C:/x -> Z:/tmp/x and C:/x; C|/x -> C:/x), a
 * host name is a UNC path (file://server/share -> //server/share); windows = 0: POSIX paths,
 * remote hosts refused. Separate from the build's platform so both are unit-tested anywhere. */
VBI_HIDDEN char *vbi_uri_path(const VbiEnv *env, const char *location, int windows);
/* A copy of text with the host's allocator. */
VBI_HIDDEN char *vbi_strdup(const VbiEnv *env, const char *text);

#endif /* VBI_INSTANCE_H */
