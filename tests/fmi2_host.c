/* A minimal non-Python FMI 2.0 co-simulation host, compiled by tests/test_c_host.py.
 *
 *   fmi2_host BINARY RESOURCE_URI GUID STEPS STEP_SIZE [in:VR=VALUE ...] [out:VR ...] [free-twice]
 *
 * dlopen()s the FMU's shared library, instantiates it (loggingOn), sets the given Real inputs
 * before initialisation and before every step, steps STEPS times, and prints "VR VALUE" (%.17g)
 * for each requested Real output; with free-twice it then calls fmi2FreeInstance a second time,
 * as a careless host does. Exit codes: 0 ok, 2 usage, 3 load, 4 an FMI call failed.
 * It leaves as a host should: the instance freed (also after a failed call), the library
 * unloaded with dlclose, and a normal return from main, so exit handlers and destructors run.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2_load.h"

/* CALL(fmi2Function, arguments...): the call through the loaded library; on an error, the call
 * as written ("fmi2DoStep(c, ...) failed: status 3"), the instance freed, exit code 4. */
#define CALL(function, ...) \
    do { fmi2Status s_ = fmu.function(__VA_ARGS__); \
         if (s_ > fmi2Warning) { fprintf(stderr, "%s(%s) failed: status %d\n", #function, #__VA_ARGS__, (int)s_); \
                                 fmu.fmi2FreeInstance(c); fmi2_unload(&fmu); return 4; } } while (0)

int main(int argc, char** argv) {
    if (argc < 6) {
        fprintf(stderr, "usage: %s BINARY RESOURCE_URI GUID STEPS STEP_SIZE [in:VR=V] [out:VR]\n", argv[0]);
        return 2;
    }
    Fmi2Library fmu;
    if (fmi2_load(&fmu, argv[1]) != 0) return 3;

    long steps = atol(argv[4]);
    double h = atof(argv[5]);
    fmi2ValueReference in_vr[64], out_vr[64];
    fmi2Real in_value[64], out_value[64];
    size_t n_in = 0, n_out = 0;
    int free_twice = 0;
    for (int i = 6; i < argc; ++i) {
        if (strcmp(argv[i], "free-twice") == 0) {
            free_twice = 1;
        } else if (strncmp(argv[i], "in:", 3) == 0 && n_in < 64) {
            char* eq = strchr(argv[i], '=');
            if (!eq) return 2;
            in_vr[n_in] = (fmi2ValueReference)strtoul(argv[i] + 3, NULL, 10);
            in_value[n_in++] = atof(eq + 1);
        } else if (strncmp(argv[i], "out:", 4) == 0 && n_out < 64) {
            out_vr[n_out++] = (fmi2ValueReference)strtoul(argv[i] + 4, NULL, 10);
        } else {
            return 2;
        }
    }

    fmi2CallbackFunctions callbacks = fmi2_callbacks(NULL);
    fmi2Component c = fmu.fmi2Instantiate("c_host", fmi2CoSimulation, argv[3], argv[2], &callbacks,
                                      fmi2False, fmi2True);
    if (!c) { fprintf(stderr, "fmi2Instantiate returned NULL\n"); return 4; }
    CALL(fmi2SetupExperiment, c, fmi2False, 0.0, 0.0, fmi2False, 0.0);
    CALL(fmi2EnterInitializationMode, c);
    if (n_in) CALL(fmi2SetReal, c, in_vr, n_in, in_value);
    CALL(fmi2ExitInitializationMode, c);
    for (long k = 0; k < steps; ++k) {
        if (n_in) CALL(fmi2SetReal, c, in_vr, n_in, in_value);
        CALL(fmi2DoStep, c, (double)k * h, h, fmi2True);
    }
    if (n_out) CALL(fmi2GetReal, c, out_vr, n_out, out_value);
    for (size_t i = 0; i < n_out; ++i) printf("%u %.17g\n", (unsigned)out_vr[i], out_value[i]);
    CALL(fmi2Terminate, c);
    fmu.fmi2FreeInstance(c);
    if (free_twice) fmu.fmi2FreeInstance(c);
    fmi2_unload(&fmu);
    return 0;
}
