/*
 * The DefaultExperiment of the FMI 3.0 FMU through its FMI 3.0 Co-Simulation functions, for
 * comparing binaries bit for bit (tests/python/test_platforms.py runs it natively over the
 * x86_64-linux binary and under wine over the x86_64-windows DLL of
 * target/fmu/fmi3/TramcarBrake.fmu): the FMI 3.0 twin of `driver.c ... scenario`.
 *
 *   cc -std=c11 -Wall -Wextra -Werror -o scenario3 tests/wine/scenario3.c -ldl
 *   x86_64-w64-mingw32-gcc -std=c11 -Wall -Wextra -Werror -o scenario3.exe tests/wine/scenario3.c
 *   ./scenario3 path/to/TramcarBrake.so INSTANTIATION_TOKEN [early]
 *
 * fmi3InstantiateCoSimulation, fmi3EnterInitializationMode (tolerance 1e-8, 0 to 10 s),
 * fmi3ExitInitializationMode, then fmi3DoStep at a communication step of 0.01 s, printing every
 * output (the Float64s 31..42, then the Booleans 43..47, as in driver.c and
 * extra/TramcarBrake_ref.csv) at every communication point t_i = i * 0.01 as the hex bits of
 * the doubles (Booleans as 0 and 1). Without `early` the instance has neither Event Mode nor
 * early return (fmi3DoStep is then the FMI 2.0 step); with `early` it is instantiated with
 * eventModeUsed and earlyReturnAllowed, every early return is handled with fmi3EnterEventMode,
 * fmi3UpdateDiscreteStates and fmi3EnterStepMode and printed as a line
 * "early <hex of lastSuccessfulTime>", and the run goes on from lastSuccessfulTime to the next
 * communication point.
 *
 * On Windows (mingw) the library is loaded with LoadLibraryA/GetProcAddress, elsewhere with
 * dlopen/dlsym. The FMI 3.0 C types are declared here (as in fmi3PlatformTypes.h and
 * fmi3FunctionTypes.h of the standard). Exits 0 when every call returned fmi3OK.
 */
#define _POSIX_C_SOURCE 200809L
#ifdef _WIN32
#include <windows.h>
#else
#include <dlfcn.h>
#endif
#include <inttypes.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

typedef void *fmi3Instance;
typedef void *fmi3InstanceEnvironment;
typedef uint32_t fmi3ValueReference;
typedef double fmi3Float64;
typedef bool fmi3Boolean;
typedef char fmi3Char;
typedef const fmi3Char *fmi3String;
typedef enum { fmi3OK, fmi3Warning, fmi3Discard, fmi3Error, fmi3Fatal } fmi3Status;
typedef void (*fmi3LogMessageCallback)(fmi3InstanceEnvironment, fmi3Status, fmi3String, fmi3String);
typedef void (*fmi3IntermediateUpdateCallback)(fmi3InstanceEnvironment, fmi3Float64, fmi3Boolean,
                                               fmi3Boolean, fmi3Boolean, fmi3Boolean,
                                               fmi3Boolean *, fmi3Float64 *);

static struct {
    fmi3Instance (*instantiateCoSimulation)(fmi3String, fmi3String, fmi3String, fmi3Boolean,
                                            fmi3Boolean, fmi3Boolean, fmi3Boolean,
                                            const fmi3ValueReference[], size_t,
                                            fmi3InstanceEnvironment, fmi3LogMessageCallback,
                                            fmi3IntermediateUpdateCallback);
    void (*freeInstance)(fmi3Instance);
    fmi3Status (*enterInitializationMode)(fmi3Instance, fmi3Boolean, fmi3Float64, fmi3Float64,
                                          fmi3Boolean, fmi3Float64);
    fmi3Status (*exitInitializationMode)(fmi3Instance);
    fmi3Status (*enterEventMode)(fmi3Instance);
    fmi3Status (*updateDiscreteStates)(fmi3Instance, fmi3Boolean *, fmi3Boolean *, fmi3Boolean *,
                                       fmi3Boolean *, fmi3Boolean *, fmi3Float64 *);
    fmi3Status (*enterStepMode)(fmi3Instance);
    fmi3Status (*getFloat64)(fmi3Instance, const fmi3ValueReference[], size_t, fmi3Float64[],
                             size_t);
    fmi3Status (*getBoolean)(fmi3Instance, const fmi3ValueReference[], size_t, fmi3Boolean[],
                             size_t);
    fmi3Status (*doStep)(fmi3Instance, fmi3Float64, fmi3Float64, fmi3Boolean, fmi3Boolean *,
                         fmi3Boolean *, fmi3Boolean *, fmi3Float64 *);
    fmi3Status (*terminate)(fmi3Instance);
} fmi;

static int failures = 0;
static unsigned long messages = 0;

static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message) {
    (void)env;
    messages++;
    if (getenv("DRIVER_VERBOSE")) fprintf(stderr, "%d %s: %s\n", (int)status, category, message);
}

#define EXPECT_OK(call)                                                                       \
    do {                                                                                      \
        fmi3Status got_ = (call);                                                             \
        if (got_ != fmi3OK) {                                                                 \
            fprintf(stderr, "scenario3.c:%d: %s returned %d\n", __LINE__, #call, (int)got_);  \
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
        fprintf(stderr, "scenario3: %s not found: %s\n", name, library_error());
        exit(2);
    }
    return p;
}

static uint64_t bits(double x) {
    uint64_t u;
    memcpy(&u, &x, sizeof u);
    return u;
}

int main(int argc, char **argv) {
    if (argc != 3 && !(argc == 4 && strcmp(argv[3], "early") == 0)) {
        fprintf(stderr, "usage: %s path/to/TramcarBrake.so INSTANTIATION_TOKEN [early]\n", argv[0]);
        return 2;
    }
    const bool early = argc == 4;
    library lib = open_library(argv[1]);
    if (!lib) {
        fprintf(stderr, "scenario3: cannot load %s: %s\n", argv[1], library_error());
        return 2;
    }
#define LOAD(field, name) *(void **)(&fmi.field) = symbol(lib, name)
    LOAD(instantiateCoSimulation, "fmi3InstantiateCoSimulation");
    LOAD(freeInstance, "fmi3FreeInstance");
    LOAD(enterInitializationMode, "fmi3EnterInitializationMode");
    LOAD(exitInitializationMode, "fmi3ExitInitializationMode");
    LOAD(enterEventMode, "fmi3EnterEventMode");
    LOAD(updateDiscreteStates, "fmi3UpdateDiscreteStates");
    LOAD(enterStepMode, "fmi3EnterStepMode");
    LOAD(getFloat64, "fmi3GetFloat64");
    LOAD(getBoolean, "fmi3GetBoolean");
    LOAD(doStep, "fmi3DoStep");
    LOAD(terminate, "fmi3Terminate");

    enum { FIRST_REAL = 31, REALS = 12, FIRST_BOOLEAN = 43, BOOLEANS = 5, STEPS = 1000 };
    fmi3ValueReference rvr[REALS], bvr[BOOLEANS];
    for (int i = 0; i < REALS; i++) rvr[i] = FIRST_REAL + i;
    for (int i = 0; i < BOOLEANS; i++) bvr[i] = FIRST_BOOLEAN + i;
    fmi3Instance c = fmi.instantiateCoSimulation("scenario3", argv[2], NULL, false, false, early,
                                                 early, NULL, 0, NULL, logger, NULL);
    if (!c) {
        fprintf(stderr, "scenario3: fmi3InstantiateCoSimulation returned NULL\n");
        close_library(lib);
        return 1;
    }
    EXPECT_OK(fmi.enterInitializationMode(c, true, 1e-8, 0.0, true, 10.0));
    EXPECT_OK(fmi.exitInitializationMode(c));
    if (early) EXPECT_OK(fmi.enterStepMode(c)); /* eventModeUsed: Event Mode after initialization */
    fmi3Float64 r[REALS];
    fmi3Boolean b[BOOLEANS];
    int returns = 0;
    for (int i = 0; i <= STEPS && failures == 0; i++) {
        const double t = i * 0.01;
        double now = i > 0 ? (i - 1) * 0.01 : t;
        while (now < t && failures == 0) {
            fmi3Boolean event = false, terminate = false, early_return = false;
            fmi3Float64 last = now;
            EXPECT_OK(fmi.doStep(c, now, t - now, true, &event, &terminate, &early_return, &last));
            if (terminate) {
                fprintf(stderr, "scenario3: terminateSimulation at %.17g s\n", now);
                failures++;
            }
            if (early_return) {
                if (!early || !(last > now && last <= t)) {
                    fprintf(stderr, "scenario3: early return at %.17g in [%.17g, %.17g]\n", last, now, t);
                    failures++;
                    break;
                }
                printf("early %016" PRIx64 "\n", bits(last));
                returns++;
                now = last;
            } else {
                now = t;
            }
            if (event) {
                fmi3Boolean discrete = false, terminate2 = false, nominals = false, values = false,
                            next_defined = false;
                fmi3Float64 next = 0.0;
                if (!early) {
                    fprintf(stderr, "scenario3: eventHandlingNeeded without Event Mode\n");
                    failures++;
                    break;
                }
                EXPECT_OK(fmi.enterEventMode(c));
                EXPECT_OK(fmi.updateDiscreteStates(c, &discrete, &terminate2, &nominals, &values,
                                                   &next_defined, &next));
                EXPECT_OK(fmi.enterStepMode(c));
            }
        }
        EXPECT_OK(fmi.getFloat64(c, rvr, REALS, r, REALS));
        EXPECT_OK(fmi.getBoolean(c, bvr, BOOLEANS, b, BOOLEANS));
        printf("%016" PRIx64, bits(t));
        for (int k = 0; k < REALS; k++) printf(",%016" PRIx64, bits(r[k]));
        for (int k = 0; k < BOOLEANS; k++) printf(",%d", b[k] ? 1 : 0);
        printf("\n");
    }
    EXPECT_OK(fmi.terminate(c));
    fmi.freeInstance(c);
    close_library(lib);
    printf("scenario3: %s, braking distance %016" PRIx64 " (%.17g m), %d early returns, %lu messages, "
           "%d failures\n",
           early ? "early return" : "plain steps", bits(r[0]), r[0], returns, messages, failures);
    return failures == 0 ? 0 : 1;
}
