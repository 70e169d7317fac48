/*
 * vbi_resource.c - read a model data file from the resources/ folder (vbi_resource.h).
 */
#include <errno.h>
#include <stdio.h>
#include <string.h>

#include "vbi_resource.h"

unsigned char *vbi_read_resource(const VbiEnv *env, const char *dir, const char *name, const char *what, size_t *size)
{
    const size_t n = strlen(dir) + strlen(name) + 2;
    char *path = vbi_calloc(env, n, 1);
    if (!path)
        return NULL;
    snprintf(path, n, "%s/%s", dir, name);
    unsigned char *bytes = NULL;
    FILE *f = fopen(path, "rb");
    long len = -1;
    if (!f) {
        vbi_log(env, VBI_ERROR, "cannot open the %s %s: %s", what, path, strerror(errno));
        goto done;
    }
    if (fseek(f, 0, SEEK_END) == 0)
        len = ftell(f);
    if (len < 0 || fseek(f, 0, SEEK_SET) != 0) {
        vbi_log(env, VBI_ERROR, "cannot read the %s %s", what, path);
        goto done;
    }
    bytes = vbi_calloc(env, len > 0 ? (size_t)len : 1, 1);
    if (bytes && len > 0 && fread(bytes, 1, (size_t)len, f) != (size_t)len) {
        vbi_log(env, VBI_ERROR, "cannot read the %ld bytes of the %s %s", len, what, path);
        vbi_free(env, bytes);
        bytes = NULL;
    }
    *size = (size_t)len;
done:
    if (f)
        fclose(f);
    vbi_free(env, path);
    return bytes;
}
