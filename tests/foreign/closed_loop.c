/* A small FMI 2.0 master for the cross-built binaries (python_tests/test_foreign_binaries.py):
 * compiled for Windows x86_64 (mingw-w64, run under wine) and Linux aarch64 (run under
 * qemu-user), and natively for the reference run. It loads the plant and controller binaries,
 * runs the contract's Gauss-Seidel loop for 5000 steps of H (20 s at the declared 4 ms) with the
 * controller in MODE, and prints one line per step: t, plant q, qdot, z and controller u, as
 * exact hex floats (%a).
 *
 * usage: closed_loop PLANT_LIB PLANT_GUID CTRL_LIB CTRL_GUID MODE
 *        (value references read by the caller: plant q=2 qdot=3 z=4 u=0, ctrl q=0 qdot=1 u=5 mode)
 * The value references are passed after MODE: PQ PQDOT PZ PU CQ CQDOT CU CMODE, then the
 * communication step H (the controller's DefaultExperiment stepSize, read by the caller too). */
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#ifdef _WIN32
#include <windows.h>
static void *open_library(const char *path) { return (void *)LoadLibraryA(path); }
static void *symbol(void *lib, const char *name) { return (void *)GetProcAddress((HMODULE)lib, name); }
#else
#include <dlfcn.h>
static void *open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *symbol(void *lib, const char *name) { return dlsym(lib, name); }
#endif

typedef unsigned int vr_t;
typedef struct {
    void (*logger)(void *, const char *, int, const char *, const char *, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(void *, int);
    void *componentEnvironment;
} callbacks_t;

static void logger(void *env, const char *name, int status, const char *category, const char *message, ...) {
    (void)env; (void)category;
    char text[1024];
    va_list ap;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message, ap);
    va_end(ap);
    if (status >= 2) fprintf(stderr, "[%s] status %d: %s\n", name, status, text);
}

typedef void *(*instantiate_t)(const char *, int, const char *, const char *, const callbacks_t *, int, int);
typedef int (*setup_t)(void *, int, double, double, int, double);
typedef int (*mode_t_)(void *);
typedef int (*real_t)(void *, const vr_t *, size_t, double *);
typedef int (*integer_t)(void *, const vr_t *, size_t, const int *);
typedef int (*step_t)(void *, double, double, int);

typedef struct {
    void *lib, *c;
    real_t get, set;
    integer_t set_integer;
    step_t step;
} fmu;

static void *need(void *lib, const char *name) {
    void *p = symbol(lib, name);
    if (!p) { fprintf(stderr, "missing symbol %s\n", name); exit(2); }
    return p;
}

static void ok(int status, const char *what) {
    if (status > 1) { fprintf(stderr, "%s returned %d\n", what, status); exit(3); }
}

static callbacks_t callbacks = {logger, calloc, free, NULL, NULL};

static fmu load(const char *path, const char *guid, const char *name) {
    fmu f;
    f.lib = open_library(path);
    if (!f.lib) { fprintf(stderr, "cannot load %s\n", path); exit(2); }
    f.c = ((instantiate_t)need(f.lib, "fmi2Instantiate"))(name, 1, guid, "file:///", &callbacks, 0, 0);
    if (!f.c) { fprintf(stderr, "fmi2Instantiate %s failed\n", name); exit(3); }
    f.get = (real_t)need(f.lib, "fmi2GetReal");
    f.set = (real_t)need(f.lib, "fmi2SetReal");
    f.set_integer = (integer_t)need(f.lib, "fmi2SetInteger");
    f.step = (step_t)need(f.lib, "fmi2DoStep");
    ok(((setup_t)need(f.lib, "fmi2SetupExperiment"))(f.c, 0, 0.0, 0.0, 1, 20.0), "fmi2SetupExperiment");
    ok(((mode_t_)need(f.lib, "fmi2EnterInitializationMode"))(f.c), "fmi2EnterInitializationMode");
    return f;
}

static void start(const fmu *f) {
    ok(((mode_t_)need(f->lib, "fmi2ExitInitializationMode"))(f->c), "fmi2ExitInitializationMode");
}

int main(int argc, char **argv) {
    if (argc != 15) { fprintf(stderr, "usage: see closed_loop.c\n"); return 1; }
    vr_t vr[8];
    for (int i = 0; i < 8; i++) vr[i] = (vr_t)atoi(argv[6 + i]);
    vr_t plant_out[3] = {vr[0], vr[1], vr[2]}, plant_in[1] = {vr[3]};
    vr_t ctrl_in[2] = {vr[4], vr[5]}, ctrl_out[1] = {vr[6]}, ctrl_mode[1] = {vr[7]};
    fmu plant = load(argv[1], argv[2], "plant");
    fmu ctrl = load(argv[3], argv[4], "ctrl");
    int mode = atoi(argv[5]);
    ok(ctrl.set_integer(ctrl.c, ctrl_mode, 1, &mode), "set mode");
    start(&plant);
    start(&ctrl);
    const double h = strtod(argv[14], NULL);
    double y[3], u[1];
    for (int k = 0; k <= 5000; k++) {
        double t = k * h;
        ok(plant.get(plant.c, plant_out, 3, y), "plant get");
        ok(ctrl.set(ctrl.c, ctrl_in, 2, y), "ctrl set");
        ok(ctrl.get(ctrl.c, ctrl_out, 1, u), "ctrl get");
        ok(plant.set(plant.c, plant_in, 1, u), "plant set");
        printf("%a %a %a %a %a\n", t, y[0], y[1], y[2], u[0]);
        if (k < 5000) {
            ok(ctrl.step(ctrl.c, t, h, 1), "ctrl step");
            ok(plant.step(plant.c, t, h, 1), "plant step");
        }
    }
    return 0;
}
