/*
 * The FMI 3.0 twin of driver.c, a C master for valgrind memcheck (scripts/test.sh, step
 * "valgrind"): loads the shared library of the FMI 3.0 FMU with dlopen and drives 100 instances
 * through everything that allocates or frees, in three kinds (instance k, k % 3):
 *   0  Co-Simulation without Event Mode: plain steps;
 *   1  Co-Simulation with eventModeUsed and earlyReturnAllowed, tramcar.startPosition = -2: the
 *      steps return early at the model's events (impact, arrest), each handled with
 *      fmi3EnterEventMode, fmi3UpdateDiscreteStates and fmi3EnterStepMode;
 *   2  Model Exchange: an explicit Euler loop over fmi3GetContinuousStateDerivatives,
 *      fmi3SetTime, fmi3SetContinuousStates, fmi3GetEventIndicators and
 *      fmi3CompletedIntegratorStep, with fmi3EnterEventMode and the event iteration of
 *      fmi3UpdateDiscreteStates when an indicator changes sign (or the FMU asks for it);
 * and in each: gets and sets of Float64, Int32 and Boolean, output derivatives (Co-Simulation),
 * FMU states (get, set, serialize, deserialize, free; some left to fmi3FreeInstance), refusals
 * (bad values, calls in the wrong state, unknown value references, NULL arguments where the
 * standard lets the FMU check them, corrupted serialized states), each with a message through
 * a logger callback that copies the message, then fmi3Terminate, fmi3Reset (back to a state
 * saved before initialization and a second short run) and fmi3FreeInstance. Before and after:
 * refused instantiations (wrong token, NULL name or token, required intermediate variables,
 * Scheduled Execution), calls with a NULL instance, and an instance without a logger.
 *
 * It includes the FMI 3.0 headers of the standard (fmi3FunctionTypes.h, as shipped with the
 * fmi-sys crate) so that every call is type-checked against the standard's own function types:
 *
 *   cc -std=c11 -Wall -Wextra -Werror -I .../fmi-sys-0.6.0/fmi-standard3/headers \
 *       -o driver3 tests/valgrind/driver3.c -ldl -lm
 *   valgrind --leak-check=full --error-exitcode=1 ./driver3 path/to/TramcarBrake.so TOKEN
 *
 * Exits 0 when every call returned what it must, 1 otherwise (with a message on stderr per
 * unexpected status); DRIVER_VERBOSE=1 prints every logged message.
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <inttypes.h>
#include <math.h>
#include <stdbool.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3FunctionTypes.h"

/* value references of the variable table (src/variables.rs, modelDescription.xml) */
enum {
    VR_TRAMCAR_MASS = 0,
    VR_INITIAL_VELOCITY = 1,
    VR_START_POSITION = 2,
    VR_ABSORBER_COUNT = 7,
    VR_FRICTION_SURFACES = 10,
    VR_EXTERNAL_FORCE = 30,
    VR_BRAKING_DISTANCE = 31,
    VR_PEAK_ROPE_FORCE = 33,
    VR_TRAMCAR_POSITION = 34,
    VR_TRAMCAR_VELOCITY = 35,
    VR_ROPE_PAYOUT = 38,
    VR_ARREST_TIME = 42,
    VR_FIRST_BOOLEAN = 43, /* absorber.slipping .. rope.broken: 43..47 */
    VR_ARRESTED = 45,
    VR_TIME = 61,
    VR_UNKNOWN = 999,
};
enum { BOOLEANS = 5, MAX_STATES = 64, MAX_INDICATORS = 64 };

static struct {
    fmi3GetVersionTYPE *getVersion;
    fmi3SetDebugLoggingTYPE *setDebugLogging;
    fmi3InstantiateModelExchangeTYPE *instantiateModelExchange;
    fmi3InstantiateCoSimulationTYPE *instantiateCoSimulation;
    fmi3InstantiateScheduledExecutionTYPE *instantiateScheduledExecution;
    fmi3FreeInstanceTYPE *freeInstance;
    fmi3EnterInitializationModeTYPE *enterInitializationMode;
    fmi3ExitInitializationModeTYPE *exitInitializationMode;
    fmi3EnterEventModeTYPE *enterEventMode;
    fmi3TerminateTYPE *terminate;
    fmi3ResetTYPE *reset;
    fmi3GetFloat32TYPE *getFloat32;
    fmi3GetFloat64TYPE *getFloat64;
    fmi3GetInt32TYPE *getInt32;
    fmi3GetBooleanTYPE *getBoolean;
    fmi3SetFloat64TYPE *setFloat64;
    fmi3SetInt32TYPE *setInt32;
    fmi3SetBooleanTYPE *setBoolean;
    fmi3GetFMUStateTYPE *getFMUState;
    fmi3SetFMUStateTYPE *setFMUState;
    fmi3FreeFMUStateTYPE *freeFMUState;
    fmi3SerializedFMUStateSizeTYPE *serializedFMUStateSize;
    fmi3SerializeFMUStateTYPE *serializeFMUState;
    fmi3DeserializeFMUStateTYPE *deserializeFMUState;
    fmi3EnterConfigurationModeTYPE *enterConfigurationMode;
    fmi3UpdateDiscreteStatesTYPE *updateDiscreteStates;
    fmi3EnterContinuousTimeModeTYPE *enterContinuousTimeMode;
    fmi3CompletedIntegratorStepTYPE *completedIntegratorStep;
    fmi3SetTimeTYPE *setTime;
    fmi3SetContinuousStatesTYPE *setContinuousStates;
    fmi3GetContinuousStateDerivativesTYPE *getContinuousStateDerivatives;
    fmi3GetEventIndicatorsTYPE *getEventIndicators;
    fmi3GetContinuousStatesTYPE *getContinuousStates;
    fmi3GetNominalsOfContinuousStatesTYPE *getNominalsOfContinuousStates;
    fmi3GetNumberOfEventIndicatorsTYPE *getNumberOfEventIndicators;
    fmi3GetNumberOfContinuousStatesTYPE *getNumberOfContinuousStates;
    fmi3EnterStepModeTYPE *enterStepMode;
    fmi3GetOutputDerivativesTYPE *getOutputDerivatives;
    fmi3DoStepTYPE *doStep;
} fmi;

static int failures = 0;
static unsigned long messages = 0;

/* The environment of one instance: what its logger received. */
typedef struct {
    unsigned long count;    /* messages */
    unsigned long errors;   /* of them with fmi3Error or fmi3Fatal */
    char *last;             /* a copy of the last one, "category: message" (malloc'd) */
} environment;

/* The fmi3LogMessageCallback: copies the message (FMI 3.0 messages are plain text, not
 * format strings) into the instance's environment, freeing the previous copy; prints it with
 * DRIVER_VERBOSE set. */
static void logger(fmi3InstanceEnvironment env, fmi3Status status, fmi3String category,
                   fmi3String message) {
    environment *e = env;
    if (!e || !category || !message) {
        fprintf(stderr, "driver3: logger called with a NULL argument\n");
        failures++;
        return;
    }
    const size_t n = strlen(category) + strlen(message) + 3;
    char *copy = malloc(n);
    if (!copy) {
        failures++;
        return;
    }
    snprintf(copy, n, "%s: %s", category, message);
    free(e->last);
    e->last = copy;
    e->count++;
    if (status == fmi3Error || status == fmi3Fatal) e->errors++;
    messages++;
    if (getenv("DRIVER_VERBOSE")) fprintf(stderr, "%d %s\n", (int)status, copy);
}

#define EXPECT(call, status)                                                                  \
    do {                                                                                      \
        fmi3Status got_ = (call);                                                             \
        if (got_ != (status)) {                                                               \
            fprintf(stderr, "driver3.c:%d: %s returned %d, expected %d\n", __LINE__, #call,   \
                    (int)got_, (int)(status));                                                \
            failures++;                                                                       \
        }                                                                                     \
    } while (0)

/* A refusal: fmi3Error, with one more error message logged to the instance's environment. */
#define REFUSED(env, call)                                                                    \
    do {                                                                                      \
        const unsigned long before_ = (env)->errors;                                          \
        EXPECT(call, fmi3Error);                                                              \
        if ((env)->errors != before_ + 1) {                                                   \
            fprintf(stderr, "driver3.c:%d: %s: %lu error messages logged, expected 1\n",       \
                    __LINE__, #call, (env)->errors - before_);                                \
            failures++;                                                                       \
        }                                                                                     \
    } while (0)

#define CHECK(condition)                                                                      \
    do {                                                                                      \
        if (!(condition)) {                                                                   \
            fprintf(stderr, "driver3.c:%d: not true: %s\n", __LINE__, #condition);            \
            failures++;                                                                       \
        }                                                                                     \
    } while (0)

static void *symbol(void *lib, const char *name) {
    void *p = dlsym(lib, name);
    if (!p) {
        fprintf(stderr, "driver3: %s not found: %s\n", name, dlerror());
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

enum kind { CS_PLAIN, CS_EARLY_RETURN, ME };

/* ----------------------------------------------------------------- Co-Simulation */

/* Event Mode of a Co-Simulation instance with eventModeUsed: update, back to Step Mode (the
 * first time also a refused call with a NULL output argument). */
static void cs_event(fmi3Instance c, environment *env, bool first) {
    fmi3Boolean need = true, terminate = true, nominals = true, values = true, defined = true;
    fmi3Float64 next = -1.0;
    if (first) {
        /* a NULL output argument is refused, with a message */
        REFUSED(env, fmi.updateDiscreteStates(c, &need, &terminate, NULL, &values, &defined,
                                              &next));
    }
    EXPECT(fmi.updateDiscreteStates(c, &need, &terminate, &nominals, &values, &defined, &next),
           fmi3OK);
    CHECK(!need && !terminate);
    EXPECT(fmi.enterStepMode(c), fmi3OK);
}

/* n communication steps of h from t; with early return the steps that end early are handled
 * and the step goes on from there (so n counts calls of fmi3DoStep). Returns the time reached;
 * counts the early returns. */
static double cs_steps(fmi3Instance c, environment *env, enum kind kind, double t, double h,
                       int n, int *early_returns) {
    for (int i = 0; i < n; i++) {
        fmi3Boolean event = true, terminate = true, early = true;
        fmi3Float64 last = -1.0;
        EXPECT(fmi.doStep(c, t, h, true, &event, &terminate, &early, &last), fmi3OK);
        CHECK(!terminate);
        if (early) {
            CHECK(kind == CS_EARLY_RETURN && event && t < last && last < t + h);
            if (early_returns) ++*early_returns;
            EXPECT(fmi.enterEventMode(c), fmi3OK);
            cs_event(c, env, false);
            t = last;
        } else {
            CHECK(!event && last == t + h);
            t += h;
        }
    }
    return t;
}

/* ----------------------------------------------------------------- Model Exchange */

/* The event iteration in Event Mode (the first time also a refused call with a NULL output
 * argument), then Continuous-Time Mode; returns the event indicators after it in z. */
static void me_event(fmi3Instance c, environment *env, bool first, size_t nz, double *z) {
    fmi3Boolean need = true, terminate = false, nominals, values, defined;
    fmi3Float64 next;
    if (first) {
        REFUSED(env, fmi.updateDiscreteStates(c, NULL, &terminate, &nominals, &values, &defined,
                                              &next));
    }
    int iterations = 0;
    while (need && !terminate && iterations++ < 100) {
        EXPECT(fmi.updateDiscreteStates(c, &need, &terminate, &nominals, &values, &defined,
                                        &next),
               fmi3OK);
        if (failures) return;
    }
    CHECK(!need && !terminate);
    EXPECT(fmi.enterContinuousTimeMode(c), fmi3OK);
    EXPECT(fmi.getEventIndicators(c, z, nz), fmi3OK);
}

/* n explicit Euler steps of h from t in Continuous-Time Mode; returns the time reached, counts
 * the events handled. */
static double me_steps(fmi3Instance c, environment *env, double t, double h, int n,
                       size_t nx, size_t nz, int *events) {
    double x[MAX_STATES], dx[MAX_STATES], z[MAX_INDICATORS], z_before[MAX_INDICATORS];
    EXPECT(fmi.getEventIndicators(c, z_before, nz), fmi3OK);
    for (int i = 0; i < n && failures == 0; i++) {
        EXPECT(fmi.getContinuousStates(c, x, nx), fmi3OK);
        EXPECT(fmi.getContinuousStateDerivatives(c, dx, nx), fmi3OK);
        t += h;
        EXPECT(fmi.setTime(c, t), fmi3OK);
        for (size_t j = 0; j < nx; j++) x[j] += h * dx[j];
        EXPECT(fmi.setContinuousStates(c, x, nx), fmi3OK);
        EXPECT(fmi.getEventIndicators(c, z, nz), fmi3OK);
        bool crossed = false;
        for (size_t j = 0; j < nz; j++) {
            if ((z_before[j] > 0.0) != (z[j] > 0.0)) crossed = true;
        }
        fmi3Boolean enter = false, terminate = true;
        EXPECT(fmi.completedIntegratorStep(c, true, &enter, &terminate), fmi3OK);
        CHECK(!terminate);
        if (crossed || enter) {
            EXPECT(fmi.enterEventMode(c), fmi3OK);
            me_event(c, env, false, nz, z);
            if (events) ++*events;
        }
        memcpy(z_before, z, nz * sizeof z[0]);
    }
    return t;
}

/* ----------------------------------------------------------------- one instance */

/* The kinds' totals, for the summary line. */
static int early_returns_total = 0, me_events_total = 0;

/* Advance by n steps of the kind from t; returns the time reached. */
static double advance(fmi3Instance c, environment *env, enum kind kind, double t, double h,
                      int n, size_t nx, size_t nz) {
    if (kind == ME) return me_steps(c, env, t, h, n, nx, nz, &me_events_total);
    return cs_steps(c, env, kind, t, h, n, &early_returns_total);
}

/* One instance through its life; returns the braking distance at the end. */
static double one_instance(int k, const char *token) {
    const enum kind kind = (enum kind)(k % 3);
    char name[64];
    snprintf(name, sizeof name, "valgrind3-%d", k);
    environment env = {0, 0, NULL};
    fmi3Instance c;
    if (kind == ME) {
        c = fmi.instantiateModelExchange(name, token, "file:///tmp/", false, k % 2, &env, logger);
    } else {
        const bool events = kind == CS_EARLY_RETURN;
        c = fmi.instantiateCoSimulation(name, token, "file:///tmp/", false, k % 2, events, events,
                                        NULL, 0, &env, logger, NULL);
    }
    if (!c) {
        fprintf(stderr, "driver3: instantiating %s returned NULL (%s)\n", name,
                env.last ? env.last : "no message");
        free(env.last);
        failures++;
        return NAN;
    }
    const fmi3ValueReference mass = VR_TRAMCAR_MASS, count = VR_ABSORBER_COUNT,
                             out = VR_BRAKING_DISTANCE, time = VR_TIME, unknown = VR_UNKNOWN,
                             arrested = VR_ARRESTED, start_position = VR_START_POSITION;
    const fmi3Float64 bad_mass = -1.0, nan = NAN, good_mass = 3000.0 + k, one_second = 1.0;
    const fmi3Int32 bad_count = 0, good_count = 2 + k % 2;
    const fmi3Boolean yes = true;
    fmi3Float64 value = 0.0;
    fmi3Int32 integer = 0;
    fmi3Boolean boolean = false;

    /* Instantiated: refusals (bad values, read-only variables, wrong state, unknown or
     * mistyped value references, NULL arrays) each with a message */
    REFUSED(&env, fmi.setFloat64(c, &mass, 1, &bad_mass, 1));
    REFUSED(&env, fmi.setFloat64(c, &mass, 1, &nan, 1));
    REFUSED(&env, fmi.setInt32(c, &count, 1, &bad_count, 1));
    REFUSED(&env, fmi.setFloat64(c, &time, 1, &one_second, 1));
    REFUSED(&env, fmi.setBoolean(c, &arrested, 1, &yes, 1));
    REFUSED(&env, fmi.setFloat64(c, &unknown, 1, &good_mass, 1));
    REFUSED(&env, fmi.setInt32(c, &mass, 1, &good_count, 1));
    REFUSED(&env, fmi.setFloat64(c, &mass, 1, &good_mass, 2));
    REFUSED(&env, fmi.setFloat64(c, &mass, 1, NULL, 1));
    REFUSED(&env, fmi.getFloat64(c, &out, 1, &value, 1));
    REFUSED(&env, fmi.enterConfigurationMode(c));
    if (kind == ME) {
        REFUSED(&env, fmi.enterContinuousTimeMode(c));
    } else {
        fmi3Boolean event, terminate, early;
        fmi3Float64 last;
        REFUSED(&env, fmi.doStep(c, 0.0, 0.1, true, &event, &terminate, &early, &last));
    }
    /* parameters, good */
    {
        const fmi3ValueReference vrs[] = {VR_TRAMCAR_MASS, VR_INITIAL_VELOCITY};
        const fmi3Float64 values[] = {good_mass, 4.0 + 0.01 * k};
        EXPECT(fmi.setFloat64(c, vrs, 2, values, 2), fmi3OK);
        const fmi3ValueReference ivrs[] = {VR_ABSORBER_COUNT, VR_FRICTION_SURFACES};
        const fmi3Int32 ivalues[] = {good_count, 4};
        EXPECT(fmi.setInt32(c, ivrs, 2, ivalues, 2), fmi3OK);
        EXPECT(fmi.setFloat64(c, NULL, 0, NULL, 0), fmi3OK); /* nothing to set */
    }
    if (kind != CS_PLAIN) {
        const fmi3Float64 run_up = -2.0;
        EXPECT(fmi.setFloat64(c, &start_position, 1, &run_up, 1), fmi3OK);
    }
    {
        const fmi3String categories[] = {"logEvents", "logStatusError"};
        const fmi3String unknown_category[] = {"logNope"};
        EXPECT(fmi.setDebugLogging(c, true, 2, categories), fmi3OK);
        REFUSED(&env, fmi.setDebugLogging(c, true, 1, unknown_category));
        REFUSED(&env, fmi.setDebugLogging(c, true, 1, NULL));
    }
    fmi3FMUState early = NULL;
    EXPECT(fmi.getFMUState(c, &early), fmi3OK);
    REFUSED(&env, fmi.getFMUState(c, NULL));

    /* Initialization Mode */
    const double stop = 10.0;
    EXPECT(fmi.enterInitializationMode(c, true, 1e-8, 0.0, true, stop), fmi3OK);
    EXPECT(fmi.getFloat64(c, &out, 1, &value, 1), fmi3OK);
    REFUSED(&env, fmi.getFloat64(c, &out, 1, NULL, 1));
    REFUSED(&env, fmi.getFloat64(c, &unknown, 1, &value, 1));
    REFUSED(&env, fmi.getInt32(c, &mass, 1, &integer, 1));
    REFUSED(&env, fmi.getFloat32(c, &mass, 1, (fmi3Float32[1]){0}, 1));
    EXPECT(fmi.exitInitializationMode(c), fmi3OK);

    size_t nx = 0, nz = 0;
    double t = 0.0;
    const double h = kind == ME ? 1e-3 : kind == CS_EARLY_RETURN ? 0.1 : 0.01;
    int returns = 0, events = 0;
    switch (kind) {
    case CS_PLAIN:
        REFUSED(&env, fmi.enterEventMode(c)); /* instantiated without eventModeUsed */
        t = cs_steps(c, &env, kind, t, h, 40, NULL);
        break;
    case CS_EARLY_RETURN: {
        /* Event Mode after initialization (eventModeUsed) */
        fmi3Boolean event, terminate, early_return;
        fmi3Float64 last;
        REFUSED(&env, fmi.doStep(c, t, h, true, &event, &terminate, &early_return, &last));
        cs_event(c, &env, true);
        /* the run-up, the impact and the first stop: early returns at both */
        t = cs_steps(c, &env, kind, t, h, 30, &returns);
        early_returns_total += returns;
        CHECK(returns >= 2);
        break;
    }
    case ME:
        EXPECT(fmi.getNumberOfContinuousStates(c, &nx), fmi3OK);
        EXPECT(fmi.getNumberOfEventIndicators(c, &nz), fmi3OK);
        REFUSED(&env, fmi.getNumberOfContinuousStates(c, NULL));
        REFUSED(&env, fmi.getNumberOfEventIndicators(c, NULL));
        if (nx == 0 || nx > MAX_STATES || nz == 0 || nz > MAX_INDICATORS) {
            fprintf(stderr, "driver3: %zu states, %zu event indicators\n", nx, nz);
            failures++;
            nx = nz = 0;
        }
        {
            double z[MAX_INDICATORS], x[MAX_STATES], nominal[MAX_STATES];
            me_event(c, &env, true, nz, z); /* the initial event iteration */
            EXPECT(fmi.getNominalsOfContinuousStates(c, nominal, nx), fmi3OK);
            EXPECT(fmi.getContinuousStates(c, x, nx), fmi3OK);
            REFUSED(&env, fmi.getContinuousStates(c, x, nx + 1));
            REFUSED(&env, fmi.setContinuousStates(c, NULL, nx));
            REFUSED(&env, fmi.getEventIndicators(c, NULL, nz));
            REFUSED(&env, fmi.setInt32(c, &count, 1, &good_count, 1)); /* not in CT Mode */
        }
        t = me_steps(c, &env, t, h, 800, nx, nz, &events); /* past the impact */
        me_events_total += events;
        EXPECT(fmi.getFloat64(c, &time, 1, &value, 1), fmi3OK);
        CHECK(value == t);
        break;
    }

    /* values while running */
    const fmi3ValueReference reals[] = {VR_BRAKING_DISTANCE, VR_TRAMCAR_POSITION,
                                        VR_TRAMCAR_VELOCITY, VR_ROPE_PAYOUT, VR_PEAK_ROPE_FORCE,
                                        VR_ARREST_TIME};
    fmi3Float64 values[6];
    EXPECT(fmi.getFloat64(c, reals, 6, values, 6), fmi3OK);
    EXPECT(fmi.getInt32(c, &count, 1, &integer, 1), fmi3OK);
    CHECK(integer == good_count);
    fmi3ValueReference bvr[BOOLEANS];
    fmi3Boolean flags[BOOLEANS];
    for (int i = 0; i < BOOLEANS; i++) bvr[i] = VR_FIRST_BOOLEAN + i;
    EXPECT(fmi.getBoolean(c, bvr, BOOLEANS, flags, BOOLEANS), fmi3OK);
    EXPECT(fmi.getBoolean(c, &arrested, 1, &boolean, 1), fmi3OK);
    if (kind == CS_EARLY_RETURN) CHECK(values[5] > 0.0); /* stopped once (arrestTime) */
    REFUSED(&env, fmi.getBoolean(c, &mass, 1, &boolean, 1));
    REFUSED(&env, fmi.setFloat64(c, &mass, 1, &good_mass, 1)); /* fixed parameter */
    REFUSED(&env, fmi.setBoolean(c, &arrested, 1, &yes, 1));
    if (kind != ME) {
        const fmi3ValueReference dvr[] = {VR_TRAMCAR_POSITION, VR_TRAMCAR_POSITION,
                                          VR_ROPE_PAYOUT};
        const fmi3Int32 order[] = {1, 2, 1}, three = 3;
        fmi3Float64 d[3];
        EXPECT(fmi.getOutputDerivatives(c, dvr, 3, order, d, 3), fmi3OK);
        REFUSED(&env, fmi.getOutputDerivatives(c, dvr, 1, &three, d, 1));
        fmi3Boolean event, terminate, early_return;
        fmi3Float64 last;
        REFUSED(&env, fmi.doStep(c, t + 1.0, h, true, &event, &terminate, &early_return, &last));
        REFUSED(&env, fmi.doStep(c, t, -h, true, &event, &terminate, &early_return, &last));
        REFUSED(&env, fmi.doStep(c, t, h, true, &event, &terminate, &early_return, NULL));
    } else {
        fmi3Boolean event, terminate, early_return;
        fmi3Float64 last;
        REFUSED(&env, fmi.doStep(c, t, h, true, &event, &terminate, &early_return, &last));
        REFUSED(&env, fmi.enterStepMode(c));
    }

    /* FMU state: save, serialize, deserialize, step, restore, step again: the same result */
    fmi3FMUState saved = NULL, restored = NULL, left_to_free_instance = NULL;
    EXPECT(fmi.getFMUState(c, &saved), fmi3OK);
    size_t size = 0;
    EXPECT(fmi.serializedFMUStateSize(c, saved, &size), fmi3OK);
    REFUSED(&env, fmi.serializedFMUStateSize(c, saved, NULL));
    fmi3Byte *bytes = malloc(size);
    if (!bytes) exit(2);
    EXPECT(fmi.serializeFMUState(c, saved, bytes, size), fmi3OK);
    REFUSED(&env, fmi.serializeFMUState(c, saved, bytes, size - 1));
    REFUSED(&env, fmi.serializeFMUState(c, saved, NULL, size));
    EXPECT(fmi.deserializeFMUState(c, bytes, size, &restored), fmi3OK);
    REFUSED(&env, fmi.deserializeFMUState(c, bytes, size - 1, &left_to_free_instance));
    REFUSED(&env, fmi.deserializeFMUState(c, NULL, size, &left_to_free_instance));
    REFUSED(&env, fmi.deserializeFMUState(c, bytes, size, NULL));
    bytes[size / 2] ^= 0x10;
    REFUSED(&env, fmi.deserializeFMUState(c, bytes, size, &left_to_free_instance));
    free(bytes);
    CHECK(left_to_free_instance == NULL);
    const int n_more = kind == ME ? 200 : 20;
    advance(c, &env, kind, t, h, n_more, nx, nz);
    fmi3Float64 first[6], second[6];
    EXPECT(fmi.getFloat64(c, reals, 6, first, 6), fmi3OK);
    EXPECT(fmi.setFMUState(c, restored), fmi3OK);
    EXPECT(fmi.getFloat64(c, &time, 1, &value, 1), fmi3OK);
    CHECK(value == t);
    advance(c, &env, kind, t, h, n_more, nx, nz);
    EXPECT(fmi.getFloat64(c, reals, 6, second, 6), fmi3OK);
    if (memcmp(first, second, sizeof first) != 0) {
        fprintf(stderr, "driver3: %s: the restored state did not continue identically\n", name);
        failures++;
    }
    EXPECT(fmi.freeFMUState(c, &saved), fmi3OK);
    CHECK(saved == NULL);
    EXPECT(fmi.freeFMUState(c, &saved), fmi3OK); /* *FMUState == NULL: nothing to do */
    REFUSED(&env, fmi.freeFMUState(c, NULL));
    /* another state left to fmi3FreeInstance */
    EXPECT(fmi.getFMUState(c, &left_to_free_instance), fmi3OK);

    EXPECT(fmi.terminate(c), fmi3OK);
    EXPECT(fmi.getFloat64(c, &out, 1, &value, 1), fmi3OK);
    REFUSED(&env, fmi.terminate(c));
    REFUSED(&env, fmi.exitInitializationMode(c));

    /* back to the start: the early state (instantiated, with its parameters), a short run */
    EXPECT(fmi.reset(c), fmi3OK);
    REFUSED(&env, fmi.getFloat64(c, &out, 1, &value, 1)); /* Instantiated again */
    EXPECT(fmi.setFMUState(c, early), fmi3OK);
    EXPECT(fmi.freeFMUState(c, &early), fmi3OK);
    EXPECT(fmi.freeFMUState(c, &restored), fmi3OK);
    EXPECT(fmi.enterInitializationMode(c, false, 0.0, 0.0, false, 0.0), fmi3OK);
    fmi3Float64 again = 0.0;
    EXPECT(fmi.getFloat64(c, &mass, 1, &again, 1), fmi3OK);
    CHECK(again == good_mass);
    EXPECT(fmi.exitInitializationMode(c), fmi3OK);
    EXPECT(fmi.terminate(c), fmi3OK);
    fmi.freeInstance(c);
    CHECK(env.count > 0 && env.last != NULL);
    free(env.last);
    return value;
}

int main(int argc, char **argv) {
    if (argc != 3) {
        fprintf(stderr, "usage: %s path/to/TramcarBrake.so INSTANTIATION_TOKEN\n", argv[0]);
        return 2;
    }
    const char *token = argv[2];
    void *lib = dlopen(argv[1], RTLD_NOW | RTLD_LOCAL);
    if (!lib) {
        fprintf(stderr, "driver3: cannot load %s: %s\n", argv[1], dlerror());
        return 2;
    }
#define LOAD(field, name) *(void **)(&fmi.field) = symbol(lib, name)
    LOAD(getVersion, "fmi3GetVersion");
    LOAD(setDebugLogging, "fmi3SetDebugLogging");
    LOAD(instantiateModelExchange, "fmi3InstantiateModelExchange");
    LOAD(instantiateCoSimulation, "fmi3InstantiateCoSimulation");
    LOAD(instantiateScheduledExecution, "fmi3InstantiateScheduledExecution");
    LOAD(freeInstance, "fmi3FreeInstance");
    LOAD(enterInitializationMode, "fmi3EnterInitializationMode");
    LOAD(exitInitializationMode, "fmi3ExitInitializationMode");
    LOAD(enterEventMode, "fmi3EnterEventMode");
    LOAD(terminate, "fmi3Terminate");
    LOAD(reset, "fmi3Reset");
    LOAD(getFloat32, "fmi3GetFloat32");
    LOAD(getFloat64, "fmi3GetFloat64");
    LOAD(getInt32, "fmi3GetInt32");
    LOAD(getBoolean, "fmi3GetBoolean");
    LOAD(setFloat64, "fmi3SetFloat64");
    LOAD(setInt32, "fmi3SetInt32");
    LOAD(setBoolean, "fmi3SetBoolean");
    LOAD(getFMUState, "fmi3GetFMUState");
    LOAD(setFMUState, "fmi3SetFMUState");
    LOAD(freeFMUState, "fmi3FreeFMUState");
    LOAD(serializedFMUStateSize, "fmi3SerializedFMUStateSize");
    LOAD(serializeFMUState, "fmi3SerializeFMUState");
    LOAD(deserializeFMUState, "fmi3DeserializeFMUState");
    LOAD(enterConfigurationMode, "fmi3EnterConfigurationMode");
    LOAD(updateDiscreteStates, "fmi3UpdateDiscreteStates");
    LOAD(enterContinuousTimeMode, "fmi3EnterContinuousTimeMode");
    LOAD(completedIntegratorStep, "fmi3CompletedIntegratorStep");
    LOAD(setTime, "fmi3SetTime");
    LOAD(setContinuousStates, "fmi3SetContinuousStates");
    LOAD(getContinuousStateDerivatives, "fmi3GetContinuousStateDerivatives");
    LOAD(getEventIndicators, "fmi3GetEventIndicators");
    LOAD(getContinuousStates, "fmi3GetContinuousStates");
    LOAD(getNominalsOfContinuousStates, "fmi3GetNominalsOfContinuousStates");
    LOAD(getNumberOfEventIndicators, "fmi3GetNumberOfEventIndicators");
    LOAD(getNumberOfContinuousStates, "fmi3GetNumberOfContinuousStates");
    LOAD(enterStepMode, "fmi3EnterStepMode");
    LOAD(getOutputDerivatives, "fmi3GetOutputDerivatives");
    LOAD(doStep, "fmi3DoStep");

    if (strcmp(fmi.getVersion(), "3.0") != 0) {
        fprintf(stderr, "driver3: fmi3GetVersion returned \"%s\"\n", fmi.getVersion());
        failures++;
    }
    /* refused instantiations: NULL, with a message */
    {
        environment env = {0, 0, NULL};
        const fmi3ValueReference required = VR_BRAKING_DISTANCE;
        CHECK(fmi.instantiateCoSimulation("wrong", "{nope}", NULL, false, false, false, false,
                                          NULL, 0, &env, logger, NULL) == NULL);
        CHECK(env.errors == 1 && env.last && strstr(env.last, "does not match"));
        CHECK(fmi.instantiateModelExchange("wrong", NULL, NULL, false, false, &env,
                                           logger) == NULL);
        CHECK(fmi.instantiateCoSimulation(NULL, token, NULL, false, false, false, false, NULL,
                                          0, &env, logger, NULL) == NULL);
        CHECK(fmi.instantiateCoSimulation("intermediate", token, NULL, false, false, true, true,
                                          &required, 1, &env, logger, NULL) == NULL);
        CHECK(fmi.instantiateScheduledExecution("scheduled", token, NULL, false, false, &env,
                                                logger, NULL, NULL, NULL) == NULL);
        CHECK(env.errors == 5);
        free(env.last);
    }
    /* a NULL instance: fmi3Error (no logger to tell); fmi3FreeInstance(NULL) does nothing */
    EXPECT(fmi.terminate(NULL), fmi3Error);
    EXPECT(fmi.getFloat64(NULL, NULL, 0, NULL, 0), fmi3Error);
    fmi.freeInstance(NULL);

    double distance = 0.0;
    for (int k = 0; k < 100; k++) {
        const double d = one_instance(k, token);
        if (k == 99) distance = d;
    }
    /* without a logger: refusals still return fmi3Error */
    fmi3Instance quiet = fmi.instantiateCoSimulation("quiet", token, NULL, false, true, false,
                                                     false, NULL, 0, NULL, NULL, NULL);
    if (quiet) {
        const fmi3ValueReference mass = VR_TRAMCAR_MASS;
        const fmi3Float64 bad = -1.0;
        EXPECT(fmi.setFloat64(quiet, &mass, 1, &bad, 1), fmi3Error);
        fmi.freeInstance(quiet);
    } else {
        failures++;
    }
    dlclose(lib);
    printf("driver3: 100 instances (34 CS, 33 CS early return, 33 ME), %d early returns, %d ME "
           "events, %lu messages logged, last braking distance %.6f m (bits %016" PRIx64
           "), %d failures\n",
           early_returns_total, me_events_total, messages, distance, bits(distance), failures);
    return failures == 0 && messages > 0 && distance > 0.0 ? 0 : 1;
}
