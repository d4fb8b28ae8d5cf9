/* What the suite's C test hosts (tests/fmi2_host.c, tests/fmi2_threads_host.c) share: loading an
 * FMU's shared library with the FMI 2.0 co-simulation functions they call, unloading it, and the
 * logger callback. Header-only (static functions): each host is one translation unit.
 */
#ifndef F16SIM_TESTS_FMI2_LOAD_H
#define F16SIM_TESTS_FMI2_LOAD_H

#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2Functions.h"

/* An FMU's library (dlopen'ed) and the functions the hosts call in it. */
typedef struct {
    void* library;
    fmi2InstantiateTYPE* fmi2Instantiate;
    fmi2SetupExperimentTYPE* fmi2SetupExperiment;
    fmi2EnterInitializationModeTYPE* fmi2EnterInitializationMode;
    fmi2ExitInitializationModeTYPE* fmi2ExitInitializationMode;
    fmi2SetRealTYPE* fmi2SetReal;
    fmi2GetRealTYPE* fmi2GetReal;
    fmi2DoStepTYPE* fmi2DoStep;
    fmi2TerminateTYPE* fmi2Terminate;
    fmi2FreeInstanceTYPE* fmi2FreeInstance;
} Fmi2Library;

/* dlopen `binary` and look up every function of Fmi2Library; 0 when all are there, otherwise the
 * reason on stderr (the library or the first missing symbol) and -1, with nothing left loaded. */
static int fmi2_load(Fmi2Library* fmu, const char* binary) {
    fmu->library = dlopen(binary, RTLD_NOW | RTLD_LOCAL);
    if (!fmu->library) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return -1;
    }
    struct { void** slot; const char* name; } symbols[] = {
        {(void**)&fmu->fmi2Instantiate, "fmi2Instantiate"},
        {(void**)&fmu->fmi2SetupExperiment, "fmi2SetupExperiment"},
        {(void**)&fmu->fmi2EnterInitializationMode, "fmi2EnterInitializationMode"},
        {(void**)&fmu->fmi2ExitInitializationMode, "fmi2ExitInitializationMode"},
        {(void**)&fmu->fmi2SetReal, "fmi2SetReal"},
        {(void**)&fmu->fmi2GetReal, "fmi2GetReal"},
        {(void**)&fmu->fmi2DoStep, "fmi2DoStep"},
        {(void**)&fmu->fmi2Terminate, "fmi2Terminate"},
        {(void**)&fmu->fmi2FreeInstance, "fmi2FreeInstance"},
    };
    for (size_t i = 0; i < sizeof symbols / sizeof symbols[0]; ++i) {
        *symbols[i].slot = dlsym(fmu->library, symbols[i].name);
        if (!*symbols[i].slot) {
            fprintf(stderr, "missing symbol %s\n", symbols[i].name);
            dlclose(fmu->library);
            fmu->library = NULL;
            return -1;
        }
    }
    return 0;
}

static void fmi2_unload(Fmi2Library* fmu) {
    if (fmu->library) dlclose(fmu->library);
    fmu->library = NULL;
}

/* The logger callback: "[instance] status N category: message" on stderr, for messages of at
 * least the status the component environment points to (an fmi2Status; NULL: every message). */
static void fmi2_logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                        fmi2String category, fmi2String message, ...) {
    if (env && status < *(const fmi2Status*)env) return;
    va_list args;
    va_start(args, message);
    fprintf(stderr, "[%s] status %d %s: ", instance, (int)status, category ? category : "");
    vfprintf(stderr, message, args);
    fputc('\n', stderr);
    va_end(args);
}

/* The callbacks of an instance: fmi2_logger for messages of status `*least` and above (NULL:
 * all), calloc and free for memory. */
static fmi2CallbackFunctions fmi2_callbacks(const fmi2Status* least) {
    fmi2CallbackFunctions callbacks = {fmi2_logger, calloc, free, NULL, (fmi2ComponentEnvironment)least};
    return callbacks;
}

#endif
