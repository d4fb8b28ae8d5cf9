/* A C host that runs FMUs on worker threads, compiled by tests/test_c_host.py.
 *
 *   fmi2_threads_host STEPS STEP_SIZE BINARY RESOURCE_URI GUID [BINARY RESOURCE_URI GUID ...]
 *
 * Starts one thread per FMU; the threads wait for each other at a barrier, then each dlopen()s its
 * FMU's library, instantiates it (so two FMUs start at the same moment), initialises it, steps it
 * STEPS times, frees it and unloads the library. FMI 2.0 allows distinct instances on distinct
 * threads. The main thread only joins them and returns from main, so whatever the FMUs started
 * (Python) is ended by the exit handlers on a thread other than the one that started it.
 * Exit codes: 0 ok, 2 usage, 4 an FMU failed (its thread says which call).
 */
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>

#include "fmi2_load.h"

typedef struct {
    const char* binary;
    const char* resources;
    const char* guid;
    long steps;
    double h;
    int failed;
} Job;

static pthread_barrier_t start_together;

static const fmi2Status LOGGED_FROM = fmi2Warning;  /* the instances run with logging off */

#define FAIL(what) do { fprintf(stderr, "%s: %s failed\n", job->binary, what); job->failed = 1; goto done; } while (0)

static void* run(void* argument) {
    Job* job = argument;
    pthread_barrier_wait(&start_together);
    Fmi2Library fmu;
    if (fmi2_load(&fmu, job->binary) != 0) {
        job->failed = 1;
        return NULL;
    }
    fmi2CallbackFunctions callbacks = fmi2_callbacks(&LOGGED_FROM);
    fmi2Component c = fmu.fmi2Instantiate("thread", fmi2CoSimulation, job->guid, job->resources, &callbacks, fmi2False, fmi2False);
    if (!c) FAIL("fmi2Instantiate");
    if (fmu.fmi2SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) > fmi2Warning) FAIL("fmi2SetupExperiment");
    if (fmu.fmi2EnterInitializationMode(c) > fmi2Warning) FAIL("fmi2EnterInitializationMode");
    if (fmu.fmi2ExitInitializationMode(c) > fmi2Warning) FAIL("fmi2ExitInitializationMode");
    for (long k = 0; k < job->steps; ++k)
        if (fmu.fmi2DoStep(c, (double)k * job->h, job->h, fmi2True) > fmi2Warning) FAIL("fmi2DoStep");
    if (fmu.fmi2Terminate(c) > fmi2Warning) FAIL("fmi2Terminate");
done:
    if (c) fmu.fmi2FreeInstance(c);
    fmi2_unload(&fmu);
    return NULL;
}

int main(int argc, char** argv) {
    if (argc < 6 || (argc - 3) % 3 != 0) {
        fprintf(stderr, "usage: %s STEPS STEP_SIZE BINARY RESOURCE_URI GUID [...]\n", argv[0]);
        return 2;
    }
    int n = (argc - 3) / 3;
    Job* jobs = calloc((size_t)n, sizeof(Job));
    pthread_t* threads = calloc((size_t)n, sizeof(pthread_t));
    if (!jobs || !threads) return 2;
    pthread_barrier_init(&start_together, NULL, (unsigned)n);
    for (int i = 0; i < n; ++i) {
        jobs[i] = (Job){argv[3 + 3 * i], argv[4 + 3 * i], argv[5 + 3 * i], atol(argv[1]), atof(argv[2]), 0};
        pthread_create(&threads[i], NULL, run, &jobs[i]);
    }
    int failed = 0;
    for (int i = 0; i < n; ++i) {
        pthread_join(threads[i], NULL);
        failed |= jobs[i].failed;
    }
    pthread_barrier_destroy(&start_together);
    free(jobs);
    free(threads);
    return failed ? 4 : 0;
}
