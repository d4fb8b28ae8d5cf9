/* The library a host loads from an f16sim FMU: binaries/<platform>/<model>.so (README.md here).
 *
 * It has no link to Python, so any host can dlopen it. At the first fmi2Instantiate it
 *   1. reads resources/f16sim_python.txt: the CPython version, executable and shared libpython
 *      the FMU was built with (or asks the interpreter named by $F16SIM_PYTHON for its own);
 *   2. uses the host's Python if the process already has one (a Python host: fmpy, libcosimpy),
 *      after checking it is the same major.minor version; otherwise loads that libpython with
 *      RTLD_GLOBAL, so no host needs LD_PRELOAD;
 *   3. loads the bridge (f16sim_bridge.so beside this file), which is linked against nothing and
 *      resolves the Python C API in the process, and forwards every FMI call to it.
 * When a step fails, the host's logger gets one sentence naming what is missing and how to fix it.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "fmi2Functions.h"
#include "f16sim_bridge.h"

#define PATH_SIZE 4096
#define MESSAGE_SIZE 2048

static const F16simBridge* bridge = NULL;

typedef struct {
    char version[32];    /* "3.11" */
    char executable[PATH_SIZE];
    char library[PATH_SIZE];
} PythonConfig;

static void report(const fmi2CallbackFunctions* callbacks, fmi2String instance, const char* format, ...)
{
    char message[MESSAGE_SIZE];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    if (callbacks != NULL && callbacks->logger != NULL)
        callbacks->logger(callbacks->componentEnvironment, instance, fmi2Error, "logStatusError", "%s",
                          message);
    else
        fprintf(stderr, "%s: %s\n", instance ? instance : "FMU", message);
}

/* The folder of this library: binaries/<platform>/. */
static int library_folder(char* folder, size_t size)
{
    Dl_info info;
    if (dladdr((void*)&library_folder, &info) == 0 || info.dli_fname == NULL) return 0;
    snprintf(folder, size, "%s", info.dli_fname);
    char* slash = strrchr(folder, '/');
    if (slash == NULL) return 0;
    *slash = '\0';
    return 1;
}

static void strip(char* text)
{
    size_t n = strlen(text);
    while (n > 0 && (text[n - 1] == '\n' || text[n - 1] == '\r' || text[n - 1] == ' ')) text[--n] = '\0';
}

/* "key = value" lines; '#' starts a comment line. Returns 1 when all three keys were found. */
static int parse_config(FILE* file, PythonConfig* config)
{
    char line[PATH_SIZE + 64];
    int found = 0;
    while (fgets(line, sizeof line, file) != NULL) {
        strip(line);
        char* equals = strchr(line, '=');
        if (line[0] == '#' || equals == NULL) continue;
        char* value = equals + 1;
        while (*value == ' ') value++;
        *equals = '\0';
        strip(line);
        if (strcmp(line, "version") == 0) { snprintf(config->version, sizeof config->version, "%s", value); found |= 1; }
        if (strcmp(line, "executable") == 0) { snprintf(config->executable, PATH_SIZE, "%s", value); found |= 2; }
        if (strcmp(line, "library") == 0) { snprintf(config->library, PATH_SIZE, "%s", value); found |= 4; }
    }
    return found == 7;
}

/* The interpreter named by $F16SIM_PYTHON describes itself (same keys as f16sim_python.txt). */
static int ask_python(const char* python, PythonConfig* config, char* error, size_t error_size)
{
    static const char* script =
        "import sys, sysconfig, os; v = sysconfig.get_config_var; "
        "print('version =', '%d.%d' % sys.version_info[:2]); print('executable =', sys.executable); "
        "print('library =', os.path.join(v('LIBDIR') or '', v('INSTSONAME') or v('LDLIBRARY') or ''))";
    char command[PATH_SIZE + 512];
    if (strchr(python, '\'') != NULL) {
        snprintf(error, error_size, "F16SIM_PYTHON='%s' contains a quote; give the plain path of a python executable", python);
        return 0;
    }
    snprintf(command, sizeof command, "'%s' -I -c \"%s\" 2>/dev/null", python, script);
    FILE* pipe = popen(command, "r");
    int ok = pipe != NULL && parse_config(pipe, config);
    if (pipe != NULL && pclose(pipe) != 0) ok = 0;
    if (!ok)
        snprintf(error, error_size, "F16SIM_PYTHON='%s' is not a working Python interpreter (running it "
                 "failed); set F16SIM_PYTHON to the path of a CPython 3 executable, or unset it", python);
    return ok;
}

static int read_config(const char* binaries, PythonConfig* config, char* error, size_t error_size)
{
    const char* override = getenv("F16SIM_PYTHON");
    if (override != NULL && override[0] != '\0') return ask_python(override, config, error, error_size);
    char path[PATH_SIZE];
    snprintf(path, sizeof path, "%s/../../resources/f16sim_python.txt", binaries);
    FILE* file = fopen(path, "r");
    int ok = file != NULL && parse_config(file, config);
    if (file != NULL) fclose(file);
    if (!ok)
        snprintf(error, error_size, "the FMU's resources/f16sim_python.txt is missing or incomplete; "
                 "rebuild the FMU (f16sim build-fmus) or set F16SIM_PYTHON to a python executable");
    return ok;
}

/* Makes the Python C API available in the process and loads the bridge. */
static const F16simBridge* open_bridge(char* error, size_t error_size)
{
    char binaries[PATH_SIZE];
    PythonConfig config = {{0}, {0}, {0}};
    if (!library_folder(binaries, sizeof binaries)) {
        snprintf(error, error_size, "cannot locate the FMU's binaries folder (dladdr failed)");
        return NULL;
    }
    if (!read_config(binaries, &config, error, error_size)) return NULL;

    const char* (*host_version)(void) = (const char* (*)(void))dlsym(RTLD_DEFAULT, "Py_GetVersion");
    if (host_version != NULL) {
        /* A Python host: its interpreter runs the FMU, so it must be the version the bridge was
         * compiled for. "3.11" must match "3.11.7 (main, ...)" but not "3.1" or "3.110". */
        const char* running = host_version();
        size_t n = strlen(config.version);
        if (strncmp(running, config.version, n) != 0 || (running[n] != '.' && running[n] != ' ')) {
            snprintf(error, error_size, "this FMU was built for CPython %s, but the host process runs "
                     "CPython %.20s; rebuild the FMU with that Python (f16sim build-fmus)", config.version,
                     running);
            return NULL;
        }
    } else if (access(config.executable, X_OK) != 0) {
        snprintf(error, error_size, "the Python executable %s (CPython %s) that this FMU was built "
                 "with does not exist. Install that Python with the FMU's requirements "
                 "(resources/requirements.txt), or set F16SIM_PYTHON to the path of another CPython %s "
                 "executable that has them", config.executable, config.version, config.version);
        return NULL;
    } else if (dlopen(config.library, RTLD_NOW | RTLD_GLOBAL | RTLD_NODELETE) == NULL) {
        snprintf(error, error_size, "cannot load the Python library %s (CPython %s) that this FMU "
                 "needs: %s. Install that Python with the FMU's requirements "
                 "(resources/requirements.txt), or set F16SIM_PYTHON to the path of another CPython %s "
                 "executable that has them", config.library, config.version, dlerror(), config.version);
        return NULL;
    }

    char path[PATH_SIZE];
    snprintf(path, sizeof path, "%s/%s", binaries, F16SIM_BRIDGE_FILE);
    /* NODELETE: the bridge registers an exit handler and may own the interpreter; it must stay
     * mapped until the process ends, whatever the host unloads. */
    void* library = dlopen(path, RTLD_NOW | RTLD_LOCAL | RTLD_NODELETE);
    if (library == NULL) {
        snprintf(error, error_size, "cannot load %s: %s", path, dlerror());
        return NULL;
    }
    F16simBridgeOpen* open = (F16simBridgeOpen*)dlsym(library, F16SIM_BRIDGE_OPEN);
    if (open == NULL) {
        snprintf(error, error_size, "%s has no %s", path, F16SIM_BRIDGE_OPEN);
        return NULL;
    }
    const F16simBridge* table = open(config.executable, error, error_size);
    if (table != NULL && table->abi != F16SIM_BRIDGE_ABI) {
        snprintf(error, error_size, "%s speaks bridge ABI %d, the loader %d: rebuild the FMU", path,
                 table->abi, F16SIM_BRIDGE_ABI);
        return NULL;
    }
    return table;
}

/* ---- the FMI 2.0 functions ------------------------------------------------------------------ */

FMI2_Export const char* fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

FMI2_Export const char* fmi2GetVersion(void) { return fmi2Version; }

FMI2_Export fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                                          fmi2String fmuResourceLocation,
                                          const fmi2CallbackFunctions* functions, fmi2Boolean visible,
                                          fmi2Boolean loggingOn)
{
    if (bridge == NULL) {
        char error[MESSAGE_SIZE] = "";
        bridge = open_bridge(error, sizeof error);
        if (bridge == NULL) {
            report(functions, instanceName, "%s", error);
            return NULL;
        }
    }
    return bridge->fmi2Instantiate(instanceName, fmuType, fmuGUID, fmuResourceLocation, functions, visible,
                                   loggingOn);
}

FMI2_Export void fmi2FreeInstance(fmi2Component c)
{
    if (bridge != NULL && c != NULL) bridge->fmi2FreeInstance(c);
}

/* A component exists only once the bridge is open, so the table is never NULL here for a valid c. */
#define F16SIM_FORWARD(name, params, args)                                                         \
    FMI2_Export fmi2Status name params                                                             \
    {                                                                                              \
        if (bridge == NULL || c == NULL) return fmi2Error;                                         \
        return bridge->name args;                                                                  \
    }
F16SIM_FORWARDED_FUNCTIONS(F16SIM_FORWARD)
