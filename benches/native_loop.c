/* Native closed-loop benchmark (benches/native_loop.sh): a C master dlopen()s the plant and the
 * controller binaries of the packaged FMUs and runs the contract's Gauss-Seidel loop at 4 ms,
 * SOB+RFNR at its defaults, through FMI 2.0 or FMI 3.0. One step is the six calls
 *   plant get q, qdot; ctrl set q, qdot; ctrl get u; plant set u; ctrl doStep; plant doStep
 * with the work they do (a 4 ms plant step, a controller sample). Prints the median and minimum
 * ns per step over ROUNDS rounds of STEPS steps (20 s each), and a checksum of the trajectory.
 *
 * usage: native_loop 2|3 PLANT_SO PLANT_TOKEN CTRL_SO CTRL_TOKEN  PQ PQDOT PU  CQ CQDOT CU  H
 * (the value references of plant q, qdot, u and controller q, qdot, u, and the communication
 * step: the controller's DefaultExperiment stepSize, read by the caller). */
#include <dlfcn.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#define ROUNDS 7
#define STEPS 5000
static double H; /* the communication step, from the command line */

typedef unsigned int vr_t;

/* ---- FMI 2.0 ---------------------------------------------------------------------------- */
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, int);
    void *componentEnvironment;
} fmi2Callbacks;
static void log_fmi2(void *env, const char *name, int status, const char *cat, const char *msg, ...) {
    (void)env; (void)cat;
    if (status >= 3) fprintf(stderr, "[%s] status %d: %s\n", name, status, msg);
}
typedef void *(*inst2_t)(const char *, int, const char *, const char *, const fmi2Callbacks *, int, int);
typedef int (*setup2_t)(void *, int, double, double, int, double);
typedef int (*mode2_t)(void *);
typedef int (*real2_t)(void *, const vr_t *, size_t, double *);
typedef int (*step2_t)(void *, double, double, int);
typedef void (*free_t)(void *);

/* ---- FMI 3.0 ---------------------------------------------------------------------------- */
static void log_fmi3(void *env, int status, const char *cat, const char *msg) {
    (void)env; (void)cat;
    if (status >= 3) fprintf(stderr, "status %d: %s\n", status, msg);
}
typedef void *(*inst3_t)(const char *, const char *, const char *, int, int, int, int, const vr_t *, size_t,
                         void *, void (*)(void *, int, const char *, const char *), void *);
typedef int (*init3_t)(void *, int, double, double, int, double);
typedef int (*mode3_t)(void *);
typedef int (*real3_t)(void *, const vr_t *, size_t, double *, size_t);
typedef int (*step3_t)(void *, double, double, int, int *, int *, int *, double *);

typedef struct {
    void *lib, *inst;
    real2_t get2, set2; step2_t step2;
    real3_t get3, set3; step3_t step3;
    free_t free;
} fmu;

static void *sym(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) { fprintf(stderr, "missing %s\n", name); exit(2); }
    return p;
}

static void check(int status, const char *what) {
    if (status > 1) { fprintf(stderr, "%s returned %d\n", what, status); exit(3); }
}

static fmu load(int version, const char *so, const char *token, const char *name) {
    fmu f = {0};
    f.lib = dlopen(so, RTLD_NOW | RTLD_LOCAL);
    if (!f.lib) { fprintf(stderr, "%s\n", dlerror()); exit(2); }
    if (version == 2) {
        static fmi2Callbacks callbacks = {log_fmi2, calloc, free, NULL, NULL};
        f.inst = ((inst2_t)sym(f.lib, "fmi2Instantiate"))(name, 1, token, "file:///tmp", &callbacks, 0, 0);
        if (!f.inst) { fprintf(stderr, "instantiate %s failed\n", name); exit(3); }
        check(((setup2_t)sym(f.lib, "fmi2SetupExperiment"))(f.inst, 0, 0.0, 0.0, 0, 0.0), "setup");
        check(((mode2_t)sym(f.lib, "fmi2EnterInitializationMode"))(f.inst), "enter init");
        check(((mode2_t)sym(f.lib, "fmi2ExitInitializationMode"))(f.inst), "exit init");
        f.get2 = (real2_t)sym(f.lib, "fmi2GetReal");
        f.set2 = (real2_t)sym(f.lib, "fmi2SetReal");
        f.step2 = (step2_t)sym(f.lib, "fmi2DoStep");
        f.free = (free_t)sym(f.lib, "fmi2FreeInstance");
    } else {
        f.inst = ((inst3_t)sym(f.lib, "fmi3InstantiateCoSimulation"))(name, token, "/tmp", 0, 0, 0, 0, NULL, 0,
                                                                      NULL, log_fmi3, NULL);
        if (!f.inst) { fprintf(stderr, "instantiate %s failed\n", name); exit(3); }
        check(((init3_t)sym(f.lib, "fmi3EnterInitializationMode"))(f.inst, 0, 0.0, 0.0, 0, 0.0), "enter init");
        check(((mode3_t)sym(f.lib, "fmi3ExitInitializationMode"))(f.inst), "exit init");
        f.get3 = (real3_t)sym(f.lib, "fmi3GetFloat64");
        f.set3 = (real3_t)sym(f.lib, "fmi3SetFloat64");
        f.step3 = (step3_t)sym(f.lib, "fmi3DoStep");
        f.free = (free_t)sym(f.lib, "fmi3FreeInstance");
    }
    return f;
}

static int get(const fmu *f, const vr_t *vr, size_t n, double *x) {
    return f->get2 ? f->get2(f->inst, vr, n, x) : f->get3(f->inst, vr, n, x, n);
}
static int set(const fmu *f, const vr_t *vr, size_t n, double *x) {
    return f->set2 ? f->set2(f->inst, vr, n, x) : f->set3(f->inst, vr, n, x, n);
}
static int step(const fmu *f, double t) {
    if (f->step2) return f->step2(f->inst, t, H, 1);
    int event, terminate, early;
    double last;
    return f->step3(f->inst, t, H, 1, &event, &terminate, &early, &last);
}

static double now(void) {
    struct timespec ts;
    clock_gettime(CLOCK_MONOTONIC, &ts);
    return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

static int by_value(const void *a, const void *b) {
    double x = *(const double *)a, y = *(const double *)b;
    return (x > y) - (x < y);
}

int main(int argc, char **argv) {
    if (argc != 13) { fprintf(stderr, "usage: see the header of native_loop.c\n"); return 1; }
    H = strtod(argv[12], NULL);
    int version = atoi(argv[1]);
    vr_t plant_out[2] = {(vr_t)atoi(argv[6]), (vr_t)atoi(argv[7])}, plant_in[1] = {(vr_t)atoi(argv[8])};
    vr_t ctrl_in[2] = {(vr_t)atoi(argv[9]), (vr_t)atoi(argv[10])}, ctrl_out[1] = {(vr_t)atoi(argv[11])};
    double per_step[ROUNDS], checksum = 0.0;
    for (int round = 0; round < ROUNDS; round++) {
        fmu plant = load(version, argv[2], argv[3], "plant");
        fmu ctrl = load(version, argv[4], argv[5], "ctrl");
        double y[2], u[1];
        double start = now();
        for (int k = 0; k < STEPS; k++) {
            double t = k * H;
            check(get(&plant, plant_out, 2, y), "plant get");
            check(set(&ctrl, ctrl_in, 2, y), "ctrl set");
            check(get(&ctrl, ctrl_out, 1, u), "ctrl get");
            check(set(&plant, plant_in, 1, u), "plant set");
            check(step(&ctrl, t), "ctrl step");
            check(step(&plant, t), "plant step");
            checksum += u[0];
        }
        per_step[round] = (now() - start) / STEPS * 1e9;
        plant.free(plant.inst);
        ctrl.free(ctrl.inst);
        dlclose(plant.lib);
        dlclose(ctrl.lib);
    }
    qsort(per_step, ROUNDS, sizeof per_step[0], by_value);
    printf("FMI %d native closed loop (SOB+RFNR, %g ms, %d steps x %d rounds): median %.0f ns per step, min %.0f ns; checksum of u %.17g\n",
           version, H * 1e3, STEPS, ROUNDS, per_step[ROUNDS / 2], per_step[0], checksum / ROUNDS);
    return 0;
}
