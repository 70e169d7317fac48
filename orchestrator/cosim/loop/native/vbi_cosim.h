/*
 * vbi_cosim.h - the compiled co-simulation loop of the vbi-cosim master.
 *
 * One exchange interval [t_n, t_n + h] of a fixed-step scheme (Jacobi, Gauss-Seidel,
 * iterative with rollback and Aitken relaxation), the settle sweep along the declared
 * direct feedthrough, the finiteness checks, the interface history and the recording at
 * the output interval, for any FMI 2.0 co-simulation FMU: every FMI call goes through
 * the function pointers and component handles in VbiFmu.
 *
 * The Python side (orchestrator/cosim/loop/master.py, native/abi.py) loads and initialises the
 * FMUs, fills one VbiCosim with the precomputed tables (connection groups, settle
 * levels, stencil weights) and caller-owned buffers, and calls the functions below.
 * Nothing here allocates, and there is no global mutable state: everything lives in
 * the caller's VbiCosim. A function returns VBI_OK (0) or an outcome code, with the
 * details (time, FMU, FMI function, status, connection or column) in VbiCosim.error,
 * from which the Python side raises its typed errors.
 *
 * Arrays of value and slope weights are laid out [available - 1][connection][row] (C
 * order), with available = 1..VBI_HISTORY history values and rows of the stack
 * ([row][connection]): row 0 is the newest value (y_{n+1} of a source already stepped,
 * or an iterate), rows 1..3 are y_n, y_{n-1}, y_{n-2}.
 */
#ifndef VBI_COSIM_H
#define VBI_COSIM_H

#include <stddef.h>
#include <stdint.h>

#include "fmi2FunctionTypes.h"
#include "fmi3FunctionTypes.h"

#if defined(_WIN32)
#define VBI_COSIM_EXPORT __declspec(dllexport)
#else
#define VBI_COSIM_EXPORT __attribute__((visibility("default")))
#endif

/* Bump when VbiCosim, VbiFmu, VbiGroup or VbiError change: the Python mirror checks it. */
#define VBI_COSIM_ABI 11
/* History values kept per connection: y_n, y_{n-1}, y_{n-2} (extrapolation order <= 2). */
#define VBI_HISTORY 3
#define VBI_ROWS (VBI_HISTORY + 1)
#define VBI_MESSAGE 200

enum VbiScheme { VBI_JACOBI = 0, VBI_GAUSS_SEIDEL = 1, VBI_ITERATIVE = 2 };

/* The FMI function an error came from (VbiError.function). */
enum VbiFunction {
    VBI_F_NONE = 0,
    VBI_F_GET_REAL,
    VBI_F_SET_REAL,
    VBI_F_GET_INTEGER,
    VBI_F_GET_BOOLEAN,
    VBI_F_SET_REAL_INPUT_DERIVATIVES,
    VBI_F_DO_STEP,
    VBI_F_GET_FMU_STATE,
    VBI_F_SET_FMU_STATE,
    VBI_F_FREE_FMU_STATE,
    VBI_F_SET_INTEGER,
    VBI_F_SET_BOOLEAN,
    VBI_F_GET_TYPED,
    VBI_F_SET_TYPED
};

/* What went wrong (VbiError.outcome and the return value of every function). */
enum VbiOutcome {
    VBI_OK = 0,
    VBI_FMI_STATUS,          /* an FMI function returned worse than fmi2Warning: fmu, function, status */
    VBI_NONFINITE_INTERFACE, /* a connection's source value after settling: index = connection, value */
    VBI_NONFINITE_ITERATION, /* an iterate of the iterative scheme: index = connection */
    VBI_NONFINITE_RECORD,    /* a recorded value: index = column, value */
    VBI_NOT_CONVERGED,       /* iterative scheme: iterations, residual */
    VBI_RECORD_FULL,         /* more output rows than row_capacity */
    VBI_BAD_PLAN,            /* a table or pointer is invalid: message */
    VBI_ENERGY_RESIDUAL,     /* interface energy residual over the limit: index = contact, value, residual */
    VBI_ERROR_ESTIMATE       /* local error estimate over the limit: index = connection, residual */
};

/* Interface energy (docs/coupling.md): per contact e, energy[VBI_ENERGY * e + ...]. */
enum { VBI_E_BRIDGE = 0, VBI_E_VEHICLE, VBI_E_ABS, VBI_E_P_BRIDGE, VBI_E_P_VEHICLE, VBI_E_LOADED, VBI_ENERGY };

/* Per-variable type of a record group. */
/* The types of the values the loop carries; VBI_FLOAT32 .. VBI_UINT64 are FMI 3.0's (through
 * VbiFmu.get_typed / set_typed; 64-bit integers are exact up to 2^53 as doubles). */
enum VbiType {
    VBI_REAL = 0,
    VBI_INTEGER = 1,
    VBI_BOOLEAN = 2,
    VBI_FLOAT32 = 3,
    VBI_INT8 = 4,
    VBI_UINT8 = 5,
    VBI_INT16 = 6,
    VBI_UINT16 = 7,
    VBI_UINT32 = 8,
    VBI_INT64 = 9,
    VBI_UINT64 = 10,
    VBI_N_TYPES = 11
};

/* Get or set values of an FMI 3.0 type (VBI_FLOAT32 .. VBI_UINT64) as doubles. */
typedef fmi2Status VbiGetTypedTYPE(fmi2Component c, int32_t type, const fmi2ValueReference vr[], size_t n,
                                   double value[]);
typedef fmi2Status VbiSetTypedTYPE(fmi2Component c, int32_t type, const fmi2ValueReference vr[], size_t n,
                                   const double value[]);

/* One FMU instance: its component and the FMI functions the loop calls. A function the
 * plan does not need may be NULL (checked by vbi_cosim_validate). */
typedef struct {
    fmi2Component component;
    fmi2GetRealTYPE *get_real;
    fmi2SetRealTYPE *set_real;
    fmi2GetIntegerTYPE *get_integer;
    fmi2GetBooleanTYPE *get_boolean;
    fmi2SetRealInputDerivativesTYPE *set_real_input_derivatives;
    fmi2DoStepTYPE *do_step;
    fmi2GetFMUstateTYPE *get_fmu_state;
    fmi2SetFMUstateTYPE *set_fmu_state;
    fmi2FreeFMUstateTYPE *free_fmu_state;
    fmi2SetIntegerTYPE *set_integer; /* Integer and Enumeration connections */
    fmi2SetBooleanTYPE *set_boolean; /* Boolean connections */
    VbiGetTypedTYPE *get_typed;      /* FMI 3.0 Float32 and sized integers (cosim_fmi3.c) */
    VbiSetTypedTYPE *set_typed;
} VbiFmu;

/* An FMI 3.0 instance behind the FMI 2.0 signatures of VbiFmu (cosim_fmi3.c): the component
 * of such an FMU is a VbiFmi3, its functions are vbi_cosim_fmi3_*. Not part of VbiCosim (the
 * Python side keeps it alive), so the ABI number is unchanged. */
typedef struct {
    void *instance; /* fmi3Instance */
    fmi3GetFloat64TYPE *get_float64;
    fmi3SetFloat64TYPE *set_float64;
    fmi3GetInt32TYPE *get_int32;
    fmi3GetBooleanTYPE *get_boolean;
    fmi3DoStepTYPE *do_step;
    fmi3GetFMUStateTYPE *get_fmu_state;
    fmi3SetFMUStateTYPE *set_fmu_state;
    fmi3FreeFMUStateTYPE *free_fmu_state;
    fmi3SetInt32TYPE *set_int32;
    fmi3SetBooleanTYPE *set_boolean;
    fmi3GetFloat32TYPE *get_float32;
    fmi3SetFloat32TYPE *set_float32;
    fmi3GetInt8TYPE *get_int8;
    fmi3SetInt8TYPE *set_int8;
    fmi3GetUInt8TYPE *get_uint8;
    fmi3SetUInt8TYPE *set_uint8;
    fmi3GetInt16TYPE *get_int16;
    fmi3SetInt16TYPE *set_int16;
    fmi3GetUInt16TYPE *get_uint16;
    fmi3SetUInt16TYPE *set_uint16;
    fmi3GetUInt32TYPE *get_uint32;
    fmi3SetUInt32TYPE *set_uint32;
    fmi3GetInt64TYPE *get_int64;
    fmi3SetInt64TYPE *set_int64;
    fmi3GetUInt64TYPE *get_uint64;
    fmi3SetUInt64TYPE *set_uint64;
} VbiFmi3;

/* One FMI call on one FMU: n value references and, per reference, the connection (or,
 * for record groups, the column) its value belongs to. n = 0: no call. */
typedef struct {
    int32_t fmu;
    int32_t n;
    const fmi2ValueReference *vrs;
    const int32_t *index;
    /* Connection groups: the type of each reference (enum VbiType; NULL: all Real). Integer,
     * Enumeration and Boolean values travel through the loop as doubles (exact), held over the
     * interval (extrapolation order 0). */
    const int32_t *types;
} VbiGroup;

typedef struct {
    int32_t outcome;  /* enum VbiOutcome */
    int32_t function; /* enum VbiFunction */
    int32_t status;   /* the fmi2Status returned */
    int32_t fmu;      /* FMU index, -1 if none */
    int32_t index;    /* connection or column, -1 if none */
    int32_t iterations;
    double time;     /* simulation time of the failing call or check, s */
    double value;    /* the non-finite value */
    double residual; /* iterative: the last residual */
    char message[VBI_MESSAGE];
} VbiError;

typedef struct {
    /* -- what the caller configures once (read-only to the loop) ----------------------- */
    int32_t abi;    /* VBI_COSIM_ABI */
    int32_t scheme; /* enum VbiScheme */
    int32_t n_fmus;
    int32_t n_conn;
    const VbiFmu *fmus; /* [n_fmus] */

    /* Per FMU (arrays of n_fmus groups, group k belongs to FMU k; n = 0 if none). */
    const VbiGroup *sources;     /* every connection the FMU is the source of */
    const VbiGroup *targets;     /* every connection the FMU is the target of */
    const VbiGroup *gradients;   /* gradient inputs (dFz), index = the connection whose slope */
    const VbiGroup *derivatives; /* targets whose slope goes through fmi2SetRealInputDerivatives */

    /* The settle sweep: level l reads the groups level_groups[src_start[l] ..
     * + src_count[l]) and then sets [tgt_start[l] .. + tgt_count[l]). When loop is set,
     * the last level is an algebraic loop, swept up to loop_passes times until no source
     * value changes by more than loop_tolerance relative. level_reuse[g] = 1: after a
     * Gauss-Seidel advance, level group g takes the values its FMU's sources gave right
     * after its step (stack row 0), which nothing can have changed since. */
    int32_t n_levels;
    int32_t n_level_groups;
    int32_t loop;
    int32_t loop_passes;
    double loop_tolerance;
    const int32_t *level_src_start, *level_src_count, *level_tgt_start, *level_tgt_count;
    const VbiGroup *level_groups;
    const int32_t *level_reuse;

    /* Gauss-Seidel: the FMUs in stepping order, and per FMU whether a later FMU
     * interpolates its new outputs (read them right after its step). */
    const int32_t *order;       /* [n_fmus] */
    const int32_t *feeds_later; /* [n_fmus] */

    /* Stencil weights, [VBI_HISTORY][n_conn][VBI_ROWS] (a connection's four weights
     * together): the input value over the interval (mean, or the value at t_n where a
     * slope is passed) and h times its slope. */
    const double *value_weights;
    const double *slope_weights;
    /* Iterative: the first estimate of y_{n+1}, [VBI_HISTORY][VBI_HISTORY][n_conn] over
     * y_n, y_{n-1}, y_{n-2}. */
    const double *end_weights;
    const int32_t *held;    /* [n_conn] 1: the input is its source's value at t_n (sample = start) */
    int32_t skip_unchanged; /* Jacobi, Gauss-Seidel: no fmi2SetReal for inputs that settling left equal */
    int32_t max_iterations;
    double tolerance;  /* iterative: largest residual relative to each variable's running max |y| */
    double relaxation; /* iterative: initial Aitken factor */

    double t0; /* start time, s: t_n = t0 + n h */
    double h;  /* exchange step, s */

    /* Recording: every `every` steps one row of n_columns values into data; a column
     * is either column_from_conn[c] >= 0 (that connection's settled source value, which
     * nothing has changed since it was read) or read by one of the record groups
     * (record_types[g]: enum VbiType). */
    int32_t n_columns;
    int32_t every;
    int64_t row_capacity;
    int32_t n_record_groups;
    const VbiGroup *record_groups;
    const int32_t *record_types;
    const int32_t *column_from_conn; /* [n_columns] */

    /* -- caller-owned buffers the loop writes ------------------------------------------ */
    double *y;            /* [n_conn] source values at the current communication point */
    double *stack;        /* [VBI_ROWS][n_conn] */
    double *scale;        /* [n_conn] running max |y| */
    double *scratch;      /* [9 n_conn + max_group] */
    fmi2FMUstate *states; /* [n_fmus]: the iterative scheme's saved states */
    int32_t *iscratch;    /* [max_group]: integer values, derivative orders */
    int32_t max_group;    /* largest n of any group */
    double *data;         /* [row_capacity][n_columns] */
    int32_t *iterations;  /* [stats_capacity] per step, iterative */
    double *residuals;    /* [stats_capacity] */
    int64_t stats_capacity;

    /* -- progress, written by the loop ---------------------------------------------------- */
    int64_t n;         /* exchange steps done */
    int64_t rows;      /* rows recorded */
    int32_t available; /* history values, 0..VBI_HISTORY */
    int32_t valid;     /* set by vbi_cosim_validate */
    VbiError error;

    /* -- interface energy (docs/coupling.md; n_energy = 0: none) ----------------------------
     * Contact e couples connections energy_conn[3 e ..]: fz (vehicle Fz -> bridge Fz),
     * duz (bridge duz -> vehicle duz) and dduz (bridge dduz -> vehicle dduz, -1 if none).
     * At every communication point t_{n+1} the power each side saw at the end of the
     * interval: the bridge P_b = (its Fz input + h times its slope) * duz_{n+1} (settled);
     * the vehicle P_v = Fz_{n+1} (settled) * (its duz input + h * its dduz input), the
     * elastic contact velocity of its surface polynomial uz + duz tau + dduz tau^2/2.
     * Trapezoid sums over the run: W_b, W_v, A = int |P_b|; residual |W_b - W_v| / A. With
     * energy_limit > 0 a contact that has carried a load (P_b != 0) for more than
     * energy_warmup seconds (the sum of the intervals since its first load: a time, so a
     * coarse step cannot outrun it) whose residual exceeds the limit stops the run
     * (VBI_ENERGY_RESIDUAL); the end of the run is checked again by the caller. */
    int32_t n_energy;
    double energy_warmup;
    const int32_t *energy_conn; /* [n_energy][3] */
    double energy_limit;
    double *energy;      /* [n_energy][VBI_ENERGY], written */
    double *inputs;      /* [2][n_conn]: each input's value over the current interval, h times its slope */
    double *energy_rows; /* [row_capacity][n_energy + 1]: residual per contact and in total, per row */

    /* -- a last interval shorter than h (it ends at the stop time) ------------------------
     * last_step > 0: the run has last_step intervals, the last one ends at t_last (< t0 +
     * last_step h) instead of t0 + last_step h, and its end is recorded whatever `every`.
     * 0: every interval is h long (t_last unused). */
    int64_t last_step;
    double t_last;

    /* -- local error estimate (docs/coupling.md) --------------------------------------------
     * Per interval, once the history is full (and not over a shorter last interval):
     * max over the connections not held (held[j] = 0: the master extrapolates them) of
     * |y_{n+1,j} - P_j(t_{n+1})| / max(scale_j, |y_{n+1,j}|), P the connection's
     * extrapolation from y_n, y_{n-1}, y_{n-2} (end_weights): how well the exchanged
     * signals are predicted at this step. error_limit > 0 stops a run over it
     * (VBI_ERROR_ESTIMATE); error_rows[row] is the largest estimate since the last row. */
    double error_limit;
    double error_estimate_max; /* written: over the run */
    double error_max_time;     /* written: when */
    int32_t error_max_index;   /* written: the connection, -1 before any estimate */
    double error_since_row;    /* written */
    double *error_rows;        /* [row_capacity] */

    /* -- adaptive exchange steps (docs/coupling_error.md; cosim_adaptive.c) ----------------
     * adaptive = 0: fixed steps, nothing below is read. adaptive = 1: every interval's
     * length is chosen by the step controller from the local error estimate (settled
     * value against the prediction its target used: the master's extrapolation for a
     * connection not held, the target's own Taylor polynomial y + h y' + h^2/2 y'' for a
     * held one with derivative partners taylor[2 j], taylor[2 j + 1] (-1: none; no
     * partner: not estimated)), relative to the largest magnitude so far of its family
     * (scale_group[j]: connections sharing a scale, 0..n_conn - 1). With rollback (every
     * FMU can get and set its state) an interval over step_tolerance is rejected, the
     * FMUs restored and the interval retried shorter, down to min_step, where it is
     * accepted and counted (over_tolerance); without rollback it is accepted and the
     * next interval is shorter. Intervals are cut to end exactly on every output time
     * t0 + k output_interval (k = 1 .. n_outputs - 1) and on t_stop (output n_outputs),
     * where a row is recorded (row_times). The stencils are the Lagrange weights over
     * the history's real times (hist_t), written per interval into step_weights. h is
     * the largest step (max_step) and the first is h_first. */
    int32_t adaptive;
    int32_t rollback;
    double step_tolerance;
    double min_step;
    double h_first;
    double output_interval;
    double t_stop;
    int64_t n_outputs;
    const int32_t *orders;      /* [n_conn] extrapolation order 0..2 */
    const int32_t *interp;      /* [n_conn] 1: interpolated (its source steps first) */
    const int32_t *carries;     /* [n_conn] 1: value at t_n and a slope (gradient or input derivative) */
    const int32_t *taylor;      /* [n_conn][2] */
    const int32_t *scale_group; /* [n_conn] */
    double *step_weights;       /* [3][n_conn][VBI_ROWS]: value, slope, end weights of the interval, written */
    double *row_times;          /* [row_capacity]: the time of every recorded row, written (also fixed steps) */
    /* written by the loop */
    double t;                        /* the current communication point */
    double h_now;                    /* the length of the interval being stepped */
    double h_next;                   /* the controller's next step */
    double err_prev;                 /* the error of the last accepted interval (PI controller) */
    double hist_t[VBI_HISTORY];      /* t_n, t_{n-1}, t_{n-2} of the history rows 1..3 */
    int64_t next_output;             /* k of the next output time */
    int64_t rejected;                /* intervals rejected and retried */
    int64_t over_tolerance;          /* intervals accepted over step_tolerance (at min_step, or no rollback) */
    double h_min_taken, h_max_taken; /* shortest and longest accepted interval */
    int32_t done;                    /* t_stop reached */

    /* -- the vehicle's own contact velocity (implicit contacts; energy_reads NULL: none) ----
     * A vehicle that declares contact[k].duz_used (the elastic surface velocity its contact
     * law used at the end of the interval) has it read after every interval (energy_reads,
     * per FMU, index = contact e) into energy_used[e]; where bit 0 of energy_read[e] is set,
     * the vehicle-side power is Fz_{n+1} * energy_used[e] instead of Fz_{n+1} * (duz + h dduz).
     * A vehicle that also declares contact[k].work_error (the work the contact force's
     * variation within the interval did on the deck surface, which the held interval mean
     * leaves out) has it read into energy_used[n_energy + e] (bit 1) and added to W_v. */
    const VbiGroup *energy_reads; /* [n_fmus] */
    const int32_t *energy_read;   /* [n_energy]: bit 0 duz_used, bit 1 work_error */
    double *energy_used;          /* [2 n_energy], written */

    /* -- recorded Reals read with the settle sweep (NULL: none) -------------------------
     * On a step that records, a source level group g with level_records[g].n > 0 is read
     * with one fmi2GetReal of level_records[g]: its first level_groups[g].n references are
     * g's own (into y), the others a record group's (index = column, into the row being
     * recorded); nothing sets an input of that FMU later in the step. record_merged[r] = 1:
     * record group r is one of them, so the row of such a step does not read it again (the
     * row at t0 and adaptive steps read every record group). */
    const VbiGroup *level_records; /* [n_level_groups] */
    const int32_t *record_merged;  /* [n_record_groups] */
} VbiCosim;

/* sizeof(VbiCosim), for the Python mirror's check. */
VBI_COSIM_EXPORT size_t vbi_cosim_size(void);
VBI_COSIM_EXPORT int32_t vbi_cosim_abi(void);

/* Check every table, index and pointer the plan uses; VBI_BAD_PLAN with a message. */
VBI_COSIM_EXPORT int32_t vbi_cosim_validate(VbiCosim *p);

/* Make every connected input equal to its source's current output (no history). */
VBI_COSIM_EXPORT int32_t vbi_cosim_settle(VbiCosim *p, double time);

/* After initialisation: settle at t0, check, start the history. */
VBI_COSIM_EXPORT int32_t vbi_cosim_start(VbiCosim *p);

/* Record one row at `time` (the row at t0; the loop records the others itself). */
VBI_COSIM_EXPORT int32_t vbi_cosim_record(VbiCosim *p, double time);

/* Advance up to `steps` exchange intervals, recording every `every` steps (adaptive:
 * up to `steps` accepted intervals or until t_stop, recording at the output times). */
VBI_COSIM_EXPORT int32_t vbi_cosim_run(VbiCosim *p, int64_t steps);

#endif
