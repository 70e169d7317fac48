/*
 * vbi_resource.h - a model data file from the FMU's resources/ folder, read whole into
 * memory from the host's allocator (shared by the bridge and vehicle models).
 */
#ifndef VBI_RESOURCE_H
#define VBI_RESOURCE_H

#include <stddef.h>

#include "vbi_model.h"

/* The bytes of dir/name (vbi_calloc; at least one byte, so never NULL for an empty file),
 * *size their number; NULL after a vbi_log error naming the file as "the <what> <path>"
 * (what: "bridge model", "vehicle data"). */
VBI_HIDDEN unsigned char *vbi_read_resource(const VbiEnv *env, const char *dir, const char *name, const char *what,
                                            size_t *size);

#endif /* VBI_RESOURCE_H */
