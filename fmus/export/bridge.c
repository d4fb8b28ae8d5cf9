/* The FMI 2.0 co-simulation functions of an f16sim FMU, calling its Python class (README.md here).
 *
 * The FMU's Python side is a pythonfmu `Fmi2Slave` subclass (fmus/common/fmi_frame.py); this file
 * drives it through the same methods pythonfmu's own export library calls (setup_experiment,
 * do_step, get_real, ..., _get_fmu_state), so the Python code is the same for both libraries.
 * What differs is the lifetime of Python and the meaning of failures:
 *
 * - Python is never finalised from a destructor. If the host already runs Python (fmpy,
 *   libcosimpy), the host owns it and the bridge never finalises it; a call after the owner
 *   finalised it (a host freeing instances from its own exit handlers) touches no Python. If the
 *   bridge started it (a C host), it did so once per process (a lock shared by the bridges of all
 *   FMUs), on a thread of its own that ends it too, whichever host threads use it; an exit
 *   handler has that thread finalise it, registered again whenever the set of loaded modules grew:
 *   exit handlers run last-registered first, so Python is finalised while every extension module
 *   it loaded (scipy's, with C++ static destructors of their own) is still intact, the same order
 *   as in the `python` program. After that no FMI call touches Python any more.
 * - A Python exception fails that call with fmi2Error and a logged message; the instance stays
 *   whole (pythonfmu 0.7.0 frees the instance's objects and answers fmi2Fatal, then frees them
 *   again in fmi2FreeInstance). A KeyboardInterrupt raised inside the FMU's code is re-delivered
 *   to a Python host with PyErr_SetInterrupt, so its Ctrl-C handling sees it.
 * - exit_initialization_mode() returning False means the parameters were refused: fmi2Error.
 * - Warnings and errors reach the host's logger whatever loggingOn says; messages with status OK
 *   only with loggingOn (and, if fmi2SetDebugLogging named categories, only those).
 * - The module is imported once and its class taken from it; its file is not executed again and
 *   no reference the bridge does not own is released.
 * - fmi2GetReal/fmi2SetReal of the Real inputs and outputs read and write the slave's values
 *   block (fmus/common/exchange.py: C doubles, one slot per variable), whose memory the bridge
 *   holds from the slave's making to fmi2FreeInstance: a C array access per value, no Python and
 *   no lock taken (FMI 2.0 calls on one instance never overlap). A write goes there only while
 *   the slave's byte of that slot says it can be set (`_settable_slots`, kept by the frame with
 *   its FMI state machine), else the slave's set_real refuses it and says why. The other Real
 *   variables (parameters) are read and written in the slave's instance dictionary when it
 *   publishes which attribute each value reference is (`_real_names`, fmus/common/fmi_frame.py),
 *   one look-up without a Python call; a name not there falls back to getattr/setattr.
 * - fmi2DoStep calls do_step with the method name interned once and the arguments on the stack.
 * - fmi2Reset sets the FMU state taken at the end of fmi2Instantiate (the state the FMU's
 *   fmi2GetFMUstate gives; the FMUs declare canGetAndSetFMUstate, so it is the whole dynamic
 *   content of the slave, and setting it removes the attributes the slave has gained since, such
 *   as its physics core): the slave is then what its constructor left, without running the
 *   constructor again (which would declare every variable again).
 */
#include "bridge_internal.h"

/* ---- calls ----------------------------------------------------------------------------------- */

/* Every function below: GIL held between BEGIN and END; a Python failure answers fmi2Error. */
#define BEGIN                                                                                      \
    Instance* inst = (Instance*)c;                                                                 \
    if (python_gone()) return fmi2Error;                                                      \
    PyGILState_STATE gil = PyGILState_Ensure();                                                    \
    fmi2Status status = fmi2OK;
#define END                                                                                        \
    flush_log(inst);                                                                               \
    keep_finalizer_last();                                                                         \
    PyGILState_Release(gil);                                                                       \
    return status;

/* The status a method's answer stands for: an int (the frame's FmiAnswer) is an fmi2Status; True
 * is fmi2OK and False `if_false`, as pythonfmu reads do_step's answer; anything else (None) fmi2OK.
 * An answer whose truth cannot be decided is a failure of the call, logged. */
static fmi2Status answer_status(Instance* inst, const char* call, PyObject* answer, fmi2Status if_false)
{
    if (PyLong_Check(answer) && !PyBool_Check(answer)) {
        long code = PyLong_AsLong(answer);
        if (code == -1 && PyErr_Occurred()) return fail(inst, call, "");
        return (code >= fmi2OK && code <= fmi2Fatal) ? (fmi2Status)code : fmi2Error;
    }
    if (answer == Py_None || answer == Py_True) return fmi2OK;
    if (answer == Py_False) return if_false;
    int truth = PyObject_IsTrue(answer);
    if (truth < 0) return fail(inst, call, " (its answer has no truth value)");
    return truth ? fmi2OK : if_false;
}

/* Calls a method whose answer is a status (answer_status); steals `result`. */
static fmi2Status call_method(Instance* inst, const char* call, PyObject* result)
{
    if (result == NULL) return fail(inst, call, "");
    fmi2Status status = answer_status(inst, call, result, fmi2Error);
    Py_DECREF(result);
    return status;
}

static fmi2Status set_debug_logging(fmi2Component c, fmi2Boolean on, size_t n, const fmi2String cat[])
{
    Instance* inst = (Instance*)c;
    for (size_t i = 0; i < inst->n_categories; i++) free(inst->categories[i]);
    free(inst->categories);
    inst->categories = NULL;
    inst->n_categories = 0;
    inst->logging_on = on == fmi2True;
    if (n > 0 && cat != NULL) {
        inst->categories = calloc(n, sizeof(char*));
        inst->n_categories = inst->categories ? n : 0;
        for (size_t i = 0; i < inst->n_categories; i++) {
            inst->categories[i] = copy_text(cat[i]);
            if (inst->categories[i] == NULL) {  /* out of memory: no categories, all logged */
                for (size_t j = 0; j < i; j++) free(inst->categories[j]);
                free(inst->categories);
                inst->categories = NULL;
                inst->n_categories = 0;
                break;
            }
        }
        if (inst->categories == NULL) {
            log_message(inst, fmi2Error, "logStatusError", "fmi2SetDebugLogging: out of memory");
            return fmi2Error;
        }
    }
    return fmi2OK;
}

static fmi2Status setup_experiment(fmi2Component c, fmi2Boolean tol_defined, fmi2Real tol, fmi2Real t0,
                                   fmi2Boolean stop_defined, fmi2Real stop)
{
    BEGIN
    PyObject* py_stop = stop_defined ? PyFloat_FromDouble(stop) : Py_NewRef(Py_None);
    PyObject* py_tol = tol_defined ? PyFloat_FromDouble(tol) : Py_NewRef(Py_None);
    status = call_method(inst, "fmi2SetupExperiment",
                         PyObject_CallMethod(inst->slave, "setup_experiment", "(dOO)", t0, py_stop, py_tol));
    Py_XDECREF(py_stop);
    Py_XDECREF(py_tol);
    inst->last_successful_time = t0;
    END
}

static fmi2Status enter_initialization_mode(fmi2Component c)
{
    BEGIN
    status = call_method(inst, "fmi2EnterInitializationMode",
                         PyObject_CallMethod(inst->slave, "enter_initialization_mode", NULL));
    END
}

static fmi2Status exit_initialization_mode(fmi2Component c)
{
    BEGIN
    /* False (pythonfmu's convention) too means the FMU refused its parameters, logged why */
    status = call_method(inst, "fmi2ExitInitializationMode",
                         PyObject_CallMethod(inst->slave, "exit_initialization_mode", NULL));
    END
}

static fmi2Status terminate(fmi2Component c)
{
    BEGIN
    status = call_method(inst, "fmi2Terminate", PyObject_CallMethod(inst->slave, "terminate", NULL));
    END
}

/* The state after fmi2Instantiate (FMI 2.0, 2.1.6): restored in place, or, for a slave whose
 * state could not be taken then, a new slave. The instance keeps its slave_dict and real_names. */
static fmi2Status reset(fmi2Component c)
{
    BEGIN
    if (inst->instantiated_state != NULL) {
        if (restore_instantiated_state(inst)) {
            inst->last_successful_time = 0.0;
            inst->wants_to_terminate = 0;
        } else {
            status = fail(inst, "fmi2Reset", "");
        }
    } else if (!create_slave(inst)) {
        status = fail(inst, "fmi2Reset", "");
    }
    END
}

static fmi2Status do_step(fmi2Component c, fmi2Real t, fmi2Real h, fmi2Boolean no_prior_state)
{
    (void)no_prior_state;
    BEGIN
    static PyObject* name = NULL;  /* "do_step", interned once (immortal enough: never released) */
    if (name == NULL) name = PyUnicode_InternFromString("do_step");
    PyObject* time = PyFloat_FromDouble(t);
    PyObject* step = PyFloat_FromDouble(h);
    PyObject* args[3] = {inst->slave, time, step};
    PyObject* result = (name && time && step)
        ? PyObject_VectorcallMethod(name, args, 3, NULL) : NULL;
    Py_XDECREF(time);
    Py_XDECREF(step);
    if (result == NULL) {
        status = fail(inst, "fmi2DoStep", "");
    } else {
        status = answer_status(inst, "fmi2DoStep", result, fmi2Discard);
        Py_DECREF(result);
        if (status <= fmi2Warning)
            inst->last_successful_time = t + h;
        else if (status == fmi2Discard)  /* the model could not complete the step: it cannot go on */
            inst->wants_to_terminate = 1;
    }
    END
}

static PyObject* reference_list(const fmi2ValueReference vr[], size_t n)
{
    PyObject* list = PyList_New((Py_ssize_t)n);
    for (size_t i = 0; list != NULL && i < n; i++) {
        PyObject* item = PyLong_FromUnsignedLong(vr[i]);
        if (item == NULL) {
            Py_CLEAR(list);
            break;
        }
        PyList_SetItem(list, (Py_ssize_t)i, item);  /* steals item */
    }
    return list;
}

/* Calls getter(vrs) and returns its answer as a list of exactly n items (new reference). */
static PyObject* get_values(Instance* inst, const char* getter, const fmi2ValueReference vr[], size_t n)
{
    PyObject* refs = reference_list(vr, n);
    PyObject* answer = refs ? PyObject_CallMethod(inst->slave, getter, "(O)", refs) : NULL;
    Py_XDECREF(refs);
    PyObject* values = answer ? PySequence_List(answer) : NULL;
    Py_XDECREF(answer);
    if (values != NULL && PyList_Size(values) != (Py_ssize_t)n) {
        PyErr_Format(PyExc_ValueError, "%s returned %zd values for %zu references", getter,
                     PyList_Size(values), n);
        Py_CLEAR(values);
    }
    return values;
}

#define DEFINE_GETTER(function, type, getter, convert)                                             \
    static fmi2Status function(fmi2Component c, const fmi2ValueReference vr[], size_t n, type v[]) \
    {                                                                                              \
        BEGIN                                                                                      \
        PyObject* values = get_values(inst, getter, vr, n);                                        \
        for (size_t i = 0; values != NULL && i < n; i++) {                                         \
            PyObject* item = PyList_GetItem(values, (Py_ssize_t)i);  /* borrowed */              \
            v[i] = convert;                                                                        \
        }                                                                                          \
        if (values == NULL || PyErr_Occurred()) status = fail(inst, "fmi2Get " getter, "");        \
        Py_XDECREF(values);                                                                        \
        END                                                                                        \
    }
DEFINE_GETTER(get_real_by_method, fmi2Real, "get_real", PyFloat_AsDouble(item))

static fmi2Status get_real(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real v[])
{
    Instance* inst = (Instance*)c;
    if (inst->has_block && !python_gone() && block_read(inst, vr, n)) {
        for (size_t i = 0; i < n; i++) v[i] = inst->values[inst->real_slots[vr[i]]];
        return fmi2OK;
    }
    if (python_gone() || !direct_real_access(inst, vr, n)) return get_real_by_method(c, vr, n, v);
    PyGILState_STATE gil = PyGILState_Ensure();
    fmi2Status status = fmi2OK;
    for (size_t i = 0; i < n && status == fmi2OK; i++) {
        PyObject* name = real_name(inst, vr[i]);
        PyObject* value = PyDict_GetItemWithError(inst->slave_dict, name);  /* borrowed */
        if (value != NULL) {
            Py_INCREF(value);
        } else if (!PyErr_Occurred()) {
            value = PyObject_GetAttr(inst->slave, name);  /* not an instance attribute */
        }
        v[i] = value ? PyFloat_AsDouble(value) : 0.0;  /* float(value), as get_real does */
        Py_XDECREF(value);
        if (value == NULL || PyErr_Occurred()) status = fail(inst, "fmi2GetReal", "");
    }
    PyGILState_Release(gil);
    return status;
}
DEFINE_GETTER(get_integer, fmi2Integer, "get_integer", (fmi2Integer)PyLong_AsLong(item))
DEFINE_GETTER(get_boolean, fmi2Boolean, "get_boolean", PyObject_IsTrue(item) == 1 ? fmi2True : fmi2False)

static fmi2Status get_string(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String v[])
{
    BEGIN
    PyObject* values = get_values(inst, "get_string", vr, n);
    PyObject* strings = values ? PyList_New((Py_ssize_t)n) : NULL;
    for (size_t i = 0; strings != NULL && i < n; i++) {
        PyObject* text = PyList_GetItem(values, (Py_ssize_t)i);  /* borrowed */
        PyObject* bytes = PyUnicode_Check(text) ? PyUnicode_AsUTF8String(text) : NULL;
        if (bytes == NULL) {
            if (!PyErr_Occurred()) PyErr_SetString(PyExc_TypeError, "get_string returned a non-string");
            Py_CLEAR(strings);
            break;
        }
        PyList_SetItem(strings, (Py_ssize_t)i, bytes);  /* steals bytes */
        v[i] = PyBytes_AsString(bytes);
    }
    if (strings == NULL) {
        status = fail(inst, "fmi2GetString", "");
    } else {  /* the answer stays valid until the next fmi2GetString of this instance */
        Py_XDECREF(inst->strings);
        inst->strings = strings;
    }
    Py_XDECREF(values);
    END
}

#define DEFINE_SETTER(function, type, setter, convert)                                             \
    static fmi2Status function(fmi2Component c, const fmi2ValueReference vr[], size_t n,           \
                               const type v[])                                                     \
    {                                                                                              \
        BEGIN                                                                                      \
        PyObject* refs = reference_list(vr, n);                                                    \
        PyObject* values = PyList_New((Py_ssize_t)n);                                              \
        for (size_t i = 0; values != NULL && i < n; i++) {                                         \
            PyObject* item = convert;                                                              \
            if (item == NULL) {                                                                    \
                Py_CLEAR(values);                                                                  \
                break;                                                                             \
            }                                                                                      \
            PyList_SetItem(values, (Py_ssize_t)i, item);  /* steals item */                        \
        }                                                                                          \
        PyObject* result = (refs && values)                                                        \
            ? PyObject_CallMethod(inst->slave, setter, "(OO)", refs, values) : NULL;               \
        status = call_method(inst, "fmi2Set " setter, result);                                     \
        Py_XDECREF(refs);                                                                          \
        Py_XDECREF(values);                                                                        \
        END                                                                                        \
    }
DEFINE_SETTER(set_real_by_method, fmi2Real, "set_real", PyFloat_FromDouble(v[i]))

static fmi2Status set_real(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real v[])
{
    Instance* inst = (Instance*)c;
    if (python_gone()) return set_real_by_method(c, vr, n, v);
    if (inst->has_block && block_write(inst, vr, n)) {
        for (size_t i = 0; i < n; i++) inst->values[inst->real_slots[vr[i]]] = v[i];
        return fmi2OK;
    }
    PyGILState_STATE gil = PyGILState_Ensure();
    if (!direct_real_write(inst, vr, n)) {
        PyErr_Clear();
        PyGILState_Release(gil);
        return set_real_by_method(c, vr, n, v);
    }
    fmi2Status status = fmi2OK;
    for (size_t i = 0; i < n && status == fmi2OK; i++) {
        PyObject* name = real_name(inst, vr[i]);
        PyObject* value = PyFloat_FromDouble(v[i]);
        int known = value ? PyDict_Contains(inst->slave_dict, name) : -1;  /* an instance attribute */
        if (value == NULL || known < 0
            || (known ? PyDict_SetItem(inst->slave_dict, name, value) : PyObject_SetAttr(inst->slave, name, value)) != 0)
            status = fail(inst, "fmi2SetReal", "");
        Py_XDECREF(value);
    }
    PyGILState_Release(gil);
    return status;
}
DEFINE_SETTER(set_integer, fmi2Integer, "set_integer", PyLong_FromLong(v[i]))
DEFINE_SETTER(set_boolean, fmi2Boolean, "set_boolean", PyBool_FromLong(v[i]))
DEFINE_SETTER(set_string, fmi2String, "set_string", PyUnicode_FromString(v[i] ? v[i] : ""))

/* ---- FMU state: a Python object owned by the host's fmi2FMUstate handle ---------------------- */

static fmi2Status get_fmu_state(fmi2Component c, fmi2FMUstate* s)
{
    BEGIN
    PyObject* state = PyObject_CallMethod(inst->slave, "_get_fmu_state", NULL);
    if (state == NULL) {
        status = fail(inst, "fmi2GetFMUstate", "");
    } else {
        Py_XDECREF((PyObject*)*s);  /* a state handed in is overwritten (FMI 2.0, 2.1.8) */
        *s = (fmi2FMUstate)state;
    }
    END
}

static fmi2Status set_fmu_state(fmi2Component c, fmi2FMUstate s)
{
    BEGIN
    if (s == NULL) {
        log_message(inst, fmi2Error, "logStatusError", "fmi2SetFMUstate: the state is NULL");
        status = fmi2Error;
    } else {
        status = call_method(inst, "fmi2SetFMUstate",
                             PyObject_CallMethod(inst->slave, "_set_fmu_state", "(O)", (PyObject*)s));
    }
    END
}

static fmi2Status free_fmu_state(fmi2Component c, fmi2FMUstate* s)
{
    BEGIN
    if (s != NULL) {
        Py_XDECREF((PyObject*)*s);
        *s = NULL;
    }
    END
}

static PyObject* state_bytes(Instance* inst, fmi2FMUstate s)
{
    PyObject* bytes = PyObject_CallMethod(inst->slave_class, "_fmu_state_to_bytes", "(O)",
                                          s ? (PyObject*)s : Py_None);
    if (bytes != NULL && !PyBytes_Check(bytes)) {
        PyErr_SetString(PyExc_TypeError, "_fmu_state_to_bytes must return bytes");
        Py_CLEAR(bytes);
    }
    return bytes;
}

static fmi2Status serialized_fmu_state_size(fmi2Component c, fmi2FMUstate s, size_t* size)
{
    BEGIN
    PyObject* bytes = state_bytes(inst, s);
    if (bytes == NULL)
        status = fail(inst, "fmi2SerializedFMUstateSize", "");
    else
        *size = (size_t)PyBytes_Size(bytes);
    Py_XDECREF(bytes);
    END
}

static fmi2Status serialize_fmu_state(fmi2Component c, fmi2FMUstate s, fmi2Byte b[], size_t size)
{
    BEGIN
    PyObject* bytes = state_bytes(inst, s);
    if (bytes == NULL) {
        status = fail(inst, "fmi2SerializeFMUstate", "");
    } else if ((size_t)PyBytes_Size(bytes) > size) {
        log_message(inst, fmi2Error, "logStatusError",
                    "fmi2SerializeFMUstate: the buffer is smaller than fmi2SerializedFMUstateSize said");
        status = fmi2Error;
    } else {
        memcpy(b, PyBytes_AsString(bytes), (size_t)PyBytes_Size(bytes));
    }
    Py_XDECREF(bytes);
    END
}

static fmi2Status deserialize_fmu_state(fmi2Component c, const fmi2Byte b[], size_t size, fmi2FMUstate* s)
{
    BEGIN
    PyObject* bytes = PyBytes_FromStringAndSize(b, (Py_ssize_t)size);
    PyObject* state = bytes ? PyObject_CallMethod(inst->slave_class, "_fmu_state_from_bytes", "(O)", bytes) : NULL;
    Py_XDECREF(bytes);
    if (state == NULL) {
        status = fail(inst, "fmi2DeSerializeFMUstate", "");
    } else {
        Py_XDECREF((PyObject*)*s);
        *s = (fmi2FMUstate)state;
    }
    END
}

/* ---- what these FMUs do not provide ---------------------------------------------------------- */

static fmi2Status not_provided(fmi2Component c, const char* what)
{
    log_message((Instance*)c, fmi2Error, "logStatusError", what);
    return fmi2Error;
}

static fmi2Status get_directional_derivative(fmi2Component c, const fmi2ValueReference u[], size_t nu,
                                             const fmi2ValueReference z[], size_t nz, const fmi2Real du[],
                                             fmi2Real dz[])
{
    (void)u; (void)nu; (void)z; (void)nz; (void)du; (void)dz;
    return not_provided(c, "fmi2GetDirectionalDerivative: not provided (providesDirectionalDerivative=false)");
}

static fmi2Status set_real_input_derivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                             const fmi2Integer order[], const fmi2Real v[])
{
    (void)vr; (void)n; (void)order; (void)v;
    return not_provided(c, "fmi2SetRealInputDerivatives: not provided (canInterpolateInputs=false)");
}

static fmi2Status get_real_output_derivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                              const fmi2Integer order[], fmi2Real v[])
{
    (void)vr; (void)n; (void)order; (void)v;
    return not_provided(c, "fmi2GetRealOutputDerivatives: not provided (maxOutputDerivativeOrder=0)");
}

static fmi2Status cancel_step(fmi2Component c)
{
    return not_provided(c, "fmi2CancelStep: steps are synchronous (canRunAsynchronuously=false)");
}

static fmi2Status get_status(fmi2Component c, const fmi2StatusKind k, fmi2Status* v)
{
    (void)k; (void)v;
    return not_provided(c, "fmi2GetStatus: steps are synchronous, there is no pending status");
}

static fmi2Status get_real_status(fmi2Component c, const fmi2StatusKind k, fmi2Real* v)
{
    if (k != fmi2LastSuccessfulTime) return fmi2Discard;
    *v = ((Instance*)c)->last_successful_time;
    return fmi2OK;
}

static fmi2Status get_integer_status(fmi2Component c, const fmi2StatusKind k, fmi2Integer* v)
{
    (void)c; (void)k; (void)v;
    return fmi2Discard;
}

static fmi2Status get_boolean_status(fmi2Component c, const fmi2StatusKind k, fmi2Boolean* v)
{
    if (k != fmi2Terminated) return fmi2Discard;
    *v = ((Instance*)c)->wants_to_terminate ? fmi2True : fmi2False;
    return fmi2OK;
}

static fmi2Status get_string_status(fmi2Component c, const fmi2StatusKind k, fmi2String* v)
{
    (void)c; (void)k; (void)v;
    return fmi2Discard;
}

static const F16simBridge table = {
    .abi = F16SIM_BRIDGE_ABI,
    .fmi2Instantiate = instantiate,
    .fmi2FreeInstance = free_instance,
    .fmi2SetDebugLogging = set_debug_logging,
    .fmi2SetupExperiment = setup_experiment,
    .fmi2EnterInitializationMode = enter_initialization_mode,
    .fmi2ExitInitializationMode = exit_initialization_mode,
    .fmi2Terminate = terminate,
    .fmi2Reset = reset,
    .fmi2GetReal = get_real,
    .fmi2GetInteger = get_integer,
    .fmi2GetBoolean = get_boolean,
    .fmi2GetString = get_string,
    .fmi2SetReal = set_real,
    .fmi2SetInteger = set_integer,
    .fmi2SetBoolean = set_boolean,
    .fmi2SetString = set_string,
    .fmi2GetFMUstate = get_fmu_state,
    .fmi2SetFMUstate = set_fmu_state,
    .fmi2FreeFMUstate = free_fmu_state,
    .fmi2SerializedFMUstateSize = serialized_fmu_state_size,
    .fmi2SerializeFMUstate = serialize_fmu_state,
    .fmi2DeSerializeFMUstate = deserialize_fmu_state,
    .fmi2GetDirectionalDerivative = get_directional_derivative,
    .fmi2SetRealInputDerivatives = set_real_input_derivatives,
    .fmi2GetRealOutputDerivatives = get_real_output_derivatives,
    .fmi2DoStep = do_step,
    .fmi2CancelStep = cancel_step,
    .fmi2GetStatus = get_status,
    .fmi2GetRealStatus = get_real_status,
    .fmi2GetIntegerStatus = get_integer_status,
    .fmi2GetBooleanStatus = get_boolean_status,
    .fmi2GetStringStatus = get_string_status,
};

/* Starting Python is once per process, but each FMU has its own copy of this library: every copy
 * exports this lock and uses the first one loaded (the loader loads the bridges RTLD_GLOBAL), so
 * two FMUs instantiated on two threads at once do not both start Python. */
EXPORT pthread_mutex_t f16sim_python_start_lock = PTHREAD_MUTEX_INITIALIZER;

EXPORT const F16simBridge* f16sim_bridge_open(const char* python_executable, char* error, size_t error_size)
{
    pthread_mutex_t* lock = dlsym(RTLD_DEFAULT, "f16sim_python_start_lock");
    if (lock == NULL) lock = &f16sim_python_start_lock;
    pthread_mutex_lock(lock);
    int ready = Py_IsInitialized() || start_python(python_executable, error, error_size);
    pthread_mutex_unlock(lock);
    return ready ? &table : NULL;
}
