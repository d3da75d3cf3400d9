/* A minimal FMI 2.0 Co-Simulation master for memcheck (scripts/valgrind.sh): dlopen()s the
 * binary of one unpacked FMU and loops
 *   instantiate / setupExperiment / enter-exit initialization (an Integer parameter cycled) /
 *   `steps` x (setReal inputs, doStep, getReal outputs) / [FMU state: get, serialize, size,
 *   deserialize, set, free] / reset + re-initialise + a few steps / terminate / freeInstance
 * `iterations` times. No Python, no interpreter noise under valgrind.
 *
 * usage: valgrind_loop SO GUID RESOURCE_URI ITERATIONS STEPS STATE(0|1)
 *                      IN_VRS OUT_VRS [INT_VR INT_VALUES]
 * VRS and INT_VALUES are comma-separated lists ("-" for none). */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Byte;
typedef const char *fmi2String;
typedef int fmi2Status; /* 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal, 5 Pending */
typedef int fmi2Type;   /* 0 ModelExchange, 1 CoSimulation */

typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

static int messages = 0;
static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    (void)env; (void)name; (void)category;
    char text[1024];
    va_list ap;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    if (status >= 3) fprintf(stderr, "FMU [%s] status %d: %s\n", name, status, text);
    messages++;
}

#define LOAD(name) \
    name##_t name = (name##_t)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "missing symbol %s\n", #name); return 2; }
#define CHECK(call) \
    do { fmi2Status s_ = (call); \
         if (s_ > 1) { fprintf(stderr, "%s:%d: %s returned %d\n", __FILE__, __LINE__, #call, s_); return 3; } \
    } while (0)

typedef fmi2Component (*fmi2Instantiate_t)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                           const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
typedef void (*fmi2FreeInstance_t)(fmi2Component);
typedef fmi2Status (*fmi2SetupExperiment_t)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real,
                                            fmi2Boolean, fmi2Real);
typedef fmi2Status (*fmi2EnterInitializationMode_t)(fmi2Component);
typedef fmi2Status (*fmi2ExitInitializationMode_t)(fmi2Component);
typedef fmi2Status (*fmi2Terminate_t)(fmi2Component);
typedef fmi2Status (*fmi2Reset_t)(fmi2Component);
typedef fmi2Status (*fmi2GetReal_t)(fmi2Component, const fmi2ValueReference *, size_t, fmi2Real *);
typedef fmi2Status (*fmi2SetReal_t)(fmi2Component, const fmi2ValueReference *, size_t, const fmi2Real *);
typedef fmi2Status (*fmi2SetInteger_t)(fmi2Component, const fmi2ValueReference *, size_t,
                                       const fmi2Integer *);
typedef fmi2Status (*fmi2DoStep_t)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
typedef fmi2Status (*fmi2GetFMUstate_t)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*fmi2SetFMUstate_t)(fmi2Component, fmi2FMUstate);
typedef fmi2Status (*fmi2FreeFMUstate_t)(fmi2Component, fmi2FMUstate *);
typedef fmi2Status (*fmi2SerializedFMUstateSize_t)(fmi2Component, fmi2FMUstate, size_t *);
typedef fmi2Status (*fmi2SerializeFMUstate_t)(fmi2Component, fmi2FMUstate, fmi2Byte *, size_t);
typedef fmi2Status (*fmi2DeSerializeFMUstate_t)(fmi2Component, const fmi2Byte *, size_t, fmi2FMUstate *);

static size_t parse_list(const char *text, long *out, size_t max) {
    size_t n = 0;
    if (!text || strcmp(text, "-") == 0) return 0;
    const char *p = text;
    while (*p && n < max) {
        char *end;
        out[n++] = strtol(p, &end, 10);
        if (*end != ',') break;
        p = end + 1;
    }
    return n;
}

int main(int argc, char **argv) {
    if (argc < 9) {
        fprintf(stderr, "usage: %s SO GUID RESOURCE_URI ITERATIONS STEPS STATE IN_VRS OUT_VRS [INT_VR INT_VALUES]\n",
                argv[0]);
        return 2;
    }
    const char *so = argv[1], *guid = argv[2], *resources = argv[3];
    int iterations = atoi(argv[4]), steps = atoi(argv[5]), use_state = atoi(argv[6]);
    long tmp[64];
    fmi2ValueReference in_vr[64], out_vr[64], int_vr = 0;
    size_t n_in = parse_list(argv[7], tmp, 64);
    for (size_t i = 0; i < n_in; i++) in_vr[i] = (fmi2ValueReference)tmp[i];
    size_t n_out = parse_list(argv[8], tmp, 64);
    for (size_t i = 0; i < n_out; i++) out_vr[i] = (fmi2ValueReference)tmp[i];
    long int_values[16];
    size_t n_int = 0;
    if (argc >= 11) {
        int_vr = (fmi2ValueReference)atol(argv[9]);
        n_int = parse_list(argv[10], int_values, 16);
    }

    void *lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen %s: %s\n", so, dlerror()); return 2; }
    LOAD(fmi2Instantiate) LOAD(fmi2FreeInstance) LOAD(fmi2SetupExperiment)
    LOAD(fmi2EnterInitializationMode) LOAD(fmi2ExitInitializationMode) LOAD(fmi2Terminate)
    LOAD(fmi2Reset) LOAD(fmi2GetReal) LOAD(fmi2SetReal) LOAD(fmi2SetInteger) LOAD(fmi2DoStep)
    LOAD(fmi2GetFMUstate) LOAD(fmi2SetFMUstate) LOAD(fmi2FreeFMUstate)
    LOAD(fmi2SerializedFMUstateSize) LOAD(fmi2SerializeFMUstate) LOAD(fmi2DeSerializeFMUstate)

    fmi2CallbackFunctions callbacks = {logger, calloc, free, NULL, NULL};
    const double h = 0.004;
    double in[64], out[64], checksum = 0.0;
    size_t state_bytes = 0;

    for (int it = 0; it < iterations; it++) {
        fmi2Component c = fmi2Instantiate("valgrind", 1, guid, resources, &callbacks, 0, it % 2);
        if (!c) { fprintf(stderr, "fmi2Instantiate failed in iteration %d\n", it); return 3; }
        for (int run = 0; run < 2; run++) { /* run 1: after fmi2Reset */
            CHECK(fmi2SetupExperiment(c, 0, 0.0, 0.0, 1, 1000.0));
            CHECK(fmi2EnterInitializationMode(c));
            if (n_int) {
                fmi2Integer v = (fmi2Integer)int_values[(it + run) % n_int];
                CHECK(fmi2SetInteger(c, &int_vr, 1, &v));
            }
            CHECK(fmi2ExitInitializationMode(c));
            int n = run == 0 ? steps : steps / 10;
            fmi2FMUstate saved = NULL;
            for (int k = 0; k < n; k++) {
                for (size_t i = 0; i < n_in; i++) in[i] = 0.01 * sin(0.05 * k + (double)i);
                CHECK(fmi2SetReal(c, in_vr, n_in, in));
                CHECK(fmi2GetReal(c, out_vr, n_out, out)); /* direct feedthrough, if any */
                CHECK(fmi2DoStep(c, k * h, h, 1));
                CHECK(fmi2GetReal(c, out_vr, n_out, out));
                for (size_t i = 0; i < n_out; i++) checksum += out[i];
                if (use_state && run == 0 && k == n / 2) {
                    /* A state kept, updated in place (the FMI 2.0 rule for a non-NULL state),
                     * serialised, deserialised into a second one and restored from it. */
                    CHECK(fmi2GetFMUstate(c, &saved));
                    CHECK(fmi2GetFMUstate(c, &saved));
                    size_t size = 0;
                    CHECK(fmi2SerializedFMUstateSize(c, saved, &size));
                    fmi2Byte *buffer = malloc(size);
                    CHECK(fmi2SerializeFMUstate(c, saved, buffer, size));
                    fmi2FMUstate copy = NULL;
                    CHECK(fmi2DeSerializeFMUstate(c, buffer, size, &copy));
                    CHECK(fmi2SetFMUstate(c, copy));
                    CHECK(fmi2FreeFMUstate(c, &copy));
                    free(buffer);
                    state_bytes = size;
                }
            }
            if (saved) {
                CHECK(fmi2SetFMUstate(c, saved)); /* back to mid-run, then one more step */
                CHECK(fmi2DoStep(c, (n / 2 + 1) * h, h, 1));
                CHECK(fmi2FreeFMUstate(c, &saved));
            }
            CHECK(fmi2Terminate(c));
            if (run == 0) CHECK(fmi2Reset(c));
        }
        fmi2FreeInstance(c);
    }
    /* Instances left unfreed on purpose would show as leaks: none here. The library stays
     * loaded until exit, as in a master. */
    printf("%s: %d iterations x %d steps, FMU state %s (%zu bytes), %d log messages, checksum %.6g\n",
           so, iterations, steps, use_state ? "serialised" : "not supported", state_bytes, messages,
           checksum);
    return 0;
}
