/* An instance of an f16sim FMU in the bridge (bridge.c): fmi2Instantiate finds the FMU's Python
 * class and makes its slave, fmi2Reset restores the state taken then, fmi2FreeInstance releases
 * it; the table of direct attribute access behind fmi2GetReal/fmi2SetReal. */
#include "bridge_internal.h"

/* The instances made and not yet freed: fmi2FreeInstance of anything else (an instance freed
 * already) is ignored instead of freeing its memory twice. */
static Instance* live_instances = NULL;
static pthread_mutex_t live_instances_lock = PTHREAD_MUTEX_INITIALIZER;

static void add_live(Instance* inst)
{
    pthread_mutex_lock(&live_instances_lock);
    inst->next_live = live_instances;
    live_instances = inst;
    pthread_mutex_unlock(&live_instances_lock);
}

/* Removes inst from the live instances; 0 if it was not one of them. */
static int remove_live(Instance* inst)
{
    int found = 0;
    pthread_mutex_lock(&live_instances_lock);
    for (Instance** p = &live_instances; *p != NULL; p = &(*p)->next_live) {
        if (*p == inst) {
            *p = inst->next_live;
            found = 1;
            break;
        }
    }
    pthread_mutex_unlock(&live_instances_lock);
    return found;
}

static void clear_real_names(Instance* inst)
{
    for (size_t i = 0; i < inst->n_real_names; i++) Py_XDECREF(inst->real_names[i]);
    Py_CLEAR(inst->slave_dict);
    Py_CLEAR(inst->settable);
    free(inst->real_names);
    inst->real_names = NULL;
    inst->n_real_names = 0;
}

/* The table behind the direct fmi2GetReal/fmi2SetReal path, from the slave's `_real_names` dict
 * {value reference: attribute name}, and the set of the names that can be set now (`_settable`,
 * which the slave updates as its FMI state changes); none (the Python methods are called) if it
 * has not both. */
static void take_real_names(Instance* inst)
{
    clear_real_names(inst);
    PyObject* names = PyObject_GetAttrString(inst->slave, "_real_names");
    PyObject* settable = names ? PyObject_GetAttrString(inst->slave, "_settable") : NULL;
    if (names == NULL || !PyDict_Check(names) || settable == NULL || !PySet_Check(settable)) {
        Py_XDECREF(names);
        Py_XDECREF(settable);
        PyErr_Clear();
        return;
    }
    inst->settable = settable;
    PyObject *key, *value;
    Py_ssize_t pos = 0;
    size_t size = 0;
    while (PyDict_Next(names, &pos, &key, &value)) {
        long vr = PyLong_AsLong(key);
        if (vr < 0 || !PyUnicode_Check(value)) { /* not the table we expect: no direct path */
            Py_DECREF(names);
            PyErr_Clear();
            return;
        }
        if ((size_t)vr + 1 > size) size = (size_t)vr + 1;
    }
    inst->slave_dict = PyObject_GenericGetDict(inst->slave, NULL);
    if (inst->slave_dict == NULL || !PyDict_Check(inst->slave_dict)) {
        Py_CLEAR(inst->slave_dict);
        Py_DECREF(names);
        PyErr_Clear();
        return;
    }
    inst->real_names = calloc(size ? size : 1, sizeof(PyObject*));
    if (inst->real_names != NULL) {
        inst->n_real_names = size;
        pos = 0;
        while (PyDict_Next(names, &pos, &key, &value)) {
            Py_INCREF(value);
            inst->real_names[PyLong_AsLong(key)] = value;
        }
    }
    Py_DECREF(names);
}

static void release_block(Instance* inst)
{
    if (inst->has_block) {
        PyBuffer_Release(&inst->values_view);
        PyBuffer_Release(&inst->settable_view);
    }
    inst->has_block = 0;
    inst->values = NULL;
    inst->settable_slots = NULL;
    inst->n_slots = 0;
    free(inst->real_slots);
    inst->real_slots = NULL;
    inst->n_real_slots = 0;
}

/* The slave's values block, if it publishes one: `_values` (contiguous C doubles), `_settable_slots`
 * (one byte per slot) and `_real_slots` {value reference: slot}. Its memory is held until
 * release_block (fmi2FreeInstance, or a new slave), so fmi2GetReal/fmi2SetReal of the value
 * references it covers read and write it without Python. A slave without one (a pythonfmu model
 * on another frame), or with anything else under those names, keeps the other paths. */
static void take_block(Instance* inst)
{
    release_block(inst);
    PyObject* values = PyObject_GetAttrString(inst->slave, "_values");
    PyObject* settable = values ? PyObject_GetAttrString(inst->slave, "_settable_slots") : NULL;
    PyObject* slots = settable ? PyObject_GetAttrString(inst->slave, "_real_slots") : NULL;
    int ok = slots != NULL && PyDict_Check(slots);
    int values_held = ok && PyObject_GetBuffer(values, &inst->values_view, PyBUF_WRITABLE | PyBUF_FORMAT) == 0;
    int settable_held = values_held && PyObject_GetBuffer(settable, &inst->settable_view, PyBUF_SIMPLE) == 0;
    ok = settable_held && inst->values_view.itemsize == (Py_ssize_t)sizeof(double)
         && inst->values_view.format != NULL && strcmp(inst->values_view.format, "d") == 0
         && inst->settable_view.len * (Py_ssize_t)sizeof(double) == inst->values_view.len;
    Py_ssize_t n_slots = ok ? inst->values_view.len / (Py_ssize_t)sizeof(double) : 0;
    size_t size = 0;
    PyObject *key, *value;
    Py_ssize_t pos = 0;
    while (ok && PyDict_Next(slots, &pos, &key, &value)) {
        long vr = PyLong_AsLong(key);
        long slot = PyLong_AsLong(value);
        if (vr < 0 || slot < 0 || slot >= n_slots) ok = 0;  /* not the table we expect */
        else if ((size_t)vr + 1 > size) size = (size_t)vr + 1;
    }
    Py_ssize_t* table = ok ? malloc((size ? size : 1) * sizeof(Py_ssize_t)) : NULL;
    if (table != NULL) {
        for (size_t i = 0; i < size; i++) table[i] = -1;
        pos = 0;
        while (PyDict_Next(slots, &pos, &key, &value))
            table[PyLong_AsLong(key)] = (Py_ssize_t)PyLong_AsLong(value);
        inst->has_block = 1;
        inst->values = (double*)inst->values_view.buf;
        inst->settable_slots = (const unsigned char*)inst->settable_view.buf;
        inst->n_slots = n_slots;
        inst->real_slots = table;
        inst->n_real_slots = size;
    } else {
        if (settable_held) PyBuffer_Release(&inst->settable_view);
        if (values_held) PyBuffer_Release(&inst->values_view);
    }
    Py_XDECREF(values);
    Py_XDECREF(settable);
    Py_XDECREF(slots);
    PyErr_Clear();
}

/* Every reference has a slot in the values block. */
int block_read(const Instance* inst, const fmi2ValueReference vr[], size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (vr[i] >= inst->n_real_slots || inst->real_slots[vr[i]] < 0) return 0;
    return 1;
}

/* Every reference has a slot in the values block, settable now (else the slave's set_real
 * refuses the call and says why). */
int block_write(const Instance* inst, const fmi2ValueReference vr[], size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (vr[i] >= inst->n_real_slots || inst->real_slots[vr[i]] < 0
            || !inst->settable_slots[inst->real_slots[vr[i]]]) return 0;
    return 1;
}

/* The attribute of a Real value reference, or NULL if the direct path does not cover it. */
PyObject* real_name(const Instance* inst, fmi2ValueReference vr)
{
    return vr < inst->n_real_names ? inst->real_names[vr] : NULL;
}

int direct_real_access(const Instance* inst, const fmi2ValueReference vr[], size_t n)
{
    for (size_t i = 0; i < n; i++)
        if (real_name(inst, vr[i]) == NULL) return 0;
    return 1;
}

/* Every reference can be written directly now: known, and its variable settable (else the
 * slave's set_real refuses the call and says why). */
int direct_real_write(const Instance* inst, const fmi2ValueReference vr[], size_t n)
{
    if (inst->settable == NULL) return 0;
    for (size_t i = 0; i < n; i++) {
        PyObject* name = real_name(inst, vr[i]);
        if (name == NULL || PySet_Contains(inst->settable, name) != 1) return 0;
    }
    return 1;
}

/* What fmi2Reset restores (restore_instantiated_state): the slave's FMU state taken right after
 * construction. If it cannot be taken (a slave holding an object that cannot be copied, or one
 * without the frame's _get_fmu_state), none is kept and fmi2Reset constructs a new slave. */
static void take_instantiated_state(Instance* inst)
{
    Py_CLEAR(inst->instantiated_state);
    inst->instantiated_state = PyObject_CallMethod(inst->slave, "_get_fmu_state", NULL);
    if (inst->instantiated_state == NULL)
        PyErr_Clear();
}

/* fmi2Reset: the slave back to what its constructor left, by setting the FMU state of that moment
 * (the frame's _set_fmu_state sets a copy, so it can be restored again, and removes the attributes
 * made since: the physics core and whatever else initialisation and the steps created). The
 * attributes the frame and pythonfmu keep outside the FMU state (the variable registry, the log
 * queue) are not changed after construction. 0 with a Python error set if it fails. */
int restore_instantiated_state(Instance* inst)
{
    PyObject* result = PyObject_CallMethod(inst->slave, "_set_fmu_state", "(O)", inst->instantiated_state);
    Py_XDECREF(result);
    return result != NULL;
}

int create_slave(Instance* inst)
{
    PyObject* args = PyTuple_New(0);
    PyObject* kwargs = Py_BuildValue("{ss,ss,si}", "instance_name", inst->name, "resources", inst->resources,
                                     "visible", 0);
    PyObject* slave = (args && kwargs) ? PyObject_Call(inst->slave_class, args, kwargs) : NULL;
    Py_XDECREF(args);
    Py_XDECREF(kwargs);
    if (slave == NULL) return 0;
    PyObject* queue = PyObject_CallMethod(slave, "_get_log_queue", NULL);
    if (queue == NULL) {
        Py_DECREF(slave);
        return 0;
    }
    Py_XDECREF(inst->slave);
    Py_XDECREF(inst->log_queue);
    inst->slave = slave;
    inst->log_queue = queue;
    inst->last_successful_time = 0.0;
    inst->wants_to_terminate = 0;
    take_real_names(inst);
    take_block(inst);
    take_instantiated_state(inst);
    return 1;
}

/* The contents of resources/<name> as bytes (new reference), or NULL with an OSError set. */
static PyObject* read_resource(const char* resources, const char* name)
{
    char path[4096];
    snprintf(path, sizeof path, "%s/%s", resources, name);
    FILE* file = fopen(path, "rb");
    char text[65536];
    size_t n = file ? fread(text, 1, sizeof text, file) : 0;
    int complete = file != NULL && !ferror(file) && feof(file);
    if (file) fclose(file);
    if (!complete) {
        PyErr_Format(PyExc_OSError, "cannot read %s", path);
        return NULL;
    }
    return PyBytes_FromStringAndSize(text, (Py_ssize_t)n);
}

/* The FMU's class (new reference): the class named by the build (resources/f16sim_build.json,
 * "fmu": the facade the entry module imports) in the module named by resources/slavemodule.txt,
 * which must be a subclass of pythonfmu's Fmi2Slave. */
static PyObject* find_slave_class(const char* resources)
{
    PyObject* module_text = read_resource(resources, "slavemodule.txt");
    PyObject* build_info = module_text ? read_resource(resources, "f16sim_build.json") : NULL;
    if (build_info == NULL) {
        Py_XDECREF(module_text);
        return NULL;
    }
    char module_name[512];
    snprintf(module_name, sizeof module_name, "%s", PyBytes_AsString(module_text));
    module_name[strcspn(module_name, "\r\n ")] = '\0';
    Py_DECREF(module_text);

    PyObject* sys_path = PySys_GetObject("path");  /* borrowed */
    PyObject* folder = PyUnicode_FromString(resources);
    if (sys_path == NULL || folder == NULL) {
        Py_XDECREF(folder);
        Py_DECREF(build_info);
        return NULL;
    }
    int present = PySequence_Contains(sys_path, folder);
    int failed = present < 0 || (present == 0 && PyList_Insert(sys_path, 0, folder) != 0);
    Py_DECREF(folder);

    PyObject* json = failed ? NULL : PyImport_ImportModule("json");
    PyObject* info = json ? PyObject_CallMethod(json, "loads", "O", build_info) : NULL;
    PyObject* class_name = (info && PyDict_Check(info)) ? PyDict_GetItemString(info, "fmu") : NULL;  /* borrowed */
    PyObject* module = class_name ? PyImport_ImportModule(module_name) : NULL;
    PyObject* base_module = module ? PyImport_ImportModule("pythonfmu.fmi2slave") : NULL;
    PyObject* base = base_module ? PyObject_GetAttrString(base_module, "Fmi2Slave") : NULL;
    PyObject* found = base ? PyObject_GetAttr(module, class_name) : NULL;
    if (info != NULL && !PyErr_Occurred() && class_name == NULL)
        PyErr_SetString(PyExc_LookupError, "resources/f16sim_build.json names no \"fmu\" class");
    if (found != NULL && (!PyType_Check(found) || PyObject_IsSubclass(found, base) != 1)) {
        if (!PyErr_Occurred())
            PyErr_Format(PyExc_TypeError, "%s.%S is not a pythonfmu Fmi2Slave subclass", module_name, class_name);
        Py_CLEAR(found);
    }
    Py_XDECREF(json);
    Py_XDECREF(info);
    Py_XDECREF(module);
    Py_XDECREF(base_module);
    Py_XDECREF(base);
    Py_DECREF(build_info);
    return found;
}

static void free_instance_memory(Instance* inst)
{
    for (size_t i = 0; i < inst->n_categories; i++) free(inst->categories[i]);
    free(inst->categories);
    free(inst->name);
    free(inst->resources);
    free(inst);
}

/* "file:///a/b%20c/resources" -> "/a/b c/resources" */
static char* resource_path(const char* uri)
{
    const char* p = uri ? uri : "";
    if (strncmp(p, "file://", 7) == 0) p += 7;
    else if (strncmp(p, "file:", 5) == 0) p += 5;
    if (strncmp(p, "localhost/", 10) == 0) p += 9;
    char* path = malloc(strlen(p) + 1);
    if (path == NULL) return NULL;
    char* out = path;
    for (; *p; p++) {
        if (p[0] == '%' && p[1] && p[2]) {
            char hex[3] = {p[1], p[2], 0};
            *out++ = (char)strtol(hex, NULL, 16);
            p += 2;
        } else {
            *out++ = *p;
        }
    }
    *out = '\0';
    size_t n = strlen(path);
    while (n > 1 && path[n - 1] == '/') path[--n] = '\0';
    return path;
}

fmi2Component instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                 fmi2String fmuResourceLocation, const fmi2CallbackFunctions* functions,
                                 fmi2Boolean visible, fmi2Boolean loggingOn)
{
    (void)fmuGUID;
    (void)visible;
    if (functions == NULL) return NULL;
    Instance* inst = calloc(1, sizeof(Instance));
    if (inst == NULL) return NULL;
    inst->name = copy_text(instanceName);
    inst->resources = resource_path(fmuResourceLocation);
    inst->callbacks = *functions;
    inst->logging_on = loggingOn == fmi2True;
    if (inst->name == NULL || inst->resources == NULL) {
        free_instance_memory(inst);
        return NULL;
    }
    if (python_gone()) {
        log_message(inst, fmi2Error, "logStatusError", "fmi2Instantiate after the process began to exit");
        free_instance_memory(inst);
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        log_message(inst, fmi2Error, "logStatusError", "this FMU supports co-simulation only");
        free_instance_memory(inst);
        return NULL;
    }
    PyGILState_STATE gil = PyGILState_Ensure();
    inst->slave_class = find_slave_class(inst->resources);
    int ok = inst->slave_class != NULL && create_slave(inst);
    if (!ok) {
        char advice[2048], running[1024];
        PyObject *type, *value, *traceback;  /* the failure, kept for fail() to report */
        PyErr_Fetch(&type, &value, &traceback);
        PyObject* executable = PySys_GetObject("executable");  /* borrowed */
        const char* path = (executable && PyUnicode_Check(executable)) ? utf8(executable) : NULL;
        PyErr_Clear();
        PyErr_Restore(type, value, traceback);
        describe_running_python(path ? path : "?", running, sizeof running);
        if (we_own_python)
            snprintf(advice, sizeof advice, "The FMU runs in %s: install the FMU's requirements there "
                     "(%s -m pip install -r %s/requirements.txt), or set F16SIM_PYTHON to a python "
                     "executable that has them.", running, path ? path : "python3", inst->resources);
        else
            snprintf(advice, sizeof advice, "The FMU runs in the host's own Python, %s: install the "
                     "FMU's requirements into it (%s -m pip install -r %s/requirements.txt).", running,
                     path ? path : "python3", inst->resources);
        fail(inst, "fmi2Instantiate", advice);
        flush_log(inst);
        release_block(inst);
        Py_CLEAR(inst->instantiated_state);
        Py_XDECREF(inst->slave_class);
        Py_XDECREF(inst->slave);
        Py_XDECREF(inst->log_queue);
        PyGILState_Release(gil);
        free_instance_memory(inst);
        return NULL;
    }
    flush_log(inst);
    keep_finalizer_last();
    PyGILState_Release(gil);
    add_live(inst);
    return inst;
}

void free_instance(fmi2Component c)
{
    Instance* inst = (Instance*)c;
    if (!remove_live(inst)) {  /* freed already: its memory is not ours any more */
        fprintf(stderr, "f16sim FMU: fmi2FreeInstance of an instance that was already freed: ignored\n");
        return;
    }
    if (!python_gone()) {
        PyGILState_STATE gil = PyGILState_Ensure();
        clear_real_names(inst);
        release_block(inst);
        Py_CLEAR(inst->instantiated_state);
        Py_XDECREF(inst->strings);
        Py_XDECREF(inst->log_queue);
        Py_XDECREF(inst->slave);
        Py_XDECREF(inst->slave_class);
        PyGILState_Release(gil);
    }
    free_instance_memory(inst);
}
