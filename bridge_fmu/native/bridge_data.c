/*
 * bridge_data.c - read and check resources/bridge_model.bin (layout: bridge_data.h).
 * Pure functions over the file's bytes; the caller owns all memory.
 */
#include <math.h>
#include <stdio.h>
#include <string.h>

#include "bridge_data.h"

/* Upper limits that keep every size product far below 2^63. */
#define MAX_MODES (1u << 20)
#define MAX_SEGMENTS (1u << 24)
#define MAX_CONTACTS (1u << 20)
#define MAX_MONITORS (1u << 20)
#define MAX_VARIABLES (1u << 26)
#define MAX_NAMES (1u << 30)

static uint64_t u64_at(const unsigned char *bytes, size_t offset);

uint64_t bridge_checksum(const unsigned char *bytes, size_t n)
{
    uint64_t sum = 0;
    for (size_t i = 0; 8 * i + 8 <= n; i++)
        sum += (u64_at(bytes, 8 * i) ^ UINT64_C(0x9E3779B97F4A7C15)) * (2 * (uint64_t)i + 1);
    return sum;
}

static uint64_t u64_at(const unsigned char *bytes, size_t offset)
{
    uint64_t v;
    memcpy(&v, bytes + offset, sizeof v);
    return v;
}

static uint32_t u32_at(const unsigned char *bytes, size_t offset)
{
    uint32_t v;
    memcpy(&v, bytes + offset, sizeof v);
    return v;
}

#define FAIL(...)                                                                                        \
    do {                                                                                                 \
        snprintf(err, err_size, __VA_ARGS__);                                                            \
        return -1;                                                                                       \
    } while (0)

/* Byte size of the arrays after the header, given the counts and segment counts
 * (n_segments NULL: only the part before the breaks). */
static uint64_t body_size(const BridgeCounts *c, const unsigned char *bytes, int with_paths)
{
    uint64_t size = 2 * 8 * (uint64_t)c->n_modes + 8 * (uint64_t)c->n_paths;
    if (!with_paths) return size;
    for (size_t p = 0; p < c->n_paths; p++) {
        uint64_t ns = u64_at(bytes, VBI_BRIDGE_HEADER_SIZE + 16 * c->n_modes + 8 * p);
        size += 8 * (ns + 1) + 8 * ns * 4 * (uint64_t)c->n_modes;
    }
    size += 8 * (uint64_t)c->n_contacts + 2 * 8 * (uint64_t)c->n_monitors * c->n_modes;
    size += 16 * (uint64_t)c->n_variables + c->names_size + 8;
    return size;
}

int bridge_data_header(const unsigned char *bytes, size_t size, BridgeCounts *counts, char *err, size_t err_size)
{
    if (!bytes || !counts) FAIL("no data");
    if (size < VBI_BRIDGE_HEADER_SIZE) FAIL("the file has %zu bytes, fewer than the %u of its header", size,
                                            VBI_BRIDGE_HEADER_SIZE);
    if (memcmp(bytes, VBI_BRIDGE_MAGIC, 8) != 0) FAIL("not a vbi-cosim bridge model (bad magic bytes)");
    uint32_t version = u32_at(bytes, 8), order = u32_at(bytes, 12);
    if (order != VBI_BRIDGE_BYTE_ORDER)
        FAIL("byte-order mark 0x%08x: the file is little-endian and this machine is not", (unsigned)order);
    if (version != VBI_BRIDGE_VERSION)
        FAIL("layout version %u; this runtime reads version %u (rebuild the FMU)", (unsigned)version,
             VBI_BRIDGE_VERSION);
    uint64_t file_size = u64_at(bytes, 16);
    if (size % 8) FAIL("the file has %zu bytes, not a whole number of 8-byte words", size);
    if (file_size != size)
        FAIL("the header says %llu bytes, the file has %zu (truncated or padded)", (unsigned long long)file_size,
             size);
    const uint64_t n_modes = u64_at(bytes, 24), n_paths = u64_at(bytes, 32), n_contacts = u64_at(bytes, 40);
    const uint64_t n_monitors = u64_at(bytes, 48), flags = u64_at(bytes, 56), n_variables = u64_at(bytes, 64);
    const uint64_t names_size = u64_at(bytes, 72);
    if (n_modes < 1 || n_modes > MAX_MODES) FAIL("n_modes = %llu (expected 1 .. %u)", (unsigned long long)n_modes,
                                                 MAX_MODES);
    if (n_paths < 1 || n_paths > MAX_CONTACTS) FAIL("n_paths = %llu (expected >= 1)", (unsigned long long)n_paths);
    if (n_contacts < 1 || n_contacts > MAX_CONTACTS)
        FAIL("n_contacts = %llu (expected 1 .. %u)", (unsigned long long)n_contacts, MAX_CONTACTS);
    if (n_monitors > MAX_MONITORS) FAIL("n_monitors = %llu (expected <= %u)", (unsigned long long)n_monitors,
                                        MAX_MONITORS);
    if (flags > 1) FAIL("unknown flags 0x%llx", (unsigned long long)flags);
    if (n_variables > MAX_VARIABLES) FAIL("n_variables = %llu", (unsigned long long)n_variables);
    if (names_size > MAX_NAMES || names_size % 8) FAIL("names_size = %llu (expected a multiple of 8)",
                                                      (unsigned long long)names_size);
    const char *guid = (const char *)bytes + 80;
    if (memchr(guid, '\0', VBI_BRIDGE_GUID_SIZE) == NULL) FAIL("the GUID field is not NUL-terminated");
    counts->n_modes = (size_t)n_modes;
    counts->n_paths = (size_t)n_paths;
    counts->n_contacts = (size_t)n_contacts;
    counts->n_monitors = (size_t)n_monitors;
    counts->n_variables = (size_t)n_variables;
    counts->names_size = (size_t)names_size;
    counts->has_moment = (int)(flags & 1u);
    memcpy(counts->guid, guid, VBI_BRIDGE_GUID_SIZE);
    if (VBI_BRIDGE_HEADER_SIZE + body_size(counts, bytes, 0) > size)
        FAIL("the file ends inside the mode table (%zu bytes)", size);
    for (size_t p = 0; p < counts->n_paths; p++) {
        uint64_t ns = u64_at(bytes, VBI_BRIDGE_HEADER_SIZE + 16 * counts->n_modes + 8 * p);
        if (ns < 1 || ns > MAX_SEGMENTS)
            FAIL("path %zu has %llu segments (expected 1 .. %u)", p + 1, (unsigned long long)ns, MAX_SEGMENTS);
    }
    uint64_t expected = VBI_BRIDGE_HEADER_SIZE + body_size(counts, bytes, 1);
    if (expected != size)
        FAIL("the counts in the header need %llu bytes, the file has %zu", (unsigned long long)expected, size);
    uint64_t stored = u64_at(bytes, size - 8), actual = bridge_checksum(bytes, size - 8);
    if (stored != actual) FAIL("checksum mismatch (the file is corrupted)");
    return 0;
}

static int finite_array(const double *x, size_t n, size_t *bad)
{
    for (size_t i = 0; i < n; i++)
        if (!isfinite(x[i])) {
            *bad = i;
            return 0;
        }
    return 1;
}

int bridge_data_read(const unsigned char *bytes, size_t size, BridgeData *d, char *err, size_t err_size)
{
    const BridgeCounts *c = &d->counts;
    const size_t nm = c->n_modes;
    size_t off = VBI_BRIDGE_HEADER_SIZE, bad = 0;
    (void)size;
    d->omega = (const double *)(bytes + off);
    off += 8 * nm;
    d->zeta = (const double *)(bytes + off);
    off += 8 * nm;
    for (size_t j = 0; j < nm; j++) {
        if (!(isfinite(d->omega[j]) && d->omega[j] >= 0.0)) FAIL("omega of mode %zu = %g (expected >= 0 rad/s)",
                                                                 j + 1, d->omega[j]);
        if (!(isfinite(d->zeta[j]) && d->zeta[j] >= 0.0)) FAIL("damping ratio of mode %zu = %g (expected >= 0)",
                                                               j + 1, d->zeta[j]);
    }
    const size_t seg_table = off;
    off += 8 * c->n_paths;
    for (size_t p = 0; p < c->n_paths; p++) {
        VbiPathShapes *path = &d->paths[p];
        path->n_segments = (size_t)u64_at(bytes, seg_table + 8 * p);
        path->breaks = (const double *)(bytes + off);
        off += 8 * (path->n_segments + 1);
        path->coef = (const double *)(bytes + off);
        off += 8 * path->n_segments * 4 * nm;
        const double *b = path->breaks;
        if (b[0] != 0.0) FAIL("path %zu starts at s = %g (expected 0)", p + 1, b[0]);
        for (size_t i = 0; i < path->n_segments; i++)
            if (!(isfinite(b[i + 1]) && b[i + 1] > b[i]))
                FAIL("path %zu: break %zu (s = %g m) is not after break %zu (s = %g m)", p + 1, i + 2, b[i + 1],
                     i + 1, b[i]);
        if (!finite_array(path->coef, path->n_segments * 4 * nm, &bad))
            FAIL("path %zu: shape coefficient %zu is not finite", p + 1, bad);
    }
    for (size_t k = 0; k < c->n_contacts; k++) {
        uint64_t p = u64_at(bytes, off + 8 * k);
        if (p >= c->n_paths) FAIL("contact %zu is on path %llu; the bridge has %zu path(s)", k + 1,
                                  (unsigned long long)p + 1, c->n_paths);
        d->contact_path[k] = (size_t)p;
    }
    off += 8 * c->n_contacts;
    d->monitor_phi = (const double *)(bytes + off);
    off += 8 * c->n_monitors * nm;
    d->monitor_moment = (const double *)(bytes + off);
    off += 8 * c->n_monitors * nm;
    if (!finite_array(d->monitor_phi, c->n_monitors * nm, &bad)) FAIL("monitor shape value %zu is not finite", bad);
    if (!finite_array(d->monitor_moment, c->n_monitors * nm, &bad))
        FAIL("monitor moment value %zu is not finite", bad);

    /* every (role, index) exactly once */
    const size_t per_contact = 7, per_monitor = c->has_moment ? 3 : 2;
    const size_t expected = per_contact * c->n_contacts + per_monitor * c->n_monitors;
    if (c->n_variables != expected)
        FAIL("%zu variables; %zu contact(s) and %zu monitor(s) need %zu", c->n_variables, c->n_contacts,
             c->n_monitors, expected);
    memset(d->seen, 0, c->n_variables);
    for (size_t i = 0; i < c->n_variables; i++) {
        BridgeVariable *v = &d->variables[i];
        v->role = u32_at(bytes, off + 16 * i);
        v->index = u32_at(bytes, off + 16 * i + 4);
        memcpy(&v->start, bytes + off + 16 * i + 8, sizeof v->start);
        if (v->role >= ROLE_COUNT || (v->role == ROLE_MONITOR_MY && !c->has_moment))
            FAIL("variable %zu has role %u", i, v->role);
        const size_t limit = v->role >= ROLE_MONITOR_UZ ? c->n_monitors : c->n_contacts;
        if (v->index >= limit) FAIL("variable %zu: index %u out of range (%zu)", i, v->index, limit);
        if (!isfinite(v->start)) FAIL("variable %zu: start value %g is not finite", i, v->start);
        const size_t slot = v->role < ROLE_MONITOR_UZ
                                ? per_contact * v->index + v->role
                                : per_contact * c->n_contacts + per_monitor * v->index + (v->role - ROLE_MONITOR_UZ);
        if (d->seen[slot]) FAIL("variable %zu repeats a port (role %u, index %u)", i, v->role, v->index);
        d->seen[slot] = 1;
    }
    off += 16 * c->n_variables;
    const char *names = (const char *)(bytes + off), *end = names + c->names_size;
    for (size_t i = 0; i < c->n_variables; i++) {
        const char *z = names < end ? memchr(names, '\0', (size_t)(end - names)) : NULL;
        if (!z) FAIL("the name table ends before the name of variable %zu", i);
        d->names[i] = names;
        names = z + 1;
    }
    return 0;
}
