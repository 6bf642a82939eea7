/*
 * fmi2_common.h -- the FMI 2.0 co-simulation API of the hand-written test FMUs, written once.
 *
 * A model <Name>.c defines what is its own, includes this header, then defines its hooks:
 *
 *   #include <stdint.h>
 *   #define FMU_NAME "FirstOrderLag"            model identifier (default instance name, messages)
 *   #define CAN_GET_AND_SET_FMU_STATE 1         as canGetAndSetFMUstate in modelDescription.xml; with 0
 *                                               the six FMU-state functions log and return fmi2Error
 *   #define STATE_MAGIC 0x464f4c32u             value of State.magic
 *   enum { LOG_EVENTS, LOG_ERROR, N_CATEGORIES };              log categories, in the order of
 *   static const char *const CATEGORY[N_CATEGORIES] = {...};   <LogCategories>
 *   enum { VR_U, VR_Y, ..., N_VARS };           Real value references = indices into State.v
 *   typedef struct { uint32_t magic; uint32_t phase; double time; double v[N_VARS]; ... } State;
 *   #include "fmi2_common.h"
 *
 * Hooks, besides those of fmu_common.h (modelDefaults, modelGetReal, modelCheckReal, modelStateValid):
 *   fmi2Status modelExitInitialization(Instance *c)   fmi2ExitInitializationMode: check the start
 *                                   values, compute the initial state, log; fmi2OK enters step mode
 *   fmi2Status modelDoStep(Instance *c, double t, double h)   one step from t (the checks of
 *                                   checkStep() passed); fmi2OK advances the FMU's time to t + h
 *
 * Optional, defined before the include:
 *   FMU_LOG_INSTANTIATED(c)   logs the instantiation (default: "instantiated")
 *   FMU_LOG_TERMINATED(c)     logs fmi2Terminate (default: "terminated at t=...")
 *   FMU_TERMINATED(s)         the fmi2Terminated status (default 0: never asks the master to stop)
 *   FMU_HAS_INTEGERS          the model defines fmi2GetInteger and fmi2SetInteger itself
 *                             (default: no Integer variables)
 *
 * Phases: INSTANTIATED -> (fmi2EnterInitializationMode) INIT_MODE -> (fmi2ExitInitializationMode)
 * STEP_MODE -> (fmi2Terminate) TERMINATED, back to INSTANTIATED by fmi2Reset.  A model's
 * fmi2DoStep may put the instance in ERROR_STATE (usable for getters, status, logging, reset and
 * free only) or FATAL_STATE (every call answers fmi2Fatal); only the Crasher does.
 *
 * Every fmi2 function of fmi2Functions.h is defined (fmpy binds them all at load time); those that
 * are not supported log and return fmi2Error.
 */
#ifndef FMI2_COMMON_H
#define FMI2_COMMON_H

#include "fmi2Functions.h"

typedef enum { INSTANTIATED, INIT_MODE, STEP_MODE, TERMINATED, ERROR_STATE, FATAL_STATE } Phase;

typedef struct {
    State s;
    char *name;
    fmi2CallbackFunctions cb;
    unsigned logMask; /* one bit per category; 0 = logging off */
} Instance;

typedef fmi2Status Status;
#define STATUS_OK fmi2OK
#define STATUS_ERROR fmi2Error
#define STATUS_FATAL fmi2Fatal

#define LIVE (BIT(INSTANTIATED) | BIT(INIT_MODE) | BIT(STEP_MODE) | BIT(TERMINATED))
#define ANY (LIVE | BIT(ERROR_STATE))
#define FATAL_PHASES BIT(FATAL_STATE)
#define SETTABLE (BIT(INSTANTIATED) | BIT(INIT_MODE) | BIT(STEP_MODE)) /* fmi2SetReal */

#include "fmu_common.h"

static fmi2Status modelExitInitialization(Instance *c);
static fmi2Status modelDoStep(Instance *c, double t, double h);

static void vlog(const Instance *c, fmi2Status status, int cat, const char *fmt, va_list ap) {
    char msg[512], esc[1024];
    size_t j = 0;
    if (!c || !c->cb.logger || !(c->logMask & (1u << cat))) return;
    vsnprintf(msg, sizeof msg, fmt, ap);
    /* the logger treats its message as a printf format: escape '%' */
    for (size_t i = 0; msg[i] && j + 2 < sizeof esc; i++) {
        if (msg[i] == '%') esc[j++] = '%';
        esc[j++] = msg[i];
    }
    esc[j] = '\0';
    c->cb.logger(c->cb.componentEnvironment, c->name ? c->name : FMU_NAME, status, CATEGORY[cat], esc);
}

/* ---- common functions --------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]) {
    return setDebugLogging(comp, loggingOn, nCategories, categories, "fmi2SetDebugLogging");
}

#ifndef FMU_LOG_INSTANTIATED
#define FMU_LOG_INSTANTIATED(c) logEvent((c), "instantiated")
#endif

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance proto = {.name = (char *)instanceName, .logMask = loggingOn ? ALL_CATEGORIES : 0u};
    Instance *c;
    (void)fmuResourceLocation; /* no resources */
    (void)visible;
    if (functions) proto.cb = *functions;
    if (fmuType != fmi2CoSimulation) {
        fail(&proto, "fmi2Instantiate: only co-simulation is supported");
        return NULL;
    }
    if (wrongToken(fmuGUID)) {
        fail(&proto, "fmi2Instantiate: GUID '%s' does not match '%s'", fmuGUID ? fmuGUID : "(null)", MODEL_GUID);
        return NULL;
    }
    c = newInstance(&proto, instanceName);
    if (c) FMU_LOG_INSTANTIATED(c);
    return c;
}

void fmi2FreeInstance(fmi2Component comp) { freeInstance(comp); }

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *c = comp;
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    REQUIRE(c, BIT(INSTANTIATED), "fmi2SetupExperiment");
    c->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    return enterPhase(comp, BIT(INSTANTIATED), INIT_MODE, "fmi2EnterInitializationMode");
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Instance *c = comp;
    fmi2Status status;
    REQUIRE(c, BIT(INIT_MODE), "fmi2ExitInitializationMode");
    status = modelExitInitialization(c);
    if (status == fmi2OK) c->s.phase = STEP_MODE;
    return status;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    return terminateInstance(comp, BIT(INIT_MODE) | BIT(STEP_MODE), "fmi2Terminate");
}

fmi2Status fmi2Reset(fmi2Component comp) { return resetInstance(comp, "fmi2Reset"); }

/* ---- variable access ---------------------------------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    return getReals(comp, vr, nvr, value, nvr, "fmi2GetReal");
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    return setReals(comp, SETTABLE, vr, nvr, value, nvr, "fmi2SetReal");
}

/* Types without variables: only empty requests are valid. */
#define NO_VARIABLES(FN, T)                                                                  \
    fmi2Status FN(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, T value[]) { \
        (void)value;                                                                         \
        return noVariables(comp, vr, nvr, #FN);                                              \
    }
#ifndef FMU_HAS_INTEGERS
NO_VARIABLES(fmi2GetInteger, fmi2Integer)
NO_VARIABLES(fmi2SetInteger, const fmi2Integer)
#endif
NO_VARIABLES(fmi2GetBoolean, fmi2Boolean)
NO_VARIABLES(fmi2GetString, fmi2String)
NO_VARIABLES(fmi2SetBoolean, const fmi2Boolean)
NO_VARIABLES(fmi2SetString, const fmi2String)

/* ---- FMU state ---------------------------------------------------------------------------- */

#if CAN_GET_AND_SET_FMU_STATE

FMU_STATE_FUNCTIONS(fmi2Byte, LIVE, fmi2GetFMUstate, fmi2SetFMUstate, fmi2FreeFMUstate, fmi2SerializedFMUstateSize,
                    fmi2SerializeFMUstate, fmi2DeSerializeFMUstate)

#else /* canGetAndSetFMUstate="false" */

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#define NO_FMU_STATE(FN, NOTE, ...) \
    fmi2Status FN(fmi2Component comp, __VA_ARGS__) { return comp ? fail(comp, #FN " is not supported" NOTE) : fmi2Error; }
NO_FMU_STATE(fmi2GetFMUstate, " (canGetAndSetFMUstate=\"false\")", fmi2FMUstate *FMUstate)
NO_FMU_STATE(fmi2SetFMUstate, " (canGetAndSetFMUstate=\"false\")", fmi2FMUstate FMUstate)
NO_FMU_STATE(fmi2FreeFMUstate, " (canGetAndSetFMUstate=\"false\")", fmi2FMUstate *FMUstate)
NO_FMU_STATE(fmi2SerializedFMUstateSize, "", fmi2FMUstate FMUstate, size_t *size)
NO_FMU_STATE(fmi2SerializeFMUstate, "", fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size)
NO_FMU_STATE(fmi2DeSerializeFMUstate, "", const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate)
#pragma GCC diagnostic pop

#endif

/* ---- co-simulation ------------------------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *c = comp;
    const double t = currentCommunicationPoint, h = communicationStepSize;
    fmi2Status status = checkStep(c, t, h, "fmi2DoStep");
    (void)noSetFMUStatePriorToCurrentPoint;
    if (status == fmi2OK) status = modelDoStep(c, t, h);
    if (status == fmi2OK) c->s.time = t + h;
    return status;
}

#ifndef FMU_TERMINATED
#define FMU_TERMINATED(s) 0
#endif

fmi2Status fmi2GetRealStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Real *value) {
    Instance *c = comp;
    REQUIRE(c, ANY, "fmi2GetRealStatus");
    if (s != fmi2LastSuccessfulTime) return fail(c, "fmi2GetRealStatus: unsupported status kind %d", (int)s);
    *value = c->s.time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component comp, const fmi2StatusKind s, fmi2Boolean *value) {
    Instance *c = comp;
    REQUIRE(c, ANY, "fmi2GetBooleanStatus");
    if (s != fmi2Terminated) return fail(c, "fmi2GetBooleanStatus: unsupported status kind %d", (int)s);
    *value = FMU_TERMINATED(&c->s) ? fmi2True : fmi2False;
    return fmi2OK;
}

/* ---- not supported: log and return fmi2Error ---------------------------------------------- */

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
UNSUPPORTED(fmi2GetDirectionalDerivative, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
            const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[])
/* co-simulation extras (canInterpolateInputs="false", maxOutputDerivativeOrder="0", synchronous doStep) */
UNSUPPORTED(fmi2SetRealInputDerivatives, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[], const fmi2Real value[])
UNSUPPORTED(fmi2GetRealOutputDerivatives, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[], fmi2Real value[])
UNSUPPORTED(fmi2GetStatus, const fmi2StatusKind s, fmi2Status *value)
UNSUPPORTED(fmi2GetIntegerStatus, const fmi2StatusKind s, fmi2Integer *value)
UNSUPPORTED(fmi2GetStringStatus, const fmi2StatusKind s, fmi2String *value)
UNSUPPORTED0(fmi2CancelStep)
/* model exchange: these FMUs are co-simulation only */
UNSUPPORTED(fmi2NewDiscreteStates, fmi2EventInfo *eventInfo)
UNSUPPORTED(fmi2CompletedIntegratorStep, fmi2Boolean noSetFMUStatePriorToCurrentPoint, fmi2Boolean *enterEventMode,
            fmi2Boolean *terminateSimulation)
UNSUPPORTED(fmi2SetTime, fmi2Real time)
UNSUPPORTED(fmi2SetContinuousStates, const fmi2Real x[], size_t nx)
UNSUPPORTED(fmi2GetDerivatives, fmi2Real derivatives[], size_t nx)
UNSUPPORTED(fmi2GetEventIndicators, fmi2Real eventIndicators[], size_t ni)
UNSUPPORTED(fmi2GetContinuousStates, fmi2Real x[], size_t nx)
UNSUPPORTED(fmi2GetNominalsOfContinuousStates, fmi2Real x_nominal[], size_t nx)
UNSUPPORTED0(fmi2EnterEventMode)
UNSUPPORTED0(fmi2EnterContinuousTimeMode)
#pragma GCC diagnostic pop

#endif /* FMI2_COMMON_H */
