/* A minimal FMI Co-Simulation master for memcheck (scripts/valgrind.sh), for FMI 2.0 and FMI 3.0
 * alike: the loop is written once, the calls that differ between the versions go through the
 * table NAMES and the few wrappers below it. It dlopen()s the binary of one unpacked FMU and loops
 *   instantiate (FMI 2.0: the variadic logger in a callbacks struct; FMI 3.0: the non-variadic
 *   logger, eventModeUsed alternating; loggingOn alternating) / start the experiment (FMI 2.0:
 *   fmi2SetupExperiment + fmi2EnterInitializationMode; FMI 3.0: fmi3EnterInitializationMode with
 *   start and stop) / an Integer (Int32) parameter cycled / exit initialization [eventModeUsed:
 *   fmi3UpdateDiscreteStates, fmi3EnterStepMode] /
 *   `steps` x (set the Real/Float64 inputs, get the outputs, doStep [FMI 3.0: its four
 *   out-pointers checked], get the outputs) [eventModeUsed: one fmi3EnterEventMode /
 *   fmi3UpdateDiscreteStates / fmi3EnterStepMode mid-run] /
 *   [FMU state: get, get again into the same state, serialized size, serialize, deserialize,
 *   set, free] / reset + re-initialise + a few steps / terminate / free instance
 * `iterations` times. Each iteration also makes a few refused calls, so the error paths (the
 * message built and handed to the logger) run under memcheck too: a foreign GUID/token at
 * instantiation (NULL), a get of an unknown value reference, a doStep with a negative step,
 * a deserialisation of a truncated blob, and per version one more (FMI 2.0: fmi2GetReal with
 * a NULL value buffer; FMI 3.0: fmi3GetFloat64 with nValues != nValueReferences and fmi3DoStep
 * with a NULL out-pointer); each must return Error (3). No Python, no interpreter noise.
 *
 * usage: valgrind_loop VERSION(2|3) SO GUID|TOKEN RESOURCES ITERATIONS STEPS STATE(0|1)
 *                      IN_VRS OUT_VRS [INT_VR INT_VALUES]
 * RESOURCES is the FMI 2.0 resource URI or the FMI 3.0 resource path (ending in a separator).
 * VRS and INT_VALUES are comma-separated lists ("-" for none). */
#include <dlfcn.h>
#include <math.h>
#include <stdarg.h>
#include <stdbool.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef uint32_t ValueReference; /* fmi2ValueReference (unsigned int) and fmi3ValueReference alike */
typedef int Status;              /* 0 OK, 1 Warning, 2 Discard, 3 Error, 4 Fatal (5 Pending, FMI 2.0) */
typedef void *Instance;          /* fmi2Component, fmi3Instance */
typedef void *FMUState;          /* fmi2FMUstate, fmi3FMUState */

/* ------------------------------------------------------------------ the version table */
enum {
    INSTANTIATE, FREE_INSTANCE, START_EXPERIMENT, ENTER_INIT, EXIT_INIT, TERMINATE, RESET, GET_FLOAT, SET_FLOAT,
    SET_INT, DO_STEP, GET_STATE, SET_STATE, FREE_STATE, STATE_SIZE, SERIALIZE, DESERIALIZE, ENTER_EVENT, ENTER_STEP,
    UPDATE_DISCRETE, N_FUNCTIONS
};
/* The function of each row in FMI 2.0 and FMI 3.0 (NULL: the version has none). */
static const char *const NAMES[N_FUNCTIONS][2] = {
    [INSTANTIATE] = {"fmi2Instantiate", "fmi3InstantiateCoSimulation"},
    [FREE_INSTANCE] = {"fmi2FreeInstance", "fmi3FreeInstance"},
    [START_EXPERIMENT] = {"fmi2SetupExperiment", "fmi3EnterInitializationMode"},
    [ENTER_INIT] = {"fmi2EnterInitializationMode", NULL},
    [EXIT_INIT] = {"fmi2ExitInitializationMode", "fmi3ExitInitializationMode"},
    [TERMINATE] = {"fmi2Terminate", "fmi3Terminate"},
    [RESET] = {"fmi2Reset", "fmi3Reset"},
    [GET_FLOAT] = {"fmi2GetReal", "fmi3GetFloat64"},
    [SET_FLOAT] = {"fmi2SetReal", "fmi3SetFloat64"},
    [SET_INT] = {"fmi2SetInteger", "fmi3SetInt32"},
    [DO_STEP] = {"fmi2DoStep", "fmi3DoStep"},
    [GET_STATE] = {"fmi2GetFMUstate", "fmi3GetFMUState"},
    [SET_STATE] = {"fmi2SetFMUstate", "fmi3SetFMUState"},
    [FREE_STATE] = {"fmi2FreeFMUstate", "fmi3FreeFMUState"},
    [STATE_SIZE] = {"fmi2SerializedFMUstateSize", "fmi3SerializedFMUStateSize"},
    [SERIALIZE] = {"fmi2SerializeFMUstate", "fmi3SerializeFMUState"},
    [DESERIALIZE] = {"fmi2DeSerializeFMUstate", "fmi3DeserializeFMUState"},
    [ENTER_EVENT] = {NULL, "fmi3EnterEventMode"},
    [ENTER_STEP] = {NULL, "fmi3EnterStepMode"},
    [UPDATE_DISCRETE] = {NULL, "fmi3UpdateDiscreteStates"},
};
static void *fn[N_FUNCTIONS];
static int version; /* 2 or 3 */

/* Signatures both versions share at the C level (fmi2Byte and fmi3Byte are both one byte). */
typedef Status (*instance_only_t)(Instance);
typedef void (*free_instance_t)(Instance);
typedef Status (*get_state_t)(Instance, FMUState *);
typedef Status (*set_state_t)(Instance, FMUState);
typedef Status (*state_size_t)(Instance, FMUState, size_t *);
typedef Status (*serialize_t)(Instance, FMUState, unsigned char *, size_t);
typedef Status (*deserialize_t)(Instance, const unsigned char *, size_t, FMUState *);
#define CALL(row, type, ...) (((type)fn[row])(__VA_ARGS__))

/* ------------------------------------------------------------------ loggers */
static int messages = 0, error_messages = 0;
static int environment_tag = 42;

static void count(Status status, const char *category, const char *text) {
    if (status >= 3) error_messages++;
    if (status >= 4) fprintf(stderr, "FMU status %d [%s]: %s\n", status, category, text);
    messages++;
}

typedef struct {
    void (*logger)(void *, const char *, Status, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, Status);
    void *componentEnvironment;
} fmi2CallbackFunctions;

static void logger2(void *env, const char *name, Status status, const char *category, const char *message, ...) {
    (void)env; (void)name;
    char text[1024];
    va_list ap;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    count(status, category, text);
}

static void logger3(void *env, Status status, const char *category, const char *message) {
    if (env != &environment_tag) fprintf(stderr, "logger: wrong instanceEnvironment %p\n", env);
    /* Touch every byte of both strings: memcheck reports them if they are not valid C strings. */
    size_t n = strlen(category) + strlen(message);
    (void)n;
    count(status, category, message);
}

/* ------------------------------------------------------------------ the calls that differ */
static fmi2CallbackFunctions callbacks2 = {logger2, calloc, free, NULL, NULL};
static const char *resources;

static Instance instantiate(const char *token, bool logging_on, bool event_mode_used) {
    if (version == 2)
        return CALL(INSTANTIATE, Instance (*)(const char *, int, const char *, const char *,
                                              const fmi2CallbackFunctions *, int, int),
                    "valgrind", 1, token, resources, &callbacks2, 0, logging_on);
    return CALL(INSTANTIATE, Instance (*)(const char *, const char *, const char *, bool, bool, bool, bool,
                                          const ValueReference *, size_t, void *, void *, void *),
                "valgrind", token, resources, false, logging_on, event_mode_used, false, NULL, 0, &environment_tag,
                (void *)logger3, NULL);
}

/* Start 0, stop 1000, into Initialization Mode. */
static Status enter_init(Instance c) {
    if (version == 2) {
        Status s = CALL(START_EXPERIMENT, Status (*)(Instance, int, double, double, int, double), c, 0, 0.0, 0.0, 1,
                        1000.0);
        return s > 1 ? s : CALL(ENTER_INIT, instance_only_t, c);
    }
    return CALL(START_EXPERIMENT, Status (*)(Instance, bool, double, double, bool, double), c, false, 0.0, 0.0, true,
                1000.0);
}

/* FMI 3.0 with eventModeUsed: the end of an event instant, then Step Mode. */
static Status leave_event_mode(Instance c) {
    bool need_update, terminate, nominals_changed, values_changed, next_defined;
    double next_time;
    Status s = CALL(UPDATE_DISCRETE, Status (*)(Instance, bool *, bool *, bool *, bool *, bool *, double *), c,
                    &need_update, &terminate, &nominals_changed, &values_changed, &next_defined, &next_time);
    return s > 1 ? s : CALL(ENTER_STEP, instance_only_t, c);
}

static Status get_float(Instance c, const ValueReference *vr, size_t n, double *values, size_t n_values) {
    if (version == 2) return CALL(GET_FLOAT, Status (*)(Instance, const ValueReference *, size_t, double *), c, vr, n,
                                  values);
    return CALL(GET_FLOAT, Status (*)(Instance, const ValueReference *, size_t, double *, size_t), c, vr, n, values,
                n_values);
}

static Status set_float(Instance c, const ValueReference *vr, size_t n, const double *values) {
    if (version == 2) return CALL(SET_FLOAT, Status (*)(Instance, const ValueReference *, size_t, const double *), c,
                                  vr, n, values);
    return CALL(SET_FLOAT, Status (*)(Instance, const ValueReference *, size_t, const double *, size_t), c, vr, n,
                values, n);
}

static Status set_int(Instance c, ValueReference vr, int32_t value) {
    if (version == 2) return CALL(SET_INT, Status (*)(Instance, const ValueReference *, size_t, const int *), c, &vr, 1,
                                  &value);
    return CALL(SET_INT, Status (*)(Instance, const ValueReference *, size_t, const int32_t *, size_t), c, &vr, 1,
                &value, 1);
}

/* doStep; with FMI 3.0 its out-arguments must say: no event, no termination, no early return,
 * lastSuccessfulTime = t + h (a wrong one is reported as status 99). `null_out` passes a NULL
 * out-pointer (FMI 3.0 only, a refused call). */
static Status do_step(Instance c, double t, double h, bool no_set_prior, bool null_out) {
    if (version == 2) return CALL(DO_STEP, Status (*)(Instance, double, double, int), c, t, h, no_set_prior);
    bool event_needed = true, terminate = true, early = true;
    double last = -1.0;
    Status s = CALL(DO_STEP, Status (*)(Instance, double, double, bool, bool *, bool *, bool *, double *), c, t, h,
                    no_set_prior, &event_needed, null_out ? NULL : &terminate, &early, &last);
    if (s <= 1 && (event_needed || terminate || early || last != t + h)) {
        fprintf(stderr, "fmi3DoStep out-arguments %d %d %d %.17g at t = %.17g\n", event_needed, terminate, early, last,
                t);
        return 99;
    }
    return s;
}

/* ------------------------------------------------------------------ the loop */
#define CHECK(call) \
    do { Status s_ = (call); \
         if (s_ > 1) { fprintf(stderr, "%s:%d: %s returned %d\n", __FILE__, __LINE__, #call, s_); return 3; } \
    } while (0)
#define REFUSED(call) \
    do { Status s_ = (call); \
         if (s_ != 3) { fprintf(stderr, "%s:%d: %s returned %d, expected Error\n", __FILE__, __LINE__, #call, s_); return 3; } \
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
    if (argc < 10 || (strcmp(argv[1], "2") != 0 && strcmp(argv[1], "3") != 0)) {
        fprintf(stderr, "usage: %s VERSION(2|3) SO GUID|TOKEN RESOURCES ITERATIONS STEPS STATE IN_VRS OUT_VRS "
                        "[INT_VR INT_VALUES]\n", argv[0]);
        return 2;
    }
    version = atoi(argv[1]);
    const char *so = argv[2], *token = argv[3];
    resources = argv[4];
    int iterations = atoi(argv[5]), steps = atoi(argv[6]), use_state = atoi(argv[7]);
    long tmp[64];
    ValueReference in_vr[64], out_vr[64], int_vr = 0;
    size_t n_in = parse_list(argv[8], tmp, 64);
    for (size_t i = 0; i < n_in; i++) in_vr[i] = (ValueReference)tmp[i];
    size_t n_out = parse_list(argv[9], tmp, 64);
    for (size_t i = 0; i < n_out; i++) out_vr[i] = (ValueReference)tmp[i];
    long int_values[16];
    size_t n_int = 0;
    if (argc >= 12) {
        int_vr = (ValueReference)atol(argv[10]);
        n_int = parse_list(argv[11], int_values, 16);
    }
    if (n_out == 0) { fprintf(stderr, "no Real/Float64 outputs\n"); return 2; }

    void *lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!lib) { fprintf(stderr, "dlopen %s: %s\n", so, dlerror()); return 2; }
    for (int f = 0; f < N_FUNCTIONS; f++) {
        const char *name = NAMES[f][version - 2];
        if (name && !(fn[f] = dlsym(lib, name))) { fprintf(stderr, "missing symbol %s\n", name); return 2; }
    }

    const double h = 0.004;
    const ValueReference unknown_vr = 0xFFFFFFFFu;
    double in[64], out[64], checksum = 0.0;
    size_t state_bytes = 0;

    for (int it = 0; it < iterations; it++) {
        /* Refused: a foreign GUID/token (NULL, with a message to the logger). */
        if (instantiate("{not-the-token}", false, false)) {
            fprintf(stderr, "instantiation with a wrong GUID/token succeeded\n");
            return 3;
        }
        bool event_mode_used = version == 3 && it % 2 == 1;
        bool logging_on = version == 2 ? it % 2 == 1 : (it / 2) % 2 == 1;
        Instance c = instantiate(token, logging_on, event_mode_used);
        if (!c) { fprintf(stderr, "%s failed in iteration %d\n", NAMES[INSTANTIATE][version - 2], it); return 3; }
        for (int run = 0; run < 2; run++) { /* run 1: after reset */
            CHECK(enter_init(c));
            if (n_int) CHECK(set_int(c, int_vr, (int32_t)int_values[(it + run) % n_int]));
            CHECK(CALL(EXIT_INIT, instance_only_t, c));
            if (event_mode_used) CHECK(leave_event_mode(c)); /* Event Mode after initialisation */
            int n = run == 0 ? steps : steps / 10;
            FMUState saved = NULL;
            for (int k = 0; k < n; k++) {
                for (size_t i = 0; i < n_in; i++) in[i] = 0.01 * sin(0.05 * k + (double)i);
                CHECK(set_float(c, in_vr, n_in, in));
                CHECK(get_float(c, out_vr, n_out, out, n_out)); /* direct feedthrough, if any */
                CHECK(do_step(c, k * h, h, true, false));
                CHECK(get_float(c, out_vr, n_out, out, n_out));
                for (size_t i = 0; i < n_out; i++) checksum += out[i];
                if (run == 0 && k == n / 4) {
                    /* Refused calls: the error path (message, logger) under memcheck. */
                    REFUSED(get_float(c, &unknown_vr, 1, out, 1));
                    REFUSED(do_step(c, (k + 1) * h, -h, true, false));
                    if (version == 2) REFUSED(get_float(c, out_vr, 1, NULL, 1));
                    if (version == 3 && n_out > 1) REFUSED(get_float(c, out_vr, n_out, out, n_out - 1));
                    if (version == 3) REFUSED(do_step(c, (k + 1) * h, h, true, true));
                    if (event_mode_used) { /* an event instant mid-run */
                        CHECK(CALL(ENTER_EVENT, instance_only_t, c));
                        CHECK(leave_event_mode(c));
                    }
                }
                if (use_state && run == 0 && k == n / 2) {
                    /* A state kept, updated in place (getting into a non-NULL state), serialised,
                     * deserialised into a second one and restored from it. */
                    CHECK(CALL(GET_STATE, get_state_t, c, &saved));
                    CHECK(CALL(GET_STATE, get_state_t, c, &saved));
                    size_t size = 0;
                    CHECK(CALL(STATE_SIZE, state_size_t, c, saved, &size));
                    unsigned char *buffer = malloc(size);
                    CHECK(CALL(SERIALIZE, serialize_t, c, saved, buffer, size));
                    FMUState copy = NULL;
                    REFUSED(CALL(DESERIALIZE, deserialize_t, c, buffer, size / 2, &copy)); /* truncated */
                    if (copy) { fprintf(stderr, "refused deserialisation returned a state\n"); return 3; }
                    CHECK(CALL(DESERIALIZE, deserialize_t, c, buffer, size, &copy));
                    CHECK(CALL(SET_STATE, set_state_t, c, copy));
                    CHECK(CALL(FREE_STATE, get_state_t, c, &copy));
                    if (copy) { fprintf(stderr, "freeing the FMU state left the pointer set\n"); return 3; }
                    free(buffer);
                    state_bytes = size;
                }
            }
            if (saved) {
                CHECK(CALL(SET_STATE, set_state_t, c, saved)); /* back to mid-run, then one more step */
                CHECK(do_step(c, (n / 2 + 1) * h, h, false, false));
                CHECK(CALL(FREE_STATE, get_state_t, c, &saved));
            }
            CHECK(CALL(TERMINATE, instance_only_t, c));
            if (run == 0) CHECK(CALL(RESET, instance_only_t, c));
        }
        CALL(FREE_INSTANCE, free_instance_t, c);
    }
    /* Instances left unfreed on purpose would show as leaks: none here. The library stays
     * loaded until exit, as in a master. */
    printf("%s: FMI %d.0, %d iterations x %d steps, FMU state %s (%zu bytes), %d log messages (%d errors), "
           "checksum %.6g\n", so, version, iterations, steps, use_state ? "serialised" : "not supported", state_bytes,
           messages, error_messages, checksum);
    return 0;
}
