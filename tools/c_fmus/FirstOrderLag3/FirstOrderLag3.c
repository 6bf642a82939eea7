/*
 * FirstOrderLag3 -- FMI 3.0 co-simulation FMU (hand-written C, test fixture).
 *
 * Same model as FirstOrderLag (FMI 2.0):  T * dy/dt = K * u - y,  y(t0) = y0,
 * solved exactly over each fmi3DoStep with u held:  y <- K u + (y - K u) * exp(-h / T).
 *
 * fmpy binds every fmi3 function (model exchange and scheduled execution included) for any
 * FMI 3 interface type, so all functions of fmi3Functions.h are defined; unsupported ones log
 * and return fmi3Error.  MODEL_GUID (the instantiationToken) is passed by tools/build_c_fmus.py.
 */
#define _POSIX_C_SOURCE 200809L /* strdup */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi3Functions.h"

#ifndef MODEL_GUID
#error "MODEL_GUID must be defined (tools/build_c_fmus.py passes the instantiationToken of modelDescription.xml)"
#endif

/* value references (= index into State.v; v[VR_TIME] is unused, time lives in State.time) */
enum { VR_TIME, VR_U, VR_Y, VR_T, VR_K, VR_Y0, N_VARS };

typedef enum { INSTANTIATED, INIT_MODE, EVENT_MODE, STEP_MODE, TERMINATED } Phase;

enum { LOG_EVENTS, LOG_ERROR, N_CATEGORIES };
static const char *const CATEGORY[N_CATEGORIES] = {"logEvents", "logStatusError"};
#define ALL_CATEGORIES ((1u << N_CATEGORIES) - 1u)

#define STATE_MAGIC 0x464f4c33u /* "FOL3" */

/* Everything an FMU state must capture; plain data, so it is serialized with memcpy. */
typedef struct {
    uint32_t magic;
    uint32_t phase;
    double time;
    double v[N_VARS];
} State;

typedef struct {
    State s;
    char *name;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logMessage;
    fmi3Boolean eventModeUsed;
    unsigned logMask; /* one bit per category; 0 = logging off */
} Instance;

/* ---- helpers ------------------------------------------------------------------------------ */

static void vlog(const Instance *c, fmi3Status status, int cat, const char *fmt, va_list ap) {
    char msg[512];
    if (!c || !c->logMessage || !(c->logMask & (1u << cat))) return;
    vsnprintf(msg, sizeof msg, fmt, ap);
    c->logMessage(c->env, status, CATEGORY[cat], msg); /* FMI 3: a plain message, not a format */
}

__attribute__((format(printf, 2, 3))) static void logEvent(const Instance *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, fmi3OK, LOG_EVENTS, fmt, ap);
    va_end(ap);
}

/* Log an error (category logStatusError) and return fmi3Error. */
__attribute__((format(printf, 2, 3))) static fmi3Status fail(const Instance *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, fmi3Error, LOG_ERROR, fmt, ap);
    va_end(ap);
    return fmi3Error;
}

#define BIT(p) (1u << (p))
#define ANY (BIT(INSTANTIATED) | BIT(INIT_MODE) | BIT(EVENT_MODE) | BIT(STEP_MODE) | BIT(TERMINATED))
/* fmi3Error unless the instance is in one of the phases of mask */
#define REQUIRE(c, mask, fn)                                                                                 \
    do {                                                                                                     \
        if (!(c)) return fmi3Error;                                                                          \
        if (!((mask) & BIT((c)->s.phase))) return fail((c), fn ": illegal call in phase %u", (c)->s.phase); \
    } while (0)

static void setDefaults(State *s) {
    memset(s, 0, sizeof *s);
    s->magic = STATE_MAGIC;
    s->phase = INSTANTIATED;
    s->v[VR_T] = 0.02;
    s->v[VR_K] = 1.0;
}

static int initialized(const State *s) { return s->phase >= EVENT_MODE; }

/* ---- common functions --------------------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance inst, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[]) {
    Instance *c = inst;
    REQUIRE(c, ANY, "fmi3SetDebugLogging");
    if (nCategories == 0) {
        c->logMask = loggingOn ? ALL_CATEGORIES : 0u;
        return fmi3OK;
    }
    for (size_t i = 0; i < nCategories; i++) {
        int k = 0;
        while (k < N_CATEGORIES && strcmp(categories[i], CATEGORY[k]) != 0) k++;
        if (k == N_CATEGORIES) return fail(c, "fmi3SetDebugLogging: unknown log category '%s'", categories[i]);
        c->logMask = loggingOn ? c->logMask | (1u << k) : c->logMask & ~(1u << k);
    }
    return fmi3OK;
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance tmp = {.env = instanceEnvironment, .logMessage = logMessage, .eventModeUsed = eventModeUsed,
                    .logMask = loggingOn ? ALL_CATEGORIES : 0u};
    Instance *c;
    (void)resourcePath; /* no resources */
    (void)visible;
    (void)earlyReturnAllowed; /* never returns early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    if (nRequiredIntermediateVariables > 0) {
        fail(&tmp, "fmi3InstantiateCoSimulation: intermediate variables are not supported");
        return NULL;
    }
    if (!instantiationToken || strcmp(instantiationToken, MODEL_GUID) != 0) {
        fail(&tmp, "fmi3InstantiateCoSimulation: instantiationToken '%s' does not match '%s'",
             instantiationToken ? instantiationToken : "(null)", MODEL_GUID);
        return NULL;
    }
    c = calloc(1, sizeof *c);
    if (!c) return NULL;
    *c = tmp;
    c->name = strdup(instanceName ? instanceName : "FirstOrderLag3");
    if (!c->name) {
        free(c);
        return NULL;
    }
    setDefaults(&c->s);
    logEvent(c, "%s instantiated (T=%g s, K=%g, y0=%g N)", c->name, c->s.v[VR_T], c->s.v[VR_K], c->s.v[VR_Y0]);
    return c;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    Instance tmp = {.env = instanceEnvironment, .logMessage = logMessage, .logMask = loggingOn ? ALL_CATEGORIES : 0u};
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible;
    fail(&tmp, "fmi3InstantiateModelExchange: only co-simulation is supported");
    return NULL;
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                               fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    Instance tmp = {.env = instanceEnvironment, .logMessage = logMessage, .logMask = loggingOn ? ALL_CATEGORIES : 0u};
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    fail(&tmp, "fmi3InstantiateScheduledExecution: only co-simulation is supported");
    return NULL;
}

void fmi3FreeInstance(fmi3Instance inst) {
    Instance *c = inst;
    if (!c) return;
    free(c->name);
    free(c);
}

fmi3Status fmi3EnterInitializationMode(fmi3Instance inst, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance *c = inst;
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime; /* exact solution */
    REQUIRE(c, BIT(INSTANTIATED), "fmi3EnterInitializationMode");
    c->s.time = startTime;
    c->s.phase = INIT_MODE;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance inst) {
    Instance *c = inst;
    REQUIRE(c, BIT(INIT_MODE), "fmi3ExitInitializationMode");
    c->s.v[VR_Y] = c->s.v[VR_Y0];
    c->s.phase = c->eventModeUsed ? EVENT_MODE : STEP_MODE;
    logEvent(c, "initialized at t=%g: y=%g N, T=%g s, K=%g", c->s.time, c->s.v[VR_Y], c->s.v[VR_T], c->s.v[VR_K]);
    return fmi3OK;
}

/* Event mode exists only when the importer asks for it (eventModeUsed); this model has no events. */
fmi3Status fmi3EnterEventMode(fmi3Instance inst) {
    Instance *c = inst;
    REQUIRE(c, BIT(STEP_MODE), "fmi3EnterEventMode");
    if (!c->eventModeUsed) return fail(c, "fmi3EnterEventMode: instantiated with eventModeUsed = false");
    c->s.phase = EVENT_MODE;
    return fmi3OK;
}

fmi3Status fmi3UpdateDiscreteStates(fmi3Instance inst, fmi3Boolean *discreteStatesNeedUpdate, fmi3Boolean *terminateSimulation,
                                    fmi3Boolean *nominalsOfContinuousStatesChanged, fmi3Boolean *valuesOfContinuousStatesChanged,
                                    fmi3Boolean *nextEventTimeDefined, fmi3Float64 *nextEventTime) {
    Instance *c = inst;
    REQUIRE(c, BIT(EVENT_MODE), "fmi3UpdateDiscreteStates");
    *discreteStatesNeedUpdate = *terminateSimulation = *nominalsOfContinuousStatesChanged = fmi3False;
    *valuesOfContinuousStatesChanged = *nextEventTimeDefined = fmi3False;
    *nextEventTime = 0.0;
    return fmi3OK;
}

fmi3Status fmi3EnterStepMode(fmi3Instance inst) {
    Instance *c = inst;
    REQUIRE(c, BIT(EVENT_MODE), "fmi3EnterStepMode");
    c->s.phase = STEP_MODE;
    return fmi3OK;
}

fmi3Status fmi3Terminate(fmi3Instance inst) {
    Instance *c = inst;
    REQUIRE(c, BIT(INIT_MODE) | BIT(EVENT_MODE) | BIT(STEP_MODE), "fmi3Terminate");
    c->s.phase = TERMINATED;
    logEvent(c, "terminated at t=%g", c->s.time);
    return fmi3OK;
}

fmi3Status fmi3Reset(fmi3Instance inst) {
    Instance *c = inst;
    REQUIRE(c, ANY, "fmi3Reset");
    setDefaults(&c->s);
    logEvent(c, "reset");
    return fmi3OK;
}

/* ---- variable access ---------------------------------------------------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t nValues) {
    Instance *c = inst;
    REQUIRE(c, ANY, "fmi3GetFloat64");
    if (nValues != nvr) return fail(c, "fmi3GetFloat64: nValues (%zu) != nValueReferences (%zu)", nValues, nvr);
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= N_VARS) return fail(c, "fmi3GetFloat64: unknown value reference %u", vr[i]);
        if (vr[i] == VR_TIME) values[i] = c->s.time;
        else if (vr[i] == VR_Y) values[i] = initialized(&c->s) ? c->s.v[VR_Y] : c->s.v[VR_Y0]; /* y(start) = y0 */
        else values[i] = c->s.v[vr[i]];
    }
    return fmi3OK;
}

fmi3Status fmi3SetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[], size_t nValues) {
    Instance *c = inst;
    REQUIRE(c, BIT(INSTANTIATED) | BIT(INIT_MODE) | BIT(EVENT_MODE) | BIT(STEP_MODE), "fmi3SetFloat64");
    if (nValues != nvr) return fail(c, "fmi3SetFloat64: nValues (%zu) != nValueReferences (%zu)", nValues, nvr);
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
        case VR_TIME: return fail(c, "fmi3SetFloat64: time cannot be set");
        case VR_Y: return fail(c, "fmi3SetFloat64: y is an output and cannot be set");
        case VR_T:
            if (!(values[i] > 0.0) || !isfinite(values[i])) return fail(c, "fmi3SetFloat64: T must be finite and > 0 (got %g)", values[i]);
            break;
        case VR_Y0:
            if (initialized(&c->s)) return fail(c, "fmi3SetFloat64: y0 is fixed after initialization");
            break;
        case VR_U:
        case VR_K: break;
        default: return fail(c, "fmi3SetFloat64: unknown value reference %u", vr[i]);
        }
        c->s.v[vr[i]] = values[i];
    }
    return fmi3OK;
}

/* Types this model has no variables of: only empty requests are valid. */
#define NO_VARIABLES(FN, T)                                                                                       \
    fmi3Status FN(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, T values[], size_t nValues) {     \
        (void)values, (void)nValues;                                                                              \
        if (!inst) return fmi3Error;                                                                              \
        return nvr == 0 ? fmi3OK : fail(inst, #FN ": unknown value reference %u", vr[0]);                         \
    }
NO_VARIABLES(fmi3GetFloat32, fmi3Float32)
NO_VARIABLES(fmi3GetInt8, fmi3Int8)
NO_VARIABLES(fmi3GetUInt8, fmi3UInt8)
NO_VARIABLES(fmi3GetInt16, fmi3Int16)
NO_VARIABLES(fmi3GetUInt16, fmi3UInt16)
NO_VARIABLES(fmi3GetInt32, fmi3Int32)
NO_VARIABLES(fmi3GetUInt32, fmi3UInt32)
NO_VARIABLES(fmi3GetInt64, fmi3Int64)
NO_VARIABLES(fmi3GetUInt64, fmi3UInt64)
NO_VARIABLES(fmi3GetBoolean, fmi3Boolean)
NO_VARIABLES(fmi3GetString, fmi3String)
NO_VARIABLES(fmi3SetFloat32, const fmi3Float32)
NO_VARIABLES(fmi3SetInt8, const fmi3Int8)
NO_VARIABLES(fmi3SetUInt8, const fmi3UInt8)
NO_VARIABLES(fmi3SetInt16, const fmi3Int16)
NO_VARIABLES(fmi3SetUInt16, const fmi3UInt16)
NO_VARIABLES(fmi3SetInt32, const fmi3Int32)
NO_VARIABLES(fmi3SetUInt32, const fmi3UInt32)
NO_VARIABLES(fmi3SetInt64, const fmi3Int64)
NO_VARIABLES(fmi3SetUInt64, const fmi3UInt64)
NO_VARIABLES(fmi3SetBoolean, const fmi3Boolean)
NO_VARIABLES(fmi3SetString, const fmi3String)

fmi3Status fmi3GetBinary(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, size_t valueSizes[],
                         fmi3Binary values[], size_t nValues) {
    (void)valueSizes, (void)values, (void)nValues;
    if (!inst) return fmi3Error;
    return nvr == 0 ? fmi3OK : fail(inst, "fmi3GetBinary: unknown value reference %u", vr[0]);
}

fmi3Status fmi3SetBinary(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueSizes, (void)values, (void)nValues;
    if (!inst) return fmi3Error;
    return nvr == 0 ? fmi3OK : fail(inst, "fmi3SetBinary: unknown value reference %u", vr[0]);
}

fmi3Status fmi3GetClock(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)values;
    if (!inst) return fmi3Error;
    return nvr == 0 ? fmi3OK : fail(inst, "fmi3GetClock: unknown value reference %u", vr[0]);
}

fmi3Status fmi3SetClock(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)values;
    if (!inst) return fmi3Error;
    return nvr == 0 ? fmi3OK : fail(inst, "fmi3SetClock: unknown value reference %u", vr[0]);
}

/* ---- FMU state ---------------------------------------------------------------------------- */

fmi3Status fmi3GetFMUState(fmi3Instance inst, fmi3FMUState *FMUState) {
    Instance *c = inst;
    REQUIRE(c, ANY, "fmi3GetFMUState");
    if (!*FMUState && !(*FMUState = malloc(sizeof(State)))) return fail(c, "fmi3GetFMUState: out of memory");
    memcpy(*FMUState, &c->s, sizeof(State));
    return fmi3OK;
}

fmi3Status fmi3SetFMUState(fmi3Instance inst, fmi3FMUState FMUState) {
    Instance *c = inst;
    REQUIRE(c, ANY, "fmi3SetFMUState");
    if (!FMUState || ((State *)FMUState)->magic != STATE_MAGIC) return fail(c, "fmi3SetFMUState: invalid FMU state");
    memcpy(&c->s, FMUState, sizeof(State));
    return fmi3OK;
}

fmi3Status fmi3FreeFMUState(fmi3Instance inst, fmi3FMUState *FMUState) {
    if (!inst) return fmi3Error;
    if (FMUState) {
        free(*FMUState);
        *FMUState = NULL;
    }
    return fmi3OK;
}

fmi3Status fmi3SerializedFMUStateSize(fmi3Instance inst, fmi3FMUState FMUState, size_t *size) {
    (void)FMUState;
    if (!inst) return fmi3Error;
    *size = sizeof(State);
    return fmi3OK;
}

fmi3Status fmi3SerializeFMUState(fmi3Instance inst, fmi3FMUState FMUState, fmi3Byte serializedState[], size_t size) {
    Instance *c = inst;
    REQUIRE(c, ANY, "fmi3SerializeFMUState");
    if (!FMUState || size < sizeof(State)) return fail(c, "fmi3SerializeFMUState: invalid state or buffer too small");
    memcpy(serializedState, FMUState, sizeof(State));
    return fmi3OK;
}

fmi3Status fmi3DeserializeFMUState(fmi3Instance inst, const fmi3Byte serializedState[], size_t size, fmi3FMUState *FMUState) {
    Instance *c = inst;
    State s;
    REQUIRE(c, ANY, "fmi3DeserializeFMUState");
    if (size != sizeof(State)) return fail(c, "fmi3DeserializeFMUState: expected %zu bytes, got %zu", sizeof(State), size);
    memcpy(&s, serializedState, sizeof s);
    if (s.magic != STATE_MAGIC || s.phase > TERMINATED) return fail(c, "fmi3DeserializeFMUState: not a FirstOrderLag3 state");
    if (!*FMUState && !(*FMUState = malloc(sizeof(State)))) return fail(c, "fmi3DeserializeFMUState: out of memory");
    memcpy(*FMUState, &s, sizeof s);
    return fmi3OK;
}

/* ---- co-simulation ------------------------------------------------------------------------ */

fmi3Status fmi3DoStep(fmi3Instance inst, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *c = inst;
    const double t = currentCommunicationPoint, h = communicationStepSize;
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE(c, BIT(STEP_MODE), "fmi3DoStep");
    if (!(h > 0.0)) return fail(c, "fmi3DoStep: step size must be > 0 (got %g)", h);
    if (fabs(t - c->s.time) > 1e-9 * fmax(1.0, fabs(t)))
        return fail(c, "fmi3DoStep: communication point %.17g does not match the FMU time %.17g", t, c->s.time);
    {
        const double target = c->s.v[VR_K] * c->s.v[VR_U];
        c->s.v[VR_Y] = target + (c->s.v[VR_Y] - target) * exp(-h / c->s.v[VR_T]);
    }
    c->s.time = t + h;
    *eventHandlingNeeded = *terminateSimulation = *earlyReturn = fmi3False;
    *lastSuccessfulTime = c->s.time;
    return fmi3OK;
}

/* ---- not supported: log and return fmi3Error ---------------------------------------------- */

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#define UNSUPPORTED(FN, ...) \
    fmi3Status FN(fmi3Instance inst, __VA_ARGS__) { return inst ? fail(inst, #FN " is not supported") : fmi3Error; }
#define UNSUPPORTED0(FN) \
    fmi3Status FN(fmi3Instance inst) { return inst ? fail(inst, #FN " is not supported") : fmi3Error; }

UNSUPPORTED(fmi3GetNumberOfVariableDependencies, fmi3ValueReference valueReference, size_t *nDependencies)
UNSUPPORTED(fmi3GetVariableDependencies, fmi3ValueReference dependent, size_t elementIndicesOfDependent[],
            fmi3ValueReference independents[], size_t elementIndicesOfIndependents[], fmi3DependencyKind dependencyKinds[],
            size_t nDependencies)
UNSUPPORTED(fmi3GetDirectionalDerivative, const fmi3ValueReference unknowns[], size_t nUnknowns, const fmi3ValueReference knowns[],
            size_t nKnowns, const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
UNSUPPORTED(fmi3GetAdjointDerivative, const fmi3ValueReference unknowns[], size_t nUnknowns, const fmi3ValueReference knowns[],
            size_t nKnowns, const fmi3Float64 seed[], size_t nSeed, fmi3Float64 sensitivity[], size_t nSensitivity)
UNSUPPORTED(fmi3GetOutputDerivatives, const fmi3ValueReference vr[], size_t nvr, const fmi3Int32 orders[], fmi3Float64 values[],
            size_t nValues)
/* configuration mode (no structural parameters) */
UNSUPPORTED0(fmi3EnterConfigurationMode)
UNSUPPORTED0(fmi3ExitConfigurationMode)
/* clocks (none) */
UNSUPPORTED(fmi3GetIntervalDecimal, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 intervals[],
            fmi3IntervalQualifier qualifiers[])
UNSUPPORTED(fmi3GetIntervalFraction, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[],
            fmi3IntervalQualifier qualifiers[])
UNSUPPORTED(fmi3GetShiftDecimal, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 shifts[])
UNSUPPORTED(fmi3GetShiftFraction, const fmi3ValueReference vr[], size_t nvr, fmi3UInt64 counters[], fmi3UInt64 resolutions[])
UNSUPPORTED(fmi3SetIntervalDecimal, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 intervals[])
UNSUPPORTED(fmi3SetIntervalFraction, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 counters[],
            const fmi3UInt64 resolutions[])
UNSUPPORTED(fmi3SetShiftDecimal, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 shifts[])
UNSUPPORTED(fmi3SetShiftFraction, const fmi3ValueReference vr[], size_t nvr, const fmi3UInt64 counters[],
            const fmi3UInt64 resolutions[])
UNSUPPORTED0(fmi3EvaluateDiscreteStates)
/* model exchange */
UNSUPPORTED0(fmi3EnterContinuousTimeMode)
UNSUPPORTED(fmi3CompletedIntegratorStep, fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *enterEventMode,
            fmi3Boolean *terminateSimulation)
UNSUPPORTED(fmi3SetTime, fmi3Float64 time)
UNSUPPORTED(fmi3SetContinuousStates, const fmi3Float64 continuousStates[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetContinuousStateDerivatives, fmi3Float64 derivatives[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetEventIndicators, fmi3Float64 eventIndicators[], size_t nEventIndicators)
UNSUPPORTED(fmi3GetContinuousStates, fmi3Float64 continuousStates[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetNominalsOfContinuousStates, fmi3Float64 nominals[], size_t nContinuousStates)
UNSUPPORTED(fmi3GetNumberOfEventIndicators, size_t *nEventIndicators)
UNSUPPORTED(fmi3GetNumberOfContinuousStates, size_t *nContinuousStates)
/* scheduled execution */
UNSUPPORTED(fmi3ActivateModelPartition, fmi3ValueReference clockReference, fmi3Float64 activationTime)
#pragma GCC diagnostic pop
