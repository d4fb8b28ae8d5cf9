/* One co-simulation step of every FMU, called by the master's loop once per step
 * (orchestrator/cosim/stepping.py compiles and loads this file; docs/master.md, "Stepping").
 *
 * For each FMU in the system's order: gather its inputs from the bus, fmi2SetReal them,
 * fmi2DoStep over [t, t + h], fmi2GetReal its outputs into the bus. The same calls, in the same
 * order, with the same values as the master's Python path makes through ctypes (one set of three
 * per FMU); only the loop around them is C, so the two paths give bit-identical runs.
 *
 * Gauss-Seidel: inputs are gathered from the bus as the FMUs before have just written it.
 * Jacobi: the bus is copied first and every input is gathered from the copy (the values at t).
 *
 * f16sim_fly flies a block of such steps without returning to the master: the C twin of
 * fly_block.py (its docstring says what a block does, step by step), on the FMI path's bus.
 *
 * Only FMI 2.0 functions of the FMUs are called, through the pointers their host (fmpy) loaded:
 * nothing here depends on how an FMU is built. No Python API: a plain C library.
 */
#include <stddef.h>
#include <string.h>

typedef int (*fmi2_set_or_get_real)(void *component, const unsigned int *refs, size_t n, double *values);
typedef int (*fmi2_do_step)(void *component, double t, double h, int no_set_fmu_state_prior);

#define FMI2_WARNING 1 /* a status above it is a failure */

/* What the loop needs of one FMU; filled once per run by stepping.py (FmuCalls). */
typedef struct {
    void *component;
    fmi2_set_or_get_real set_real;
    fmi2_do_step do_step;
    fmi2_set_or_get_real get_real;
    size_t n_inputs;
    const unsigned int *input_refs;
    const ptrdiff_t *input_sources; /* bus position of each input's source */
    double *input_values;           /* n_inputs doubles: the gathered inputs */
    const unsigned int *output_refs;
    size_t n_live;                  /* outputs read every step: a prefix of output_refs */
    size_t n_outputs;               /* read on recorded steps: all of them */
    ptrdiff_t output_first;         /* bus position of the first output */
} f16sim_fmu_calls;

/* The calls of an FMU, in the order they are made. */
enum { CALL_SET_REAL = 0, CALL_DO_STEP = 1, CALL_GET_REAL = 2, CALLS_PER_FMU = 3 };

/* The system: its FMUs in stepping order, the bus every output is read into, and a buffer of the
 * bus's size for Jacobi's copy (stepping.py, SystemCalls). */
typedef struct {
    const f16sim_fmu_calls *fmus;
    size_t n_fmus;
    double *bus;
    double *copy;
    size_t bus_size;
    int jacobi;
} f16sim_system;

/* A block of steps (stepping.py, Flight; fly_block.py names every field's meaning). */
typedef struct {
    double t0;
    double h;
    ptrdiff_t first;               /* steps first .. last - 1 */
    ptrdiff_t last;
    ptrdiff_t decimation;
    size_t n_commands;
    const ptrdiff_t *command_positions;
    const double *command_values;  /* per step from `first`, n_commands values */
    size_t n_checks;
    const ptrdiff_t *check_positions;
    const double *below;
    const double *above;
    const signed char *inclusive;
    size_t n_columns;              /* signals recorded */
    const ptrdiff_t *sources;      /* their bus positions */
    double *block;                 /* (1 + n_columns) rows of block_columns samples */
    size_t block_columns;
    ptrdiff_t *state;              /* step, samples in the block, detail (fly_block.py) */
    const volatile int *interrupted;
    int stop_on_nan;
} f16sim_flight;

/* Outcomes of f16sim_fly (fly_block.py's) and the positions in `state`. */
enum { FLY_DONE = 0, FLY_FAILED = 1, FLY_STOPPED = 2, FLY_NAN = 3, FLY_INTERRUPTED = 4 };
enum { STATE_STEP = 0, STATE_ROWS = 1, STATE_DETAIL = 2 };

/* The layout of the three structs as this compiler lays them out: per struct its name and size,
 * then each field's name, offset and size, in declaration order. stepping.py holds its ctypes
 * mirrors (FmuCalls, SystemCalls, Flight) to it before the first step and refuses the stepper if they
 * differ: a mirror out of step with this file would hand the loop wrong addresses. */
typedef struct {
    const char *name;
    size_t offset; /* 0 for a struct */
    size_t size;
} f16sim_layout_entry;

#define LAYOUT_STRUCT(type) {#type, 0, sizeof(type)}
#define LAYOUT_FIELD(type, field) {#field, offsetof(type, field), sizeof(((type *)0)->field)}

static const f16sim_layout_entry layout[] = {
    LAYOUT_STRUCT(f16sim_fmu_calls),
    LAYOUT_FIELD(f16sim_fmu_calls, component),
    LAYOUT_FIELD(f16sim_fmu_calls, set_real),
    LAYOUT_FIELD(f16sim_fmu_calls, do_step),
    LAYOUT_FIELD(f16sim_fmu_calls, get_real),
    LAYOUT_FIELD(f16sim_fmu_calls, n_inputs),
    LAYOUT_FIELD(f16sim_fmu_calls, input_refs),
    LAYOUT_FIELD(f16sim_fmu_calls, input_sources),
    LAYOUT_FIELD(f16sim_fmu_calls, input_values),
    LAYOUT_FIELD(f16sim_fmu_calls, output_refs),
    LAYOUT_FIELD(f16sim_fmu_calls, n_live),
    LAYOUT_FIELD(f16sim_fmu_calls, n_outputs),
    LAYOUT_FIELD(f16sim_fmu_calls, output_first),
    LAYOUT_STRUCT(f16sim_system),
    LAYOUT_FIELD(f16sim_system, fmus),
    LAYOUT_FIELD(f16sim_system, n_fmus),
    LAYOUT_FIELD(f16sim_system, bus),
    LAYOUT_FIELD(f16sim_system, copy),
    LAYOUT_FIELD(f16sim_system, bus_size),
    LAYOUT_FIELD(f16sim_system, jacobi),
    LAYOUT_STRUCT(f16sim_flight),
    LAYOUT_FIELD(f16sim_flight, t0),
    LAYOUT_FIELD(f16sim_flight, h),
    LAYOUT_FIELD(f16sim_flight, first),
    LAYOUT_FIELD(f16sim_flight, last),
    LAYOUT_FIELD(f16sim_flight, decimation),
    LAYOUT_FIELD(f16sim_flight, n_commands),
    LAYOUT_FIELD(f16sim_flight, command_positions),
    LAYOUT_FIELD(f16sim_flight, command_values),
    LAYOUT_FIELD(f16sim_flight, n_checks),
    LAYOUT_FIELD(f16sim_flight, check_positions),
    LAYOUT_FIELD(f16sim_flight, below),
    LAYOUT_FIELD(f16sim_flight, above),
    LAYOUT_FIELD(f16sim_flight, inclusive),
    LAYOUT_FIELD(f16sim_flight, n_columns),
    LAYOUT_FIELD(f16sim_flight, sources),
    LAYOUT_FIELD(f16sim_flight, block),
    LAYOUT_FIELD(f16sim_flight, block_columns),
    LAYOUT_FIELD(f16sim_flight, state),
    LAYOUT_FIELD(f16sim_flight, interrupted),
    LAYOUT_FIELD(f16sim_flight, stop_on_nan),
};

/* The layout table and (in *n) its number of entries. */
__attribute__((visibility("default")))
const f16sim_layout_entry *f16sim_stepper_layout(size_t *n)
{
    *n = sizeof layout / sizeof layout[0];
    return layout;
}

/* Step every FMU over [t, t + h]; on a recorded step read all outputs, else the live ones.
 * Returns -1 when every call returned fmi2OK or fmi2Warning, else CALLS_PER_FMU * k + call of the
 * first call that failed (the FMUs after it are not stepped). Exported, as f16sim_stepper_layout
 * is: the library is compiled with -fvisibility=hidden (fmus/native.py), so nothing else of it is. */
__attribute__((visibility("default")))
int f16sim_step_all(const f16sim_system *s, double t, double h, int recorded)
{
    const double *source = s->bus;
    if (s->jacobi) {
        memcpy(s->copy, s->bus, s->bus_size * sizeof(double));
        source = s->copy;
    }
    for (size_t k = 0; k < s->n_fmus; k++) {
        const f16sim_fmu_calls *f = &s->fmus[k];
        if (f->n_inputs) {
            for (size_t i = 0; i < f->n_inputs; i++)
                f->input_values[i] = source[f->input_sources[i]];
            if (f->set_real(f->component, f->input_refs, f->n_inputs, f->input_values) > FMI2_WARNING)
                return (int)(CALLS_PER_FMU * k + CALL_SET_REAL);
        }
        if (f->do_step(f->component, t, h, 1) > FMI2_WARNING)
            return (int)(CALLS_PER_FMU * k + CALL_DO_STEP);
        size_t n_read = recorded ? f->n_outputs : f->n_live;
        if (n_read && f->get_real(f->component, f->output_refs, n_read, s->bus + f->output_first) > FMI2_WARNING)
            return (int)(CALLS_PER_FMU * k + CALL_GET_REAL);
    }
    return -1;
}

/* Fly the steps f->first .. f->last - 1 of the system (fly_block.py, step by step); return the
 * outcome, FLY_DONE when every step was flown. */
__attribute__((visibility("default")))
int f16sim_fly(const f16sim_system *s, const f16sim_flight *f)
{
    ptrdiff_t *state = f->state;
    ptrdiff_t row = state[STATE_ROWS];
    for (ptrdiff_t k = f->first; k < f->last; k++) {
        state[STATE_STEP] = k;
        if (*f->interrupted)
            return FLY_INTERRUPTED;
        double t = f->t0 + (double)k * f->h;
        const double *commands = f->command_values + (size_t)(k - f->first) * f->n_commands;
        for (size_t c = 0; c < f->n_commands; c++)
            s->bus[f->command_positions[c]] = commands[c];
        int recorded = (k + 1) % f->decimation == 0;
        int failed = f16sim_step_all(s, t, f->h, recorded);
        if (failed >= 0) {
            state[STATE_DETAIL] = failed;
            return FLY_FAILED;
        }
        if (recorded) {
            double *sample = f->block + row;
            int nan = 0;
            sample[0] = f->t0 + (double)(k + 1) * f->h;
            for (size_t c = 0; c < f->n_columns; c++) {
                double value = s->bus[f->sources[c]];
                sample[(c + 1) * f->block_columns] = value;
                nan |= value != value;
            }
            state[STATE_ROWS] = ++row;
            if (nan && f->stop_on_nan)
                return FLY_NAN;
        }
        for (size_t i = 0; i < f->n_checks; i++) {
            double value = s->bus[f->check_positions[i]];
            int hit = f->inclusive[i] ? (value <= f->below[i] || value >= f->above[i])
                                      : (value < f->below[i] || value > f->above[i]);
            if (hit) {
                state[STATE_DETAIL] = (ptrdiff_t)i;
                return FLY_STOPPED;
            }
        }
    }
    state[STATE_STEP] = f->last;
    return FLY_DONE;
}
