/* A minimal FMI 3.0 Co-Simulation master for memcheck (scripts/valgrind.sh), the FMI 3 twin of
 * valgrind_loop.c: dlopen()s the binary of one unpacked FMI 3.0 FMU and loops
 *   fmi3InstantiateCoSimulation (non-variadic logger; eventModeUsed and loggingOn alternate) /
 *   fmi3EnterInitializationMode (start, stop) / an Int32 parameter cycled / exit initialization
 *   [eventModeUsed: fmi3UpdateDiscreteStates, fmi3EnterStepMode] /
 *   `steps` x (fmi3SetFloat64 inputs, fmi3GetFloat64 outputs, fmi3DoStep with its four
 *   out-pointers, fmi3GetFloat64 outputs) [eventModeUsed: one fmi3EnterEventMode /
 *   fmi3UpdateDiscreteStates / fmi3EnterStepMode mid-run] /
 *   [FMU state: get, get again into the same state, serialized size, serialize, deserialize,
 *   set, free] / reset + re-initialise + a few steps / terminate / fmi3FreeInstance
 * `iterations` times. Each iteration also makes a few refused calls, so the error paths (the
 * message built and handed to the logger) run under memcheck too: a token mismatch at
 * instantiation (NULL), fmi3GetFloat64 with nValues != nValueReferences, fmi3DoStep with a NULL
 * out-pointer, fmi3DeserializeFMUState of a truncated blob; each must return fmi3Error (3).
 *
 * usage: valgrind_loop3 SO TOKEN RESOURCE_PATH ITERATIONS STEPS STATE(0|1)
 *                       IN_VRS OUT_VRS [INT_VR INT_VALUES]
 * VRS and INT_VALUES are comma-separated lists ("-" for none). */
#include <dlfcn.h>
#include <math.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef void *fmi3FMUState;
typedef uint32_t fmi3ValueReference;
typedef double fmi3Float64;
typedef int32_t fmi3Int32;
typedef bool fmi3Boolean;
typedef uint8_t fmi3Byte;
typedef const char *fmi3String;
typedef int fmi3Status; /* 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal */

typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment, fmi3Float64, fmi3Boolean, fmi3Boolean,
                                               fmi3Boolean, fmi3Boolean, fmi3Boolean *, fmi3Float64 *);

static int messages = 0, error_messages = 0;
static int environment_tag = 42;
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category, fmi3String message) {
    if (env != &environment_tag) fprintf(stderr, "logger: wrong instanceEnvironment %p\n", env);
    /* Touch every byte of both strings: memcheck reports them if they are not valid C strings. */
    size_t n = strlen(category) + strlen(message);
    (void)n;
    if (status >= 3) error_messages++;
    if (status >= 4) fprintf(stderr, "FMU status %d [%s]: %s\n", status, category, message);
    messages++;
}

typedef fmi3Instance (*fmi3InstantiateCoSimulation_t)(fmi3String, fmi3String, fmi3String, fmi3Boolean, fmi3Boolean,
                                                       fmi3Boolean, fmi3Boolean, const fmi3ValueReference *, size_t,
                                                       fmi3InstanceEnvironment, fmi3LogMessageCallback,
                                                       fmi3IntermediateUpdateCallback);
typedef void (*fmi3FreeInstance_t)(fmi3Instance);
typedef fmi3Status (*fmi3EnterInitializationMode_t)(fmi3Instance, fmi3Boolean, fmi3Float64, fmi3Float64, fmi3Boolean,
                                                    fmi3Float64);
typedef fmi3Status (*fmi3ExitInitializationMode_t)(fmi3Instance);
typedef fmi3Status (*fmi3EnterEventMode_t)(fmi3Instance);
typedef fmi3Status (*fmi3EnterStepMode_t)(fmi3Instance);
typedef fmi3Status (*fmi3UpdateDiscreteStates_t)(fmi3Instance, fmi3Boolean *, fmi3Boolean *, fmi3Boolean *,
                                                 fmi3Boolean *, fmi3Boolean *, fmi3Float64 *);
typedef fmi3Status (*fmi3Terminate_t)(fmi3Instance);
typedef fmi3Status (*fmi3Reset_t)(fmi3Instance);
typedef fmi3Status (*fmi3GetFloat64_t)(fmi3Instance, const fmi3ValueReference *, size_t, fmi3Float64 *, size_t);
typedef fmi3Status (*fmi3SetFloat64_t)(fmi3Instance, const fmi3ValueReference *, size_t, const fmi3Float64 *, size_t);
typedef fmi3Status (*fmi3SetInt32_t)(fmi3Instance, const fmi3ValueReference *, size_t, const fmi3Int32 *, size_t);
typedef fmi3Status (*fmi3DoStep_t)(fmi3Instance, fmi3Float64, fmi3Float64, fmi3Boolean, fmi3Boolean *, fmi3Boolean *,
                                   fmi3Boolean *, fmi3Float64 *);
typedef fmi3Status (*fmi3GetFMUState_t)(fmi3Instance, fmi3FMUState *);
typedef fmi3Status (*fmi3SetFMUState_t)(fmi3Instance, fmi3FMUState);
typedef fmi3Status (*fmi3FreeFMUState_t)(fmi3Instance, fmi3FMUState *);
typedef fmi3Status (*fmi3SerializedFMUStateSize_t)(fmi3Instance, fmi3FMUState, size_t *);
typedef fmi3Status (*fmi3SerializeFMUState_t)(fmi3Instance, fmi3FMUState, fmi3Byte *, size_t);
typedef fmi3Status (*fmi3DeserializeFMUState_t)(fmi3Instance, const fmi3Byte *, size_t, fmi3FMUState *);

#define LOAD(name) \
    name##_t name = (name##_t)dlsym(lib, #name); \
    if (!name) { fprintf(stderr, "missing symbol %s\n", #name); return 2; }
#define CHECK(call) \
    do { fmi3Status s_ = (call); \
         if (s_ > 1) { fprintf(stderr, "%s:%d: %s returned %d\n", __FILE__, __LINE__, #call, s_); return 3; } \
    } while (0)
#define REFUSED(call) \
    do { fmi3Status s_ = (call); \
         if (s_ != 3) { fprintf(stderr, "%s:%d: %s returned %d, expected fmi3Error\n", __FILE__, __LINE__, #call, s_); return 3; } \
    } while (0)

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
        fprintf(stderr, "usage: %s SO TOKEN RESOURCE_PATH ITERATIONS STEPS STATE IN_VRS OUT_VRS [INT_VR INT_VALUES]\n",
                argv[0]);
        return 2;
    }
    const char *so = argv[1], *token = argv[2], *resources = argv[3];
    int iterations = atoi(argv[4]), steps = atoi(argv[5]), use_state = atoi(argv[6]);
    long tmp[64];
    fmi3ValueReference in_vr[64], out_vr[64], int_vr = 0;
    size_t n_in = parse_list(argv[7], tmp, 64);
    for (size_t i = 0; i < n_in; i++) in_vr[i] = (fmi3ValueReference)tmp[i];
    size_t n_out = parse_list(argv[8], tmp, 64);
    for (size_t i = 0; i < n_out; i++) out_vr[i] = (fmi3ValueReference)tmp[i];
    long int_values[16];
    size_t n_int = 0;
    if (argc >= 11) {
        int_vr = (fmi3ValueReference)atol(argv[9]);
        n_int = parse_list(argv[10], int_values, 16);
    }
    if (n_out == 0) { fprintf(stderr, "no Float64 outputs\n"); return 2; }

    void *lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen %s: %s\n", so, dlerror()); return 2; }
    LOAD(fmi3InstantiateCoSimulation) LOAD(fmi3FreeInstance) LOAD(fmi3EnterInitializationMode)
    LOAD(fmi3ExitInitializationMode) LOAD(fmi3EnterEventMode) LOAD(fmi3EnterStepMode)
    LOAD(fmi3UpdateDiscreteStates) LOAD(fmi3Terminate) LOAD(fmi3Reset) LOAD(fmi3GetFloat64)
    LOAD(fmi3SetFloat64) LOAD(fmi3SetInt32) LOAD(fmi3DoStep) LOAD(fmi3GetFMUState) LOAD(fmi3SetFMUState)
    LOAD(fmi3FreeFMUState) LOAD(fmi3SerializedFMUStateSize) LOAD(fmi3SerializeFMUState)
    LOAD(fmi3DeserializeFMUState)

    const double h = 0.004;
    double in[64], out[64], checksum = 0.0;
    size_t state_bytes = 0;
    void *env = &environment_tag;

    for (int it = 0; it < iterations; it++) {
        /* Refused: a foreign token (NULL, with a message to the logger). */
        fmi3Instance bad = fmi3InstantiateCoSimulation("valgrind", "{not-the-token}", resources, false, false, false,
                                                       false, NULL, 0, env, logger, NULL);
        if (bad) { fprintf(stderr, "instantiation with a wrong token succeeded\n"); return 3; }

        bool event_mode_used = it % 2 == 1;
        fmi3Instance c = fmi3InstantiateCoSimulation("valgrind", token, resources, false, (it / 2) % 2 == 1,
                                                     event_mode_used, false, NULL, 0, env, logger, NULL);
        if (!c) { fprintf(stderr, "fmi3InstantiateCoSimulation failed in iteration %d\n", it); return 3; }
        for (int run = 0; run < 2; run++) { /* run 1: after fmi3Reset */
            CHECK(fmi3EnterInitializationMode(c, false, 0.0, 0.0, true, 1000.0));
            if (n_int) {
                fmi3Int32 v = (fmi3Int32)int_values[(it + run) % n_int];
                CHECK(fmi3SetInt32(c, &int_vr, 1, &v, 1));
            }
            CHECK(fmi3ExitInitializationMode(c));
            fmi3Boolean need_update, terminate, nominals_changed, values_changed, next_defined;
            fmi3Float64 next_time;
            if (event_mode_used) { /* Event Mode after initialisation: end the instant, then Step Mode */
                CHECK(fmi3UpdateDiscreteStates(c, &need_update, &terminate, &nominals_changed, &values_changed,
                                               &next_defined, &next_time));
                CHECK(fmi3EnterStepMode(c));
            }
            int n = run == 0 ? steps : steps / 10;
            fmi3FMUState saved = NULL;
            for (int k = 0; k < n; k++) {
                for (size_t i = 0; i < n_in; i++) in[i] = 0.01 * sin(0.05 * k + (double)i);
                CHECK(fmi3SetFloat64(c, in_vr, n_in, in, n_in));
                CHECK(fmi3GetFloat64(c, out_vr, n_out, out, n_out)); /* direct feedthrough, if any */
                fmi3Boolean event_needed = true, terminate_sim = true, early = true;
                fmi3Float64 last = -1.0;
                CHECK(fmi3DoStep(c, k * h, h, true, &event_needed, &terminate_sim, &early, &last));
                if (event_needed || terminate_sim || early || last != k * h + h) { /* the time reached: currentCommunicationPoint + h */
                    fprintf(stderr, "fmi3DoStep out-arguments %d %d %d %.17g at step %d\n", event_needed, terminate_sim,
                            early, last, k);
                    return 3;
                }
                CHECK(fmi3GetFloat64(c, out_vr, n_out, out, n_out));
                for (size_t i = 0; i < n_out; i++) checksum += out[i];
                if (run == 0 && k == n / 4) {
                    /* Refused calls: the error path (message, logger) under memcheck. */
                    if (n_out > 1) REFUSED(fmi3GetFloat64(c, out_vr, n_out, out, n_out - 1));
                    REFUSED(fmi3DoStep(c, (k + 1) * h, h, true, &event_needed, NULL, &early, &last));
                    if (event_mode_used) { /* an event instant mid-run */
                        CHECK(fmi3EnterEventMode(c));
                        CHECK(fmi3UpdateDiscreteStates(c, &need_update, &terminate, &nominals_changed,
                                                       &values_changed, &next_defined, &next_time));
                        CHECK(fmi3EnterStepMode(c));
                    }
                }
                if (use_state && run == 0 && k == n / 2) {
                    /* A state kept, updated in place (fmi3GetFMUState with a non-NULL state),
                     * serialised, deserialised into a second one and restored from it. */
                    CHECK(fmi3GetFMUState(c, &saved));
                    CHECK(fmi3GetFMUState(c, &saved));
                    size_t size = 0;
                    CHECK(fmi3SerializedFMUStateSize(c, saved, &size));
                    fmi3Byte *buffer = malloc(size);
                    CHECK(fmi3SerializeFMUState(c, saved, buffer, size));
                    fmi3FMUState copy = NULL;
                    REFUSED(fmi3DeserializeFMUState(c, buffer, size / 2, &copy)); /* truncated */
                    if (copy) { fprintf(stderr, "refused deserialisation returned a state\n"); return 3; }
                    CHECK(fmi3DeserializeFMUState(c, buffer, size, &copy));
                    CHECK(fmi3SetFMUState(c, copy));
                    CHECK(fmi3FreeFMUState(c, &copy));
                    if (copy) { fprintf(stderr, "fmi3FreeFMUState left the pointer set\n"); return 3; }
                    free(buffer);
                    state_bytes = size;
                }
            }
            if (saved) {
                fmi3Boolean event_needed, terminate_sim, early;
                fmi3Float64 last;
                CHECK(fmi3SetFMUState(c, saved)); /* back to mid-run, then one more step */
                CHECK(fmi3DoStep(c, (n / 2 + 1) * h, h, false, &event_needed, &terminate_sim, &early, &last));
                CHECK(fmi3FreeFMUState(c, &saved));
            }
            CHECK(fmi3Terminate(c));
            if (run == 0) CHECK(fmi3Reset(c));
        }
        fmi3FreeInstance(c);
    }
    /* Instances left unfreed on purpose would show as leaks: none here. The library stays
     * loaded until exit, as in a master. */
    printf("%s: %d iterations x %d steps, FMU state %s (%zu bytes), %d log messages (%d errors), checksum %.6g\n",
           so, iterations, steps, use_state ? "serialised" : "not supported", state_bytes, messages, error_messages,
           checksum);
    return 0;
}
