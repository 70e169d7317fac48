/*
 * bridge_core.h - numerics of the modal bridge: pure functions over arrays.
 *
 * The C twin of bridge_fmu/kernels/modal (integrator.py, shapes.py). Nothing here
 * knows FMI, allocates or keeps state: the caller owns every array.
 *
 * Modal equations (mass-normalised), per mode j over [t_n, t_n + h]:
 *
 *     q'' + 2 zeta w q' + w^2 q = p(t),   p linear from p0 to p1,
 *     [q, q']_{n+1} = A [q, q']_n + c0 p0 + c1 p1            (exact)
 *
 * Mode shapes along a path: one cubic per segment,
 *     phi_j(s) = sum_k coef[seg][k][j] (s - breaks[seg])^k,  k = 0..3.
 */
#ifndef VBI_BRIDGE_CORE_H
#define VBI_BRIDGE_CORE_H

#include <stddef.h>

#include "vbi_model.h" /* VBI_HIDDEN */

/* Coefficient arrays per step size, each of n_modes values, stored one after the
 * other: a11, a12, a21, a22, c0q, c0v, c1q, c1v (integrator.py ModalCoefficients). */
#define VBI_MODAL_NCOEF 8

/* Limits of the series branch (integrator.py: SERIES_THETA_MAX etc.). */
#define VBI_SERIES_THETA_MAX 0.5
#define VBI_SERIES_DAMPING_THETA_MAX 1.0
#define VBI_SERIES_TERMS 32

/* Exact transition coefficients for step h > 0 of n modes (omega >= 0 rad/s, any
 * zeta >= 0) into coef[VBI_MODAL_NCOEF * n]. Power series of the augmented system
 * where w h <= 0.5 and 2 zeta w h <= 1 (rigid modes w = 0 included), closed form
 * elsewhere. Non-finite results are possible only for non-finite or absurd h. */
VBI_HIDDEN void vbi_modal_coefficients(size_t n, const double *omega, const double *zeta, double h, double *coef);

/* One exact step: (q1, qd1) from (q, qd) and the loads p0, p1 (per unit modal mass). */
VBI_HIDDEN void vbi_modal_step(size_t n, const double *restrict coef, const double *restrict q,
                               const double *restrict qd, const double *restrict p0, const double *restrict p1,
                               double *restrict q1, double *restrict qd1);

/* The same for the modes jb <= j < jb + m only (every array of n modes, coef as above). */
VBI_HIDDEN void vbi_modal_step_block(size_t n, size_t jb, size_t m, const double *restrict coef,
                                     const double *restrict q, const double *restrict qd, const double *restrict p0,
                                     const double *restrict p1, double *restrict q1, double *restrict qd1);

/* Modal accelerations qdd = p - (2 zeta w) qd - w^2 q; two_zeta_omega[j] = (2 zeta_j) w_j,
 * omega2[j] = w_j w_j. Returns 0 when every q, qd and qdd is finite, NaN otherwise (the state's
 * finiteness check folded into the pass that computes qdd). */
VBI_HIDDEN double vbi_modal_acceleration(size_t n, const double *restrict two_zeta_omega, const double *restrict omega2,
                                         const double *restrict q, const double *restrict qd, const double *restrict p,
                                         double *restrict qdd);

/* One path: n_segments cubics between n_segments + 1 increasing breaks (breaks[0] = 0);
 * coef[seg][k][mode], shape (n_segments, 4, n_modes), C order. */
typedef struct {
    size_t n_segments;
    const double *breaks;
    const double *coef;
} VbiPathShapes;

/* The segment a point s lies on (shapes.py locate: the count of interior breaks <= s)
 * and its local coordinate *x = s - breaks[seg]. Returns 0 when s is outside
 * [breaks[0], breaks[n_segments]] (rigid ground), 1 when on the path. `hint` is a
 * segment to try first (any value is safe). */
VBI_HIDDEN int vbi_path_locate(const VbiPathShapes *path, double s, size_t hint, size_t *seg, double *x);

/* Mode shapes, slopes (1/m) and curvatures (1/m^2) of all n modes at local coordinate
 * x of one segment; seg_coef = path->coef + seg * 4 * n. */
VBI_HIDDEN void vbi_shape_rows(size_t n, const double *restrict seg_coef, double x, double *restrict phi,
                               double *restrict dphi, double *restrict ddphi);

/* The exchange step's kernels over all contacts, in blocks of VBI_MODE_BLOCK modes (multiply-adds
 * rounded once where the CPU has FMA; see bridge_core.c). */
#define VBI_MODE_BLOCK 256

/* One contact's loads over a step: p0 += F0 phi(x0) on the segment of coefficients c0 (NULL: none),
 * p1 += F1 phi(x1) on c1 (NULL: none), phi by Horner; c0 == c1: both in one pass over the rows. */
typedef struct {
    const double *c0, *c1;
    double x0, F0, x1, F1;
} VbiContactLoad;

/* p0, p1 += the loads of nc contacts, added contact by contact in order to each mode. */
VBI_HIDDEN void vbi_contact_loads(size_t n, size_t nc, const VbiContactLoad *restrict loads, double *restrict p0,
                                  double *restrict p1);

/* Where a contact's response is wanted: its segment's coefficients (NULL: skipped) and x. */
typedef struct {
    const double *coef;
    double x;
} VbiContactAt;

/* Response of nc contacts from their segments' coefficients, without shape rows: the dots c_k . q,
 * c_k . qd, c_k . qdd of the four coefficient rows (four interleaved partial sums each, added
 * pairwise), combined at x into out[6 k + 0..5] = phi.q, phi.qd, phi.qdd, dphi.q, dphi.qd, ddphi.q;
 * sums: 48 nc doubles of scratch. A contact's numbers do not depend on the others. */
VBI_HIDDEN void vbi_contact_dots(size_t n, size_t nc, const VbiContactAt *restrict at, const double *restrict q,
                                 const double *restrict qd, const double *restrict qdd, double *restrict sums,
                                 double *restrict out);

/* The same block by block, for a caller that interleaves other work per block (every array of n
 * modes): the modes of the block at jb are jb <= j < jb + vbi_mode_block(n, jb), jb a multiple of
 * VBI_MODE_BLOCK; the loads of one block; the dots' sums of one block, the blocks in increasing order
 * (each from jb = 0 on), then vbi_contact_dots_finish: the numbers of vbi_contact_loads and
 * vbi_contact_dots. */
VBI_HIDDEN size_t vbi_mode_block(size_t n, size_t jb);
VBI_HIDDEN void vbi_contact_loads_block(size_t n, size_t jb, size_t m, size_t nc, const VbiContactLoad *restrict loads,
                                        double *restrict p0, double *restrict p1);
VBI_HIDDEN void vbi_contact_dots_block(size_t n, size_t jb, size_t m, size_t nc, const VbiContactAt *restrict at,
                                       const double *restrict q, const double *restrict qd, const double *restrict qdd,
                                       double *restrict sums);
VBI_HIDDEN void vbi_contact_dots_finish(size_t nc, const VbiContactAt *restrict at, const double *restrict sums,
                                        double *restrict out);

/* Mode shapes only (the phi of vbi_shape_rows, bit for bit). */
VBI_HIDDEN void vbi_shape_values(size_t n, const double *restrict seg_coef, double x, double *restrict phi);

/* y += a x. */
VBI_HIDDEN void vbi_axpy(size_t n, double a, const double *restrict x, double *restrict y);

/* sum_j a_j b_j, summed in a fixed order (two interleaved partial sums). */
VBI_HIDDEN double vbi_dot(size_t n, const double *restrict a, const double *restrict b);
/* Deflection and its total time derivatives along a point moving at speed v (docs/interface.md):
 * uz = phi q, duz = phi qd + v phi' q, dduz = phi qdd + 2 v phi' qd + v^2 phi'' q. */
VBI_HIDDEN void vbi_contact_outputs(const double dots[6], double v, double *uz, double *duz, double *dduz);

/* 1 if all n values are finite. */
VBI_HIDDEN int vbi_all_finite(size_t n, const double *x);

#endif /* VBI_BRIDGE_CORE_H */
