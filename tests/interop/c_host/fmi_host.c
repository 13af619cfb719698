/* A minimal FMI 2.0 co-simulation host written in C, standing in for the C hosts
 * (FMU Compliance Checker, fmusim, the OMSimulator command line) that do not link
 * libpython: it runs an extracted FMU with inputs held and prints its outputs.
 *
 *   fmi_host DIR IDENTIFIER GUID STEPS STEP [set VR=VALUE ...] get VR [VR ...]
 *
 * Prints one line "t v1 v2 ..." after the last step.  Exit 0 on success, 1 on a
 * failed FMI call, 2 on bad usage or a library that cannot be loaded.
 */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>
#include "fmi2Functions.h"

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status, fmi2String category,
                   fmi2String message, ...) {
    fprintf(stderr, "[%s] %d %s: %s\n", name ? name : "?", (int)status, category ? category : "", message);
}

#define LOAD(var, type, name) \
    type var = (type)dlsym(lib, name); \
    if (!var) { fprintf(stderr, "fmi_host: %s missing\n", name); return 2; }
#define CHECK(call, what) \
    if ((call) > fmi2Warning) { fprintf(stderr, "fmi_host: %s failed\n", what); return 1; }

int main(int argc, char **argv) {
    if (argc < 8) { fprintf(stderr, "usage: fmi_host DIR IDENTIFIER GUID STEPS STEP [set VR=V ...] get VR ...\n"); return 2; }
    const char *dir = argv[1], *id = argv[2], *guid = argv[3];
    long steps = atol(argv[4]);
    double h = atof(argv[5]);
    char path[4096], uri[4096];
    snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", dir, id);
    snprintf(uri, sizeof uri, "file://%s/resources", dir);
    void *lib = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "fmi_host: %s\n", dlerror()); return 2; }
    LOAD(instantiate, fmi2InstantiateTYPE *, "fmi2Instantiate")
    LOAD(setup, fmi2SetupExperimentTYPE *, "fmi2SetupExperiment")
    LOAD(enter, fmi2EnterInitializationModeTYPE *, "fmi2EnterInitializationMode")
    LOAD(exit_, fmi2ExitInitializationModeTYPE *, "fmi2ExitInitializationMode")
    LOAD(set_real, fmi2SetRealTYPE *, "fmi2SetReal")
    LOAD(get_real, fmi2GetRealTYPE *, "fmi2GetReal")
    LOAD(do_step, fmi2DoStepTYPE *, "fmi2DoStep")
    LOAD(terminate, fmi2TerminateTYPE *, "fmi2Terminate")
    LOAD(free_instance, fmi2FreeInstanceTYPE *, "fmi2FreeInstance")

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    fmi2Component c = instantiate("host", fmi2CoSimulation, guid, uri, &cb, fmi2False, fmi2True);
    if (!c) { fprintf(stderr, "fmi_host: fmi2Instantiate failed\n"); return 1; }
    CHECK(setup(c, fmi2False, 0.0, 0.0, fmi2False, 0.0), "fmi2SetupExperiment")

    fmi2ValueReference set_vr[64], get_vr[64];
    fmi2Real set_v[64], get_v[64];
    size_t n_set = 0, n_get = 0;
    int mode = 0; /* 1: set, 2: get */
    for (int i = 6; i < argc; i++) {
        if (!strcmp(argv[i], "set")) { mode = 1; continue; }
        if (!strcmp(argv[i], "get")) { mode = 2; continue; }
        if (mode == 1 && n_set < 64) {
            char *eq = strchr(argv[i], '=');
            if (!eq) { fprintf(stderr, "fmi_host: expected VR=VALUE, got %s\n", argv[i]); return 2; }
            set_vr[n_set] = (fmi2ValueReference)atol(argv[i]);
            set_v[n_set++] = atof(eq + 1);
        } else if (mode == 2 && n_get < 64) {
            get_vr[n_get++] = (fmi2ValueReference)atol(argv[i]);
        } else { fprintf(stderr, "fmi_host: unexpected %s\n", argv[i]); return 2; }
    }
    CHECK(enter(c), "fmi2EnterInitializationMode")
    CHECK(set_real(c, set_vr, n_set, set_v), "fmi2SetReal")  /* inputs (and exact parameters), held */
    CHECK(exit_(c), "fmi2ExitInitializationMode")
    for (long n = 0; n < steps; n++) {
        CHECK(do_step(c, n * h, h, fmi2True), "fmi2DoStep")
    }
    CHECK(get_real(c, get_vr, n_get, get_v), "fmi2GetReal")
    printf("%.17g", steps * h);
    for (size_t i = 0; i < n_get; i++) printf(" %.17g", get_v[i]);
    printf("\n");
    fflush(stdout);
    terminate(c);
    free_instance(c);
    _exit(0); /* no library teardown: pythonfmu's can crash at exit (docs/master.md) */
}
