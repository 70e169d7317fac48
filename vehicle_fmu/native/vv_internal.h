/*
 * vv_internal.h - functions shared between the files of the vehicle core (not API).
 */
#ifndef VBI_VV_INTERNAL_H
#define VBI_VV_INTERNAL_H

#include "vehicle_core.h"

/* Compressive contact force on the vehicle per contact (model.contact_forces). */
void vv_contact_forces(const vv_vehicle *veh, const double *delta, const double *rate, double *F);

/* Static equilibrium on a rigid track of heights r (model.static_equilibrium). */
int vv_static_equilibrium(vv_vehicle *veh, const double *r, double *x, char *err, size_t errlen);

#endif
