/*
 * A C master for valgrind memcheck (scripts/test.sh, step "valgrind"): loads the FMU's shared
 * library with dlopen and drives 100 instances through everything that allocates or frees:
 * instantiate, set parameters and inputs (good and refused, so that error messages are
 * formatted and logged), input derivatives, initialization, steps, gets of values and output
 * derivatives, FMU states (get, set, serialize, deserialize, free; some left to
 * fmi2FreeInstance), a refused corrupted state, reset, terminate, free.
 *
 *   cc -std=c11 -Wall -Wextra -Werror -o driver tests/valgrind/driver.c -ldl
 *   valgrind --leak-check=full --error-exitcode=1 ./driver target/release/libtramcar_brake.so GUID
 *
 * With a third argument `scenario` it runs the DefaultExperiment instead (tolerance 1e-8,
 * 0 to 10 s, communication step 0.01 s) and prints every output at every communication point
 * as the hex bits of the doubles (Booleans as 0 and 1), for comparing binaries bit for bit.
 * On Windows (built with mingw, `x86_64-w64-mingw32-gcc ... -o driver.exe`) the library is
 * loaded with LoadLibraryA/GetProcAddress instead of dlopen/dlsym (tests/python/test_platforms.py
 * runs it under wine over the FMU's win64 DLL).
 *
 * Exits 0 when every call returned what it must, 1 otherwise (with a message on stderr).
 * The FMI 2.0 C types are declared here (as in fmi2TypesPlatform.h / fmi2FunctionTypes.h).
 */
#define _POSIX_C_SOURCE 200809L
#ifdef _WIN32
#include <windows.h>
#else
#include <dlfcn.h>
#endif
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stddef.h>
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
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;

typedef struct {
    void (*logger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String, fmi2String, ...);
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

/* value references of the variable table (src/variables.rs) */
enum {
    VR_TRAMCAR_MASS = 0,
    VR_ABSORBER_COUNT = 7,
    VR_EXTERNAL_FORCE = 30,
    VR_BRAKING_DISTANCE = 31,
    VR_TRAMCAR_POSITION = 34,
    VR_TRAMCAR_VELOCITY = 35,
    VR_ROPE_PAYOUT = 38,
    VR_ARRESTED = 45,
};

static struct {
    fmi2Component (*instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    void (*freeInstance)(fmi2Component);
    fmi2Status (*setDebugLogging)(fmi2Component, fmi2Boolean, size_t, const fmi2String[]);
    fmi2Status (*setupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                                  fmi2Real);
    fmi2Status (*enterInitializationMode)(fmi2Component);
    fmi2Status (*exitInitializationMode)(fmi2Component);
    fmi2Status (*terminate)(fmi2Component);
    fmi2Status (*reset)(fmi2Component);
    fmi2Status (*getReal)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
    fmi2Status (*getInteger)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Integer[]);
    fmi2Status (*getBoolean)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Boolean[]);
    fmi2Status (*setReal)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
    fmi2Status (*setInteger)(fmi2Component, const fmi2ValueReference[], size_t,
                             const fmi2Integer[]);
    fmi2Status (*setString)(fmi2Component, const fmi2ValueReference[], size_t,
                            const fmi2String[]);
    fmi2Status (*getFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*setFMUstate)(fmi2Component, fmi2FMUstate);
    fmi2Status (*freeFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*serializedFMUstateSize)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*serializeFMUstate)(fmi2Component, fmi2FMUstate, fmi2Byte[], size_t);
    fmi2Status (*deSerializeFMUstate)(fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate *);
    fmi2Status (*setRealInputDerivatives)(fmi2Component, const fmi2ValueReference[], size_t,
                                          const fmi2Integer[], const fmi2Real[]);
    fmi2Status (*getRealOutputDerivatives)(fmi2Component, const fmi2ValueReference[], size_t,
                                           const fmi2Integer[], fmi2Real[]);
    fmi2Status (*doStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
    fmi2Status (*getRealStatus)(fmi2Component, int, fmi2Real *);
} fmi;

static int failures = 0;
static unsigned long messages = 0;

/* A printf-style logger as a C master has one: formats the message (FMI 2.0: a format string
 * for the variadic arguments) and counts it; prints it with DRIVER_VERBOSE set. */
static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    char text[4096];
    va_list args;
    (void)env;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    messages++;
    if (getenv("DRIVER_VERBOSE")) {
        fprintf(stderr, "[%s] %d %s: %s\n", instance, (int)status, category, text);
    }
}

#define EXPECT(call, status)                                                                  \
    do {                                                                                      \
        fmi2Status got_ = (call);                                                             \
        if (got_ != (status)) {                                                               \
            fprintf(stderr, "driver.c:%d: %s returned %d, expected %d\n", __LINE__, #call,    \
                    (int)got_, (int)(status));                                                \
            failures++;                                                                       \
        }                                                                                     \
    } while (0)

#ifdef _WIN32
typedef HMODULE library;
static library open_library(const char *path) { return LoadLibraryA(path); }
static const char *library_error(void) {
    static char text[64];
    snprintf(text, sizeof text, "Windows error %lu", (unsigned long)GetLastError());
    return text;
}
static void *library_symbol(library lib, const char *name) {
    void *p;
    FARPROC f = GetProcAddress(lib, name);
    memcpy(&p, &f, sizeof p);
    return p;
}
static void close_library(library lib) { FreeLibrary(lib); }
#else
typedef void *library;
static library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static const char *library_error(void) { return dlerror(); }
static void *library_symbol(library lib, const char *name) { return dlsym(lib, name); }
static void close_library(library lib) { dlclose(lib); }
#endif

static void *symbol(library lib, const char *name) {
    void *p = library_symbol(lib, name);
    if (!p) {
        fprintf(stderr, "driver: %s not found: %s\n", name, library_error());
        exit(2);
    }
    return p;
}

/* The bits of a double, as the hex of a uint64_t. */
static uint64_t bits(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

/* The DefaultExperiment (tolerance 1e-8, 0 to 10 s, step 0.01 s), printing the outputs (Reals
 * then Booleans, in value-reference order: those of target/fmu/TramcarBrake_ref.csv) at every
 * communication point t_i = i * 0.01. */
static int scenario(const char *guid, const fmi2CallbackFunctions *cb) {
    enum { FIRST_REAL = 31, REALS = 12, FIRST_BOOLEAN = 43, BOOLEANS = 5, STEPS = 1000 };
    fmi2ValueReference rvr[REALS], bvr[BOOLEANS];
    for (int i = 0; i < REALS; i++) rvr[i] = FIRST_REAL + i;
    for (int i = 0; i < BOOLEANS; i++) bvr[i] = FIRST_BOOLEAN + i;
    fmi2Component c = fmi.instantiate("scenario", fmi2CoSimulation, guid, "", cb, 0, 0);
    if (!c) {
        fprintf(stderr, "driver: fmi2Instantiate returned NULL\n");
        return 1;
    }
    EXPECT(fmi.setupExperiment(c, 1, 1e-8, 0.0, 1, 10.0), fmi2OK);
    EXPECT(fmi.enterInitializationMode(c), fmi2OK);
    EXPECT(fmi.exitInitializationMode(c), fmi2OK);
    fmi2Real r[REALS];
    fmi2Boolean b[BOOLEANS];
    for (int i = 0; i <= STEPS && failures == 0; i++) {
        const double t = i * 0.01;
        if (i > 0) {
            const double previous = (i - 1) * 0.01;
            EXPECT(fmi.doStep(c, previous, t - previous, 1), fmi2OK);
        }
        EXPECT(fmi.getReal(c, rvr, REALS, r), fmi2OK);
        EXPECT(fmi.getBoolean(c, bvr, BOOLEANS, b), fmi2OK);
        printf("%016" PRIx64, bits(t));
        for (int k = 0; k < REALS; k++) printf(",%016" PRIx64, bits(r[k]));
        for (int k = 0; k < BOOLEANS; k++) printf(",%d", b[k] != 0);
        printf("\n");
    }
    EXPECT(fmi.terminate(c), fmi2OK);
    fmi.freeInstance(c);
    printf("driver: scenario, braking distance %016" PRIx64 " (%.17g m), %d failures\n",
           bits(r[0]), r[0], failures);
    return failures == 0 ? 0 : 1;
}

/* One instance through its life; returns the braking distance at the end. */
static double one_instance(int k, const char *guid, const fmi2CallbackFunctions *cb) {
    char name[64];
    snprintf(name, sizeof name, "valgrind-%d", k);
    fmi2Component c = fmi.instantiate(name, fmi2CoSimulation, guid, "file:///tmp", cb, 0, k % 2);
    if (!c) {
        fprintf(stderr, "driver: fmi2Instantiate returned NULL\n");
        failures++;
        return NAN;
    }
    const fmi2ValueReference mass = VR_TRAMCAR_MASS, count = VR_ABSORBER_COUNT,
                             force = VR_EXTERNAL_FORCE, out = VR_BRAKING_DISTANCE;
    const fmi2Real bad_mass = -1.0, nan = NAN, good_mass = 3000.0 + k;
    const fmi2Integer bad_count = 0;
    const fmi2String text = "x";

    /* refusals before initialization: messages are formatted and logged */
    EXPECT(fmi.setReal(c, &mass, 1, &bad_mass), fmi2Error);
    EXPECT(fmi.setReal(c, &mass, 1, &nan), fmi2Error);
    EXPECT(fmi.setInteger(c, &count, 1, &bad_count), fmi2Error);
    EXPECT(fmi.setString(c, &mass, 1, &text), fmi2Error);
    EXPECT(fmi.doStep(c, 0.0, 0.1, 1), fmi2Error);
    EXPECT(fmi.setReal(c, &mass, 1, &good_mass), fmi2OK);
    {
        const fmi2String categories[] = {"logEvents", "logStatusError"};
        EXPECT(fmi.setDebugLogging(c, 1, 2, categories), fmi2OK);
    }
    /* an input derivative kept until the model exists, and in a state taken before init */
    const fmi2Integer one = 1, two = 2;
    const fmi2Real slope = 100.0;
    EXPECT(fmi.setRealInputDerivatives(c, &force, 1, &one, &slope), fmi2OK);
    EXPECT(fmi.setRealInputDerivatives(c, &force, 1, &two, &slope), fmi2Error);
    fmi2FMUstate early = NULL;
    EXPECT(fmi.getFMUstate(c, &early), fmi2OK);

    EXPECT(fmi.setupExperiment(c, 1, 1e-8, 0.0, 1, 10.0), fmi2OK);
    EXPECT(fmi.enterInitializationMode(c), fmi2OK);
    fmi2Real value = 0.0;
    EXPECT(fmi.getReal(c, &out, 1, &value), fmi2OK);
    EXPECT(fmi.exitInitializationMode(c), fmi2OK);

    double t = 0.0;
    const double h = 0.01;
    for (int i = 0; i < 40; i++) {
        EXPECT(fmi.doStep(c, t, h, 1), fmi2OK);
        t = (i + 1) * h;
    }
    /* values, output derivatives, refusals while stepping */
    const fmi2ValueReference reals[] = {VR_BRAKING_DISTANCE, VR_TRAMCAR_POSITION,
                                        VR_TRAMCAR_VELOCITY, VR_ROPE_PAYOUT};
    fmi2Real values[4];
    EXPECT(fmi.getReal(c, reals, 4, values), fmi2OK);
    fmi2Integer n_abs = 0;
    EXPECT(fmi.getInteger(c, &count, 1, &n_abs), fmi2OK);
    const fmi2ValueReference arrested = VR_ARRESTED;
    fmi2Boolean b = -1;
    EXPECT(fmi.getBoolean(c, &arrested, 1, &b), fmi2OK);
    const fmi2ValueReference dvr[] = {VR_TRAMCAR_POSITION, VR_TRAMCAR_POSITION, VR_ROPE_PAYOUT};
    const fmi2Integer dorder[] = {1, 2, 1};
    fmi2Real d[3];
    EXPECT(fmi.getRealOutputDerivatives(c, dvr, 3, dorder, d), fmi2OK);
    const fmi2Integer three = 3;
    EXPECT(fmi.getRealOutputDerivatives(c, dvr, 1, &three, d), fmi2Error);
    EXPECT(fmi.setReal(c, &force, 1, &nan), fmi2Error);
    EXPECT(fmi.setReal(c, &mass, 1, &good_mass), fmi2Error);
    EXPECT(fmi.doStep(c, t + 1.0, h, 1), fmi2Error);
    EXPECT(fmi.doStep(c, t, -h, 1), fmi2Error);
    EXPECT(fmi.setRealInputDerivatives(c, &force, 1, &one, &slope), fmi2OK);

    /* FMU state: save, serialize, deserialize, restore, step both ways */
    fmi2FMUstate saved = NULL, restored = NULL, leaked_to_free_instance = NULL;
    EXPECT(fmi.getFMUstate(c, &saved), fmi2OK);
    size_t size = 0;
    EXPECT(fmi.serializedFMUstateSize(c, saved, &size), fmi2OK);
    fmi2Byte *bytes = malloc(size);
    EXPECT(fmi.serializeFMUstate(c, saved, bytes, size), fmi2OK);
    EXPECT(fmi.deSerializeFMUstate(c, bytes, size, &restored), fmi2OK);
    EXPECT(fmi.deSerializeFMUstate(c, bytes, size - 1, &leaked_to_free_instance), fmi2Error);
    bytes[size / 2] ^= 0x10;
    EXPECT(fmi.deSerializeFMUstate(c, bytes, size, &leaked_to_free_instance), fmi2Error);
    free(bytes);
    for (int i = 0; i < 20; i++) {
        EXPECT(fmi.doStep(c, t + i * h, h, 1), fmi2OK);
    }
    fmi2Real first = 0.0, second = 0.0;
    EXPECT(fmi.getReal(c, &out, 1, &first), fmi2OK);
    EXPECT(fmi.setFMUstate(c, restored), fmi2OK);
    for (int i = 0; i < 20; i++) {
        EXPECT(fmi.doStep(c, t + i * h, h, 1), fmi2OK);
    }
    EXPECT(fmi.getReal(c, &out, 1, &second), fmi2OK);
    if (first != second) {
        fprintf(stderr, "driver: the restored state did not continue identically\n");
        failures++;
    }
    fmi2Real last = 0.0;
    EXPECT(fmi.getRealStatus(c, 2 /* fmi2LastSuccessfulTime */, &last), fmi2OK);
    EXPECT(fmi.freeFMUstate(c, &saved), fmi2OK);
    EXPECT(fmi.freeFMUstate(c, &saved), fmi2OK); /* *state == NULL: nothing to do */
    /* another state left to fmi2FreeInstance */
    EXPECT(fmi.getFMUstate(c, &leaked_to_free_instance), fmi2OK);
    EXPECT(fmi.terminate(c), fmi2OK);
    EXPECT(fmi.getReal(c, &out, 1, &value), fmi2OK);
    /* back to the start: the early state (instantiated, with a pending input derivative) */
    EXPECT(fmi.reset(c), fmi2OK);
    EXPECT(fmi.setFMUstate(c, early), fmi2OK);
    EXPECT(fmi.freeFMUstate(c, &early), fmi2OK);
    EXPECT(fmi.freeFMUstate(c, &restored), fmi2OK);
    fmi.freeInstance(c);
    return value;
}

int main(int argc, char **argv) {
    if (argc != 3 && !(argc == 4 && strcmp(argv[3], "scenario") == 0)) {
        fprintf(stderr, "usage: %s path/to/libtramcar_brake.so GUID [scenario]\n", argv[0]);
        return 2;
    }
    library lib = open_library(argv[1]);
    if (!lib) {
        fprintf(stderr, "driver: cannot load %s: %s\n", argv[1], library_error());
        return 2;
    }
#define LOAD(field, name) *(void **)(&fmi.field) = symbol(lib, name)
    LOAD(instantiate, "fmi2Instantiate");
    LOAD(freeInstance, "fmi2FreeInstance");
    LOAD(setDebugLogging, "fmi2SetDebugLogging");
    LOAD(setupExperiment, "fmi2SetupExperiment");
    LOAD(enterInitializationMode, "fmi2EnterInitializationMode");
    LOAD(exitInitializationMode, "fmi2ExitInitializationMode");
    LOAD(terminate, "fmi2Terminate");
    LOAD(reset, "fmi2Reset");
    LOAD(getReal, "fmi2GetReal");
    LOAD(getInteger, "fmi2GetInteger");
    LOAD(getBoolean, "fmi2GetBoolean");
    LOAD(setReal, "fmi2SetReal");
    LOAD(setInteger, "fmi2SetInteger");
    LOAD(setString, "fmi2SetString");
    LOAD(getFMUstate, "fmi2GetFMUstate");
    LOAD(setFMUstate, "fmi2SetFMUstate");
    LOAD(freeFMUstate, "fmi2FreeFMUstate");
    LOAD(serializedFMUstateSize, "fmi2SerializedFMUstateSize");
    LOAD(serializeFMUstate, "fmi2SerializeFMUstate");
    LOAD(deSerializeFMUstate, "fmi2DeSerializeFMUstate");
    LOAD(setRealInputDerivatives, "fmi2SetRealInputDerivatives");
    LOAD(getRealOutputDerivatives, "fmi2GetRealOutputDerivatives");
    LOAD(doStep, "fmi2DoStep");
    LOAD(getRealStatus, "fmi2GetRealStatus");

    fmi2CallbackFunctions cb = {logger, calloc, free, NULL, NULL};
    if (argc == 4) {
        const int status = scenario(argv[2], &cb);
        close_library(lib);
        return status;
    }
    /* a wrong GUID: NULL, with a message */
    if (fmi.instantiate("wrong", fmi2CoSimulation, "{nope}", "", &cb, 0, 0) != NULL) {
        fprintf(stderr, "driver: a wrong GUID was accepted\n");
        failures++;
    }
    double distance = 0.0;
    for (int k = 0; k < 100; k++) {
        distance = one_instance(k, argv[2], &cb);
    }
    /* without callbacks */
    fmi2Component quiet = fmi.instantiate("quiet", fmi2CoSimulation, argv[2], "", NULL, 0, 0);
    if (quiet) {
        const fmi2ValueReference mass = VR_TRAMCAR_MASS;
        const fmi2Real bad = -1.0;
        EXPECT(fmi.setReal(quiet, &mass, 1, &bad), fmi2Error);
        fmi.freeInstance(quiet);
    } else {
        failures++;
    }
    close_library(lib);
    printf("driver: 100 instances, %lu messages logged, last braking distance %.6f m (bits %016" PRIx64
           "), %d failures\n",
           messages, distance, bits(distance), failures);
    return failures == 0 && messages > 0 && distance > 0.0 ? 0 : 1;
}
