/* A native co-simulation host for the ema FMU: loads the FMU's shared library with dlopen,
 * instantiates it for Co-Simulation and times fmi3DoStep at a 1 ms communication step,
 * at rest and along a command profile whose value it sets at every communication point
 * (held over the step, as a co-simulation master holds it). It prints the mean cost of a
 * doStep in each run and the largest tracking error |command - rod_position| seen at the
 * communication points along the profile.
 *
 * Build and run: crates/ema-bench/fmi/run.sh (builds the library, compiles this file with
 * gcc, runs it on the built-in profile).
 * Usage: harness LIBRARY.so PROFILE.csv [REST_STEPS]
 */
#define _POSIX_C_SOURCE 199309L
#include <dlfcn.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

typedef void *fmi3Instance;
typedef int fmi3Status; /* fmi3OK = 0 */
typedef uint32_t fmi3ValueReference;
typedef void (*fmi3LogMessageCallback)(void *, fmi3Status, const char *, const char *);

typedef fmi3Instance (*Instantiate)(const char *, const char *, const char *, bool, bool, bool,
                                    bool, const fmi3ValueReference *, size_t, void *,
                                    fmi3LogMessageCallback, void *);
typedef fmi3Status (*EnterInitialization)(fmi3Instance, bool, double, double, bool, double);
typedef fmi3Status (*Plain)(fmi3Instance);
typedef fmi3Status (*SetFloat64)(fmi3Instance, const fmi3ValueReference *, size_t,
                                 const double *, size_t);
typedef fmi3Status (*GetFloat64)(fmi3Instance, const fmi3ValueReference *, size_t, double *,
                                 size_t);
typedef fmi3Status (*DoStep)(fmi3Instance, double, double, bool, bool *, bool *, bool *,
                             double *);
typedef void (*FreeInstance)(fmi3Instance);

static const char *TOKEN = "{6d1c0f5e-ema-fmi-3-0-reference-actuator}";
static const fmi3ValueReference POSITION_COMMAND = 1; /* the first input */
static const fmi3ValueReference ROD_POSITION = 107;   /* state 7 */
static const double STEP = 1e-3;

static void logger(void *env, fmi3Status status, const char *category, const char *message) {
    (void)env;
    fprintf(stderr, "[%d %s] %s\n", status, category, message);
}

static void *symbol(void *library, const char *name) {
    void *address = dlsym(library, name);
    if (address == NULL) {
        fprintf(stderr, "missing symbol %s: %s\n", name, dlerror());
        exit(2);
    }
    return address;
}

static double now(void) {
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* The profile: time in s, command in mm, linearly interpolated, held outside its range. */
typedef struct {
    double *time;
    double *value;
    size_t count;
} Profile;

static Profile read_profile(const char *path) {
    Profile p = {NULL, NULL, 0};
    FILE *file = fopen(path, "r");
    if (file == NULL) {
        perror(path);
        exit(2);
    }
    size_t capacity = 1024;
    p.time = malloc(capacity * sizeof(double));
    p.value = malloc(capacity * sizeof(double));
    char line[256];
    if (fgets(line, sizeof line, file) == NULL) { /* header */
        exit(2);
    }
    double t, x;
    while (fscanf(file, "%lf,%lf", &t, &x) == 2) {
        if (p.count == capacity) {
            capacity *= 2;
            p.time = realloc(p.time, capacity * sizeof(double));
            p.value = realloc(p.value, capacity * sizeof(double));
        }
        p.time[p.count] = t;
        p.value[p.count] = 1e-3 * x;
        p.count++;
    }
    fclose(file);
    return p;
}

static double command_at(const Profile *p, double t) {
    if (t <= p->time[0]) return p->value[0];
    if (t >= p->time[p->count - 1]) return p->value[p->count - 1];
    size_t lo = 0, hi = p->count - 1;
    while (hi - lo > 1) {
        size_t mid = (lo + hi) / 2;
        if (p->time[mid] <= t) lo = mid; else hi = mid;
    }
    double w = (t - p->time[lo]) / (p->time[hi] - p->time[lo]);
    return p->value[lo] + w * (p->value[hi] - p->value[lo]);
}

typedef struct {
    Instantiate instantiate;
    EnterInitialization enter;
    Plain exit_initialization, terminate;
    SetFloat64 set;
    GetFloat64 get;
    DoStep step;
    FreeInstance free_instance;
} Api;

static fmi3Instance start(const Api *api) {
    fmi3Instance instance = api->instantiate("harness", TOKEN, NULL, false, false, false, false,
                                             NULL, 0, NULL, logger, NULL);
    if (instance == NULL || api->enter(instance, false, 0.0, 0.0, false, 0.0) != 0 ||
        api->exit_initialization(instance) != 0) {
        fprintf(stderr, "instantiation failed\n");
        exit(1);
    }
    return instance;
}

static void do_step(const Api *api, fmi3Instance instance, double t) {
    bool event, terminate, early;
    double last;
    if (api->step(instance, t, STEP, true, &event, &terminate, &early, &last) != 0) {
        fprintf(stderr, "fmi3DoStep failed at t = %g s\n", t);
        exit(1);
    }
}

int main(int argc, char **argv) {
    if (argc < 3) {
        fprintf(stderr, "usage: %s LIBRARY.so PROFILE.csv [REST_STEPS]\n", argv[0]);
        return 2;
    }
    long rest_steps = argc > 3 ? atol(argv[3]) : 40000;
    void *library = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (library == NULL) {
        fprintf(stderr, "dlopen: %s\n", dlerror());
        return 2;
    }
    Api api = {
        (Instantiate)symbol(library, "fmi3InstantiateCoSimulation"),
        (EnterInitialization)symbol(library, "fmi3EnterInitializationMode"),
        (Plain)symbol(library, "fmi3ExitInitializationMode"),
        (Plain)symbol(library, "fmi3Terminate"),
        (SetFloat64)symbol(library, "fmi3SetFloat64"),
        (GetFloat64)symbol(library, "fmi3GetFloat64"),
        (DoStep)symbol(library, "fmi3DoStep"),
        (FreeInstance)symbol(library, "fmi3FreeInstance"),
    };
    Profile profile = read_profile(argv[2]);

    /* At rest: the command stays 0 and is set at every point all the same. */
    fmi3Instance instance = start(&api);
    double zero = 0.0;
    double begin = now();
    for (long k = 0; k < rest_steps; k++) {
        api.set(instance, &POSITION_COMMAND, 1, &zero, 1);
        do_step(&api, instance, (double)k * STEP);
    }
    double rest = (now() - begin) / (double)rest_steps;
    api.terminate(instance);
    api.free_instance(instance);

    /* Along the profile. */
    instance = start(&api);
    double end = profile.time[profile.count - 1];
    long steps = (long)(end / STEP + 0.5);
    double worst = 0.0, worst_time = 0.0;
    double stepping = 0.0;
    for (long k = 0; k < steps; k++) {
        double t = (double)k * STEP;
        double command = command_at(&profile, t);
        double t0 = now();
        api.set(instance, &POSITION_COMMAND, 1, &command, 1);
        do_step(&api, instance, t);
        stepping += now() - t0;
        double rod;
        api.get(instance, &ROD_POSITION, 1, &rod, 1);
        double reached = command_at(&profile, (double)(k + 1) * STEP);
        double error = reached > rod ? reached - rod : rod - reached;
        if (error > worst) {
            worst = error;
            worst_time = (double)(k + 1) * STEP;
        }
    }
    api.terminate(instance);
    api.free_instance(instance);

    printf("rest: %ld doStep of %g s, %.3f us each\n", rest_steps, STEP, 1e6 * rest);
    printf("profile: %ld doStep of %g s, %.3f us each (set + doStep)\n", steps, STEP,
           1e6 * stepping / (double)steps);
    printf("profile: max |command - rod_position| at the communication points %.6e m "
           "(t = %.3f s)\n", worst, worst_time);
    dlclose(library);
    return 0;
}
