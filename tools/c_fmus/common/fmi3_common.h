/*
 * fmi3_common.h -- the FMI 3.0 co-simulation API of the hand-written test FMUs, written once.
 *
 * A model <Name>.c defines what is its own, includes this header, then defines its hooks:
 *
 *   #include <stdint.h>
 *   #include "fmi3Functions.h"
 *   #define FMU_NAME "FirstOrderLag3"           model identifier (default instance name, messages)
 *   #define CAN_GET_AND_SET_FMU_STATE 1         as canGetAndSetFMUState in modelDescription.xml
 *   #define STATE_MAGIC 0x464f4c33u             value of State.magic
 *   enum { LOG_EVENTS, LOG_ERROR, N_CATEGORIES };              log categories, in the order of
 *   static const char *const CATEGORY[N_CATEGORIES] = {...};   <LogCategories>
 *   enum { VR_TIME, VR_U, ..., N_VARS };        Float64 value references = indices into State.v
 *   typedef struct { uint32_t magic; uint32_t phase; double time; double v[N_VARS]; } State;
 *   #include "fmi3_common.h"
 *
 * Hooks, besides those of fmu_common.h (modelDefaults, modelGetReal, modelCheckReal, modelStateValid):
 *   void modelExitInitialization(Instance *c)   fmi3ExitInitializationMode: the initial state (the
 *                                   instance is then in Event Mode with eventModeUsed, else Step Mode)
 *   void modelEnterStepMode(Instance *c)        fmi3EnterStepMode, after Event Mode
 *   void modelDoStep(Instance *c, double t, double h)   one step from t (checkStep() passed); the
 *                                   FMU's time then advances to t + h
 *
 * Optional, defined before the include: FMU_LOG_INSTANTIATED(c) logs the instantiation (default:
 * "<name> instantiated").
 *
 * Phases: INSTANTIATED -> INIT_MODE -> EVENT_MODE (eventModeUsed) or STEP_MODE; EVENT_MODE <-> STEP_MODE
 * (fmi3EnterEventMode / fmi3EnterStepMode, only with eventModeUsed); TERMINATED, back to INSTANTIATED by
 * fmi3Reset. fmpy binds every fmi3 function (model exchange and scheduled execution included) for any
 * FMI 3 interface type, so all functions of fmi3Functions.h are defined; unsupported ones log and return
 * fmi3Error.
 */
#ifndef FMI3_COMMON_H
#define FMI3_COMMON_H

typedef enum { INSTANTIATED, INIT_MODE, EVENT_MODE, STEP_MODE, TERMINATED } Phase;

typedef struct {
    State s;
    char *name;
    fmi3InstanceEnvironment env;
    fmi3LogMessageCallback logMessage;
    fmi3Boolean eventModeUsed;
    unsigned logMask; /* one bit per category; 0 = logging off */
} Instance;

typedef fmi3Status Status;
#define STATUS_OK fmi3OK
#define STATUS_ERROR fmi3Error
#define STATUS_FATAL fmi3Fatal
#define ANY (BIT(INSTANTIATED) | BIT(INIT_MODE) | BIT(EVENT_MODE) | BIT(STEP_MODE) | BIT(TERMINATED))
#define FATAL_PHASES 0u

#include "fmu_common.h"

static void vlog(const Instance *c, fmi3Status status, int cat, const char *fmt, va_list ap) {
    char msg[512];
    if (!c || !c->logMessage || !(c->logMask & (1u << cat))) return;
    vsnprintf(msg, sizeof msg, fmt, ap);
    c->logMessage(c->env, status, CATEGORY[cat], msg); /* FMI 3: a plain message, not a format */
}

/* Hooks of the model (see above). */
static void modelExitInitialization(Instance *c);
static void modelEnterStepMode(Instance *c);
static void modelDoStep(Instance *c, double t, double h);

#ifndef FMU_LOG_INSTANTIATED
#define FMU_LOG_INSTANTIATED(c) logEvent((c), "%s instantiated", (c)->name)
#endif

/* ---- common functions --------------------------------------------------------------------- */

const char *fmi3GetVersion(void) { return fmi3Version; }

fmi3Status fmi3SetDebugLogging(fmi3Instance inst, fmi3Boolean loggingOn, size_t nCategories, const fmi3String categories[]) {
    return setDebugLogging(inst, loggingOn, nCategories, categories, "fmi3SetDebugLogging");
}

fmi3Instance fmi3InstantiateCoSimulation(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                         fmi3Boolean visible, fmi3Boolean loggingOn, fmi3Boolean eventModeUsed,
                                         fmi3Boolean earlyReturnAllowed, const fmi3ValueReference requiredIntermediateVariables[],
                                         size_t nRequiredIntermediateVariables, fmi3InstanceEnvironment instanceEnvironment,
                                         fmi3LogMessageCallback logMessage, fmi3IntermediateUpdateCallback intermediateUpdate) {
    Instance proto = {.env = instanceEnvironment, .logMessage = logMessage, .eventModeUsed = eventModeUsed,
                      .logMask = loggingOn ? ALL_CATEGORIES : 0u};
    Instance *c;
    (void)resourcePath; /* no resources */
    (void)visible;
    (void)earlyReturnAllowed; /* never returns early */
    (void)requiredIntermediateVariables;
    (void)intermediateUpdate;
    if (nRequiredIntermediateVariables > 0) {
        fail(&proto, "fmi3InstantiateCoSimulation: intermediate variables are not supported");
        return NULL;
    }
    if (wrongToken(instantiationToken)) {
        fail(&proto, "fmi3InstantiateCoSimulation: instantiationToken '%s' does not match '%s'",
             instantiationToken ? instantiationToken : "(null)", MODEL_GUID);
        return NULL;
    }
    c = newInstance(&proto, instanceName);
    if (c) FMU_LOG_INSTANTIATED(c);
    return c;
}

/* Only co-simulation: the other interface types log through the callback and return NULL. */
static fmi3Instance notCoSimulation(fmi3InstanceEnvironment env, fmi3LogMessageCallback logMessage, fmi3Boolean loggingOn,
                                    const char *fn) {
    const Instance proto = {.env = env, .logMessage = logMessage, .logMask = loggingOn ? ALL_CATEGORIES : 0u};
    fail(&proto, "%s: only co-simulation is supported", fn);
    return NULL;
}

fmi3Instance fmi3InstantiateModelExchange(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                          fmi3Boolean visible, fmi3Boolean loggingOn, fmi3InstanceEnvironment instanceEnvironment,
                                          fmi3LogMessageCallback logMessage) {
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible;
    return notCoSimulation(instanceEnvironment, logMessage, loggingOn, "fmi3InstantiateModelExchange");
}

fmi3Instance fmi3InstantiateScheduledExecution(fmi3String instanceName, fmi3String instantiationToken, fmi3String resourcePath,
                                               fmi3Boolean visible, fmi3Boolean loggingOn,
                                               fmi3InstanceEnvironment instanceEnvironment, fmi3LogMessageCallback logMessage,
                                               fmi3ClockUpdateCallback clockUpdate, fmi3LockPreemptionCallback lockPreemption,
                                               fmi3UnlockPreemptionCallback unlockPreemption) {
    (void)instanceName, (void)instantiationToken, (void)resourcePath, (void)visible;
    (void)clockUpdate, (void)lockPreemption, (void)unlockPreemption;
    return notCoSimulation(instanceEnvironment, logMessage, loggingOn, "fmi3InstantiateScheduledExecution");
}

void fmi3FreeInstance(fmi3Instance inst) { freeInstance(inst); }

fmi3Status fmi3EnterInitializationMode(fmi3Instance inst, fmi3Boolean toleranceDefined, fmi3Float64 tolerance,
                                       fmi3Float64 startTime, fmi3Boolean stopTimeDefined, fmi3Float64 stopTime) {
    Instance *c = inst;
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime; /* fixed-step models */
    REQUIRE(c, BIT(INSTANTIATED), "fmi3EnterInitializationMode");
    c->s.time = startTime;
    c->s.phase = INIT_MODE;
    return fmi3OK;
}

fmi3Status fmi3ExitInitializationMode(fmi3Instance inst) {
    Instance *c = inst;
    REQUIRE(c, BIT(INIT_MODE), "fmi3ExitInitializationMode");
    c->s.phase = c->eventModeUsed ? EVENT_MODE : STEP_MODE;
    modelExitInitialization(c);
    return fmi3OK;
}

/* Event Mode exists only when the importer asks for it (eventModeUsed); the models have no events of their own. */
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
    const fmi3Status status = enterPhase(c, BIT(EVENT_MODE), STEP_MODE, "fmi3EnterStepMode");
    if (status == fmi3OK) modelEnterStepMode(c);
    return status;
}

fmi3Status fmi3Terminate(fmi3Instance inst) {
    return terminateInstance(inst, BIT(INIT_MODE) | BIT(EVENT_MODE) | BIT(STEP_MODE), "fmi3Terminate");
}

fmi3Status fmi3Reset(fmi3Instance inst) { return resetInstance(inst, "fmi3Reset"); }

/* ---- variable access ---------------------------------------------------------------------- */

fmi3Status fmi3GetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3Float64 values[], size_t nValues) {
    return getReals(inst, vr, nvr, values, nValues, "fmi3GetFloat64");
}

fmi3Status fmi3SetFloat64(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const fmi3Float64 values[], size_t nValues) {
    const unsigned phases = BIT(INSTANTIATED) | BIT(INIT_MODE) | BIT(EVENT_MODE) | BIT(STEP_MODE);
    return setReals(inst, phases, vr, nvr, values, nValues, "fmi3SetFloat64");
}

/* Types this model has no variables of: only empty requests are valid. */
#define NO_VARIABLES(FN, T)                                                                                   \
    fmi3Status FN(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, T values[], size_t nValues) { \
        (void)values, (void)nValues;                                                                          \
        return noVariables(inst, vr, nvr, #FN);                                                               \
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
    return noVariables(inst, vr, nvr, "fmi3GetBinary");
}

fmi3Status fmi3SetBinary(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const size_t valueSizes[],
                         const fmi3Binary values[], size_t nValues) {
    (void)valueSizes, (void)values, (void)nValues;
    return noVariables(inst, vr, nvr, "fmi3SetBinary");
}

fmi3Status fmi3GetClock(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, fmi3Clock values[]) {
    (void)values;
    return noVariables(inst, vr, nvr, "fmi3GetClock");
}

fmi3Status fmi3SetClock(fmi3Instance inst, const fmi3ValueReference vr[], size_t nvr, const fmi3Clock values[]) {
    (void)values;
    return noVariables(inst, vr, nvr, "fmi3SetClock");
}

/* ---- FMU state ---------------------------------------------------------------------------- */

FMU_STATE_FUNCTIONS(fmi3Byte, ANY, fmi3GetFMUState, fmi3SetFMUState, fmi3FreeFMUState, fmi3SerializedFMUStateSize,
                    fmi3SerializeFMUState, fmi3DeserializeFMUState)

/* ---- co-simulation ------------------------------------------------------------------------ */

fmi3Status fmi3DoStep(fmi3Instance inst, fmi3Float64 currentCommunicationPoint, fmi3Float64 communicationStepSize,
                      fmi3Boolean noSetFMUStatePriorToCurrentPoint, fmi3Boolean *eventHandlingNeeded,
                      fmi3Boolean *terminateSimulation, fmi3Boolean *earlyReturn, fmi3Float64 *lastSuccessfulTime) {
    Instance *c = inst;
    const double t = currentCommunicationPoint, h = communicationStepSize;
    const fmi3Status status = checkStep(c, t, h, "fmi3DoStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (status != fmi3OK) return status;
    modelDoStep(c, t, h);
    c->s.time = t + h;
    *eventHandlingNeeded = *terminateSimulation = *earlyReturn = fmi3False;
    *lastSuccessfulTime = c->s.time;
    return fmi3OK;
}

/* ---- not supported: log and return fmi3Error ---------------------------------------------- */

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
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

#endif /* FMI3_COMMON_H */
