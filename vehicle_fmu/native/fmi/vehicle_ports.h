/*
 * vehicle_ports.h - the variable table of the native vehicle FMU,
 * resources/vehicle_ports.bin (written by vehicle_fmu/native_data.py; FORMAT.md).
 */
#ifndef VBI_VEHICLE_PORTS_H
#define VBI_VEHICLE_PORTS_H

#include <stddef.h>

#include "vbi_model.h"

#define VV_DATA_FILE "vehicle.bin"
#define VV_PORTS_FILE "vehicle_ports.bin"
#define VV_PORTS_MAGIC "VBIPORT\n"
#define VV_PORTS_VERSION 2u

/* What a port is (native_data.PORT_ROLES). */
typedef enum {
    ROLE_SPEED = 0,
    ROLE_START = 1,
    ROLE_ACCELERATION = 2,
    ROLE_SEED = 3,
    ROLE_UZ = 4,
    ROLE_DUZ = 5,
    ROLE_DDUZ = 6,
    ROLE_S = 7,
    ROLE_V = 8,
    ROLE_FZ = 9,
    ROLE_WHEEL_LOAD = 10,
    ROLE_R = 11,
    ROLE_LIFTED = 12,
    ROLE_DOF = 13,
    ROLE_DOF_RATE = 14,
    ROLE_DOF_ACC = 15,
    ROLE_SUSPENSION = 16,
    ROLE_FX = 17,
    ROLE_A = 18, /* contact[k].a: d2s/dt2 */
    /* implicit contacts (once per contact, the matrices once per pair, when the data file's flag says so) */
    ROLE_UZ_END = 19,
    ROLE_DUZ_END = 20,
    ROLE_C = 21,
    ROLE_C0 = 22,
    ROLE_CV = 23,
    ROLE_CV0 = 24,
    ROLE_DUZ_USED = 25,
    ROLE_WORK_ERROR = 26, /* implicit contacts: the work holding the interval mean leaves out (docs/coupling.md) */
    ROLE_COUNT = 27
} VehicleRole;

typedef struct {
    unsigned char type, causality, variability, role; /* VbiType, VbiCausality, VbiVariability */
    unsigned int vr, index;
    double start;
    const char *name;
} VehiclePort;

typedef struct {
    char *guid;
    size_t n_ports;
    VehiclePort *ports;
    char *names;
    size_t count[3];                  /* Real, Integer, Boolean: highest value reference + 1 */
    VbiVariable *vars[3];             /* count[t] each; holes: local constants */
    long *port_of_vr[3];              /* count[t] each: port index, -1 for a hole */
    size_t *port_of_role[ROLE_COUNT]; /* per role: port index of each contact / DOF / spring */
    size_t *role_buf;
} VehiclePorts;

/* Read and check the table against the model's sizes (n DOFs, nc contacts, ns springs,
 * nfx longitudinal force outputs: nc or 0, nim implicit-contact contacts: nc or 0). Returns 0,
 * or -1 with a message in err. Allocates with vbi_calloc. */
VBI_HIDDEN int vehicle_ports_read(VehiclePorts *pt, const VbiEnv *env, const unsigned char *buf, size_t len, int n,
                                  int nc, int ns, int nfx, int nim, char *err, size_t errlen);
VBI_HIDDEN void vehicle_ports_free(VehiclePorts *pt, const VbiEnv *env);

#endif
