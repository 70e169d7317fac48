/*
 * vbi_bytes.h - little-endian fields of the model data files (the .bin files of resources/), read
 * byte by byte, so on any host and at any alignment. Shared by the bridge's and the
 * vehicle's readers; plain C99, nothing of FMI.
 */
#ifndef VBI_BYTES_H
#define VBI_BYTES_H

#include <stdint.h>
#include <string.h>

static inline uint32_t vbi_le_u32(const unsigned char *p)
{
    return (uint32_t)p[0] | (uint32_t)p[1] << 8 | (uint32_t)p[2] << 16 | (uint32_t)p[3] << 24;
}

static inline uint64_t vbi_le_u64(const unsigned char *p)
{
    return (uint64_t)vbi_le_u32(p) | (uint64_t)vbi_le_u32(p + 4) << 32;
}

static inline double vbi_le_f64(const unsigned char *p)
{
    uint64_t u = vbi_le_u64(p);
    double d;
    memcpy(&d, &u, sizeof d);
    return d;
}

/* 1 on a little-endian host: a reader that uses a file's arrays in place (the bridge's)
 * needs one. */
static inline int vbi_host_is_little_endian(void)
{
    const uint32_t one = 1u;
    unsigned char first;
    memcpy(&first, &one, 1);
    return first == 1u;
}

#endif /* VBI_BYTES_H */
