/* What the parts of the f16sim export library's bridge share (bridge.c says what the bridge does).
 *
 * The bridge is one shared library compiled from four files, one per job:
 *   bridge.c            the FMI 2.0 functions the loader forwards to (the table f16sim_bridge_open returns);
 *   bridge_instances.c  an instance's life: the FMU's Python class found, its slave made, reset, freed;
 *   bridge_log.c        messages to the host's logger, and a Python failure reported as one;
 *   bridge_python.c     the interpreter's lifetime: started for a C host, finalised at exit.
 * The functions below are hidden (-fvisibility=hidden): each FMU's copy of the bridge keeps its own.
 */
#ifndef F16SIM_BRIDGE_INTERNAL_H
#define F16SIM_BRIDGE_INTERNAL_H

#define _GNU_SOURCE  /* RTLD_DEFAULT */
#include "fmi2FunctionTypes.h"
#include "f16sim_bridge.h"

/* One binary for every CPython from F16SIM_PYTHON_MINIMUM_MINOR on: only the limited C API of
 * that version is used (its stable ABI; the compiler refuses anything else), so no structure whose
 * layout changes between Python versions is touched (see initialize_python for the one exception). */
#define Py_LIMITED_API (0x03000000 | (F16SIM_PYTHON_MINIMUM_MINOR << 16))
#define PY_SSIZE_T_CLEAN
#include <Python.h>
#include <dlfcn.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#if Py_LIMITED_API < 0x030C0000
/* In the stable ABI from 3.12 on; exported with this same signature since 3.9. */
PyAPI_FUNC(PyObject*) PyObject_VectorcallMethod(PyObject* name, PyObject* const* args, size_t nargsf,
                                                PyObject* kwnames);
#endif

#define EXPORT __attribute__((visibility("default")))

typedef struct Instance {
    char* name;
    char* resources;  /* the resources folder, a plain path */
    fmi2CallbackFunctions callbacks;
    int logging_on;
    char** categories;
    size_t n_categories;
    PyObject* slave_class;
    PyObject* slave;
    PyObject* log_queue;
    PyObject* strings;  /* the bytes behind the last fmi2GetString answer */
    PyObject** real_names;  /* value reference -> attribute name (new references), or NULL */
    size_t n_real_names;
    PyObject* slave_dict;  /* the slave's instance dictionary (new reference), with real_names */
    PyObject* settable;  /* the names of the variables that can be set now (the slave's _settable set) */
    /* The slave's values block (fmus/common/exchange.py): its Real inputs and outputs as C
     * doubles, held (PyObject_GetBuffer) from the slave's making to its release, with the slot of
     * each value reference (-1: none) and the byte per slot that says it can be set now. */
    Py_buffer values_view, settable_view;
    int has_block;  /* both views held */
    double* values;
    const unsigned char* settable_slots;
    Py_ssize_t n_slots;
    Py_ssize_t* real_slots;  /* value reference -> slot, or -1 */
    size_t n_real_slots;
    PyObject* instantiated_state;  /* _get_fmu_state() right after construction, or NULL */
    double last_successful_time;
    int wants_to_terminate;
    struct Instance* next_live;  /* the list of live instances (live_instances) */
} Instance;

/* bridge_python.c */
extern int we_own_python;  /* the bridge started the interpreter (a C host) */
int python_gone(void);
void keep_finalizer_last(void);
void describe_running_python(const char* executable, char* text, size_t size);
int start_python(const char* executable, char* error, size_t error_size);

/* bridge_log.c */
char* copy_text(const char* text);
const char* utf8(PyObject* text);
void log_message(const Instance* inst, fmi2Status status, const char* category, const char* text);
void flush_log(Instance* inst);
fmi2Status fail(Instance* inst, const char* call, const char* advice);

/* bridge_instances.c */
fmi2Component instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                          fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                          fmi2Boolean visible, fmi2Boolean loggingOn);
void free_instance(fmi2Component c);
int create_slave(Instance* inst);
int restore_instantiated_state(Instance* inst);
PyObject* real_name(const Instance* inst, fmi2ValueReference vr);
int direct_real_access(const Instance* inst, const fmi2ValueReference vr[], size_t n);
int direct_real_write(const Instance* inst, const fmi2ValueReference vr[], size_t n);
int block_read(const Instance* inst, const fmi2ValueReference vr[], size_t n);
int block_write(const Instance* inst, const fmi2ValueReference vr[], size_t n);

#endif
