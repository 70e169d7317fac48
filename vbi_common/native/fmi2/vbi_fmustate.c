/*
 * vbi_fmustate.c - FMU state snapshots of the FMI 2.0 wrapper: get, set, free,
 * serialise, deserialise (canGetAndSetFMUstate, canSerializeFMUstate).
 *
 * A snapshot is one block from the host's allocator: a VbiSnapshot header (magic,
 * version, machine state, time, a hash of the GUID, the model's state size) followed
 * by the model's state bytes. The block is plain data, so its bytes are the
 * serialised form; deserialising checks magic, version, GUID hash and sizes, and the
 * model checks its own bytes (set_state), so a corrupted buffer is refused with a
 * message. fmi2GetFMUstate with *FMUstate != NULL overwrites that snapshot: a master
 * that rolls back every step allocates once.
 */
#include <string.h>

#include "vbi_instance.h"

#define RESTORABLE                                                                                               \
    (VBI_S_INSTANTIATED | VBI_S_INITIALIZATION | VBI_S_STEP_COMPLETE | VBI_S_STEP_FAILED | VBI_S_STEP_CANCELED | \
     VBI_S_TERMINATED | VBI_S_ERROR)

static size_t snapshot_size(const VbiInstance *inst)
{
    return sizeof(VbiSnapshot) + inst->model_state_size;
}

static unsigned char *model_bytes(VbiSnapshot *s)
{
    return (unsigned char *)s + sizeof(VbiSnapshot);
}

/* 1 if `s` is a snapshot of this FMU's model data; else 0 after a message. */
static int ours(VbiInstance *inst, const VbiSnapshot *s)
{
    if (!s) {
        vbi_log(&inst->env, VBI_ERROR, "FMUstate is NULL");
        return 0;
    }
    if (s->magic != VBI_STATE_MAGIC || s->version != VBI_STATE_VERSION) {
        vbi_log(&inst->env, VBI_ERROR, "FMUstate is not a state of a vbi-cosim FMU (or was freed)");
        return 0;
    }
    if (s->guid_hash != inst->guid_hash || s->model_size != inst->model_state_size) {
        vbi_log(&inst->env, VBI_ERROR, "FMUstate belongs to other model data (another FMU or GUID)");
        return 0;
    }
    return 1;
}

static void capture(const VbiInstance *inst, VbiSnapshot *s)
{
    s->magic = VBI_STATE_MAGIC;
    s->version = VBI_STATE_VERSION;
    s->state = inst->state;
    s->guid_hash = inst->guid_hash;
    s->model_size = inst->model_state_size;
    s->start_time = inst->start_time;
    s->stop_time = inst->stop_time;
    s->last_successful_time = inst->last_successful_time;
    s->stop_time_defined = inst->stop_time_defined;
    s->last_step_status = (int32_t)inst->last_step_status;
    vbi_model.get_state(inst->model, model_bytes(s));
}

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    VbiInstance *inst = vbi_begin(c, F_GetFMUstate);
    if (!inst)
        return fmi2Error;
    if (!FMUstate)
        return vbi_refuse(inst, "FMUstate is NULL (a pointer to an fmi2FMUstate is expected)");
    VbiSnapshot *s = (VbiSnapshot *)*FMUstate;
    if (s) {
        if (!ours(inst, s))
            return fmi2Error;
    } else {
        s = vbi_calloc(&inst->env, 1, snapshot_size(inst));
        if (!s)
            return fmi2Error;
    }
    capture(inst, s);
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate)
{
    VbiInstance *inst = vbi_begin(c, F_SetFMUstate);
    if (!inst)
        return fmi2Error;
    VbiSnapshot *s = (VbiSnapshot *)FMUstate;
    if (!ours(inst, s))
        return fmi2Error;
    if (!(s->state & RESTORABLE) || (s->state & (s->state - 1))) {
        vbi_log(&inst->env, VBI_ERROR, "FMUstate holds no valid machine state (%u)", (unsigned)s->state);
        return fmi2Error;
    }
    VbiStatus st = vbi_model.set_state(inst->model, model_bytes(s));
    if (st > VBI_WARNING)
        return fmi2Error; /* refused by the model: nothing restored */
    inst->state = s->state;
    inst->start_time = s->start_time;
    inst->stop_time = s->stop_time;
    inst->last_successful_time = s->last_successful_time;
    inst->stop_time_defined = s->stop_time_defined;
    inst->last_step_status = (fmi2Status)s->last_step_status;
    return (fmi2Status)st;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate)
{
    VbiInstance *inst = vbi_begin(c, F_FreeFMUstate);
    if (!inst)
        return fmi2Error;
    if (!FMUstate)
        return vbi_refuse(inst, "FMUstate is NULL (a pointer to an fmi2FMUstate is expected)");
    VbiSnapshot *s = (VbiSnapshot *)*FMUstate;
    if (!s)
        return fmi2OK;
    if (s->magic != VBI_STATE_MAGIC)
        return vbi_refuse(inst, "FMUstate is not a state of a vbi-cosim FMU (or was freed)");
    s->magic = 0;
    vbi_free(&inst->env, s);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size)
{
    VbiInstance *inst = vbi_begin(c, F_SerializedFMUstateSize);
    if (!inst)
        return fmi2Error;
    if (!size)
        return vbi_refuse(inst, "size is NULL");
    if (!ours(inst, (const VbiSnapshot *)FMUstate))
        return fmi2Error;
    *size = snapshot_size(inst);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
{
    VbiInstance *inst = vbi_begin(c, F_SerializeFMUstate);
    if (!inst)
        return fmi2Error;
    if (!ours(inst, (const VbiSnapshot *)FMUstate))
        return fmi2Error;
    if (!serializedState)
        return vbi_refuse(inst, "serializedState is NULL");
    if (size < snapshot_size(inst)) {
        vbi_log(&inst->env, VBI_ERROR,
                "size = %zu is too small: the serialized state takes %zu bytes "
                "(fmi2SerializedFMUstateSize)",
                size, snapshot_size(inst));
        return fmi2Error;
    }
    memcpy(serializedState, FMUstate, snapshot_size(inst));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate)
{
    VbiInstance *inst = vbi_begin(c, F_DeSerializeFMUstate);
    if (!inst)
        return fmi2Error;
    if (!serializedState)
        return vbi_refuse(inst, "serializedState is NULL");
    if (!FMUstate)
        return vbi_refuse(inst, "FMUstate is NULL (a pointer to an fmi2FMUstate is expected)");
    VbiSnapshot head;
    if (size < sizeof head) {
        vbi_log(&inst->env, VBI_ERROR, "size = %zu bytes is too short for a serialized state of this FMU (%zu bytes)",
                size, snapshot_size(inst));
        return fmi2Error;
    }
    memcpy(&head, serializedState, sizeof head); /* the buffer need not be aligned */
    if (!ours(inst, &head))
        return fmi2Error;
    if (size != snapshot_size(inst)) {
        vbi_log(&inst->env, VBI_ERROR, "size = %zu bytes, but a serialized state of this FMU has %zu bytes", size,
                snapshot_size(inst));
        return fmi2Error;
    }
    VbiSnapshot *s = vbi_calloc(&inst->env, 1, snapshot_size(inst));
    if (!s)
        return fmi2Error;
    memcpy(s, serializedState, size);
    *FMUstate = s;
    return fmi2OK;
}
