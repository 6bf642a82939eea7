/*
 * Crasher -- FMI 2.0 co-simulation failure-injection FMU (hand-written C, test fixture).
 *
 * Normally a first-order lag  T * dy/dt = u - y  (exact step with u held, y(t0) = 0).
 * The first fmi2DoStep whose end time t + h exceeds crash_time fails according to `mode`:
 *   0  segfault: write through a NULL pointer (the host process dies with SIGSEGV)
 *   1  hang: sleep forever inside fmi2DoStep (never returns)
 *   2  return fmi2Discard: the step is not taken, fmi2LastSuccessfulTime = t and
 *      fmi2Terminated = true; a retry with a step that ends by crash_time succeeds
 *   3  return fmi2Error: the instance is dead until fmi2Reset (other calls return fmi2Error)
 *   4  return fmi2Fatal: every later call of this instance returns fmi2Fatal (free it)
 *   5  NaN: the step "succeeds" (fmi2OK) but y is NaN from then on
 * Before failing it logs "Crasher: failing at t=..." through the logger callback if logging is on.
 * "Exceeds" allows for round-off: t + h > crash_time + 1e-9 * max(1, |crash_time|).
 * MODEL_GUID is passed by tools/build_c_fmus.py from modelDescription.xml.
 */
#define _POSIX_C_SOURCE 200809L /* strdup, nanosleep */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

#include "fmi2Functions.h"

#ifndef MODEL_GUID
#error "MODEL_GUID must be defined (tools/build_c_fmus.py passes the guid of modelDescription.xml)"
#endif

/* Real value references (= index into State.v); the Integer `mode` has value reference 4 */
enum { VR_U, VR_Y, VR_T, VR_CRASH_TIME, N_REALS };
enum { VR_MODE = 4 };
enum { MODE_SEGFAULT, MODE_HANG, MODE_DISCARD, MODE_ERROR, MODE_FATAL, MODE_NAN, N_MODES };
static const char *const MODE_NAME[N_MODES] = {"segfault", "hang", "fmi2Discard", "fmi2Error", "fmi2Fatal", "NaN output"};

typedef enum { INSTANTIATED, INIT_MODE, STEP_MODE, TERMINATED, ERROR_STATE, FATAL_STATE } Phase;

enum { LOG_EVENTS, LOG_WARNING, LOG_DISCARD, LOG_ERROR, LOG_FATAL, N_CATEGORIES };
static const char *const CATEGORY[N_CATEGORIES] = {"logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                                   "logStatusFatal"};
#define ALL_CATEGORIES ((1u << N_CATEGORIES) - 1u)

#define STATE_MAGIC 0x43525348u /* "CRSH" */

/* Everything an FMU state must capture; plain data, so it is serialized with memcpy. */
typedef struct {
    uint32_t magic;
    uint32_t phase;
    int32_t mode;
    int32_t terminated; /* fmi2Terminated status after a discard */
    double time;
    double v[N_REALS];
} State;

typedef struct {
    State s;
    char *name;
    fmi2CallbackFunctions cb;
    unsigned logMask; /* one bit per category; 0 = logging off */
} Instance;

/* ---- helpers ------------------------------------------------------------------------------ */

static void vlog(const Instance *c, fmi2Status status, int cat, const char *fmt, va_list ap) {
    char msg[512], esc[1024];
    size_t j = 0;
    if (!c || !c->cb.logger || !(c->logMask & (1u << cat))) return;
    vsnprintf(msg, sizeof msg, fmt, ap);
    for (size_t i = 0; msg[i] && j + 2 < sizeof esc; i++) { /* the message is a printf format: escape '%' */
        if (msg[i] == '%') esc[j++] = '%';
        esc[j++] = msg[i];
    }
    esc[j] = '\0';
    c->cb.logger(c->cb.componentEnvironment, c->name ? c->name : "Crasher", status, CATEGORY[cat], esc);
}

__attribute__((format(printf, 4, 5))) static void logMsg(const Instance *c, fmi2Status status, int cat, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, status, cat, fmt, ap);
    va_end(ap);
}

/* Log an error (category logStatusError) and return fmi2Error. */
__attribute__((format(printf, 2, 3))) static fmi2Status fail(const Instance *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, fmi2Error, LOG_ERROR, fmt, ap);
    va_end(ap);
    return fmi2Error;
}

#define BIT(p) (1u << (p))
#define LIVE (BIT(INSTANTIATED) | BIT(INIT_MODE) | BIT(STEP_MODE) | BIT(TERMINATED))
#define ANY (LIVE | BIT(ERROR_STATE)) /* after fmi2Error: getters, status, logging, reset, free */
/* A fatal instance answers fmi2Fatal to everything; otherwise fmi2Error unless the phase is in mask. */
#define REQUIRE(c, mask, fn)                                                                                 \
    do {                                                                                                     \
        if (!(c)) return fmi2Error;                                                                          \
        if ((c)->s.phase == FATAL_STATE) return fmi2Fatal;                                                   \
        if (!((mask) & BIT((c)->s.phase))) return fail((c), fn ": illegal call in phase %u", (c)->s.phase); \
    } while (0)

static void setDefaults(State *s) {
    memset(s, 0, sizeof *s);
    s->magic = STATE_MAGIC;
    s->phase = INSTANTIATED;
    s->mode = MODE_ERROR;
    s->v[VR_T] = 0.02;
    s->v[VR_CRASH_TIME] = 1.0;
}

/* Log the failure, then fail as `mode` says. */
static fmi2Status crash(Instance *c, double t, double h) {
    static const fmi2Status LOG_STATUS[N_MODES] = {fmi2Fatal, fmi2Fatal, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Warning};
    static const int LOG_CAT[N_MODES] = {LOG_FATAL, LOG_FATAL, LOG_DISCARD, LOG_ERROR, LOG_FATAL, LOG_WARNING};
    const int m = c->s.mode;
    logMsg(c, LOG_STATUS[m], LOG_CAT[m], "Crasher: failing at t=%.12g (step end %.12g > crash_time %.12g), mode %d = %s", t,
           t + h, c->s.v[VR_CRASH_TIME], m, MODE_NAME[m]);
    switch (m) {
    case MODE_SEGFAULT: {
        /* both volatile: the store must be emitted (gcc drops a plain store through a pointer it
           knows to be NULL, and may turn a visible NULL write into a trap = SIGILL) */
        volatile int *volatile p = NULL;
        *p = 42;
        return fmi2Fatal; /* not reached */
    }
    case MODE_HANG:
        for (;;) {
            struct timespec ts = {1, 0};
            nanosleep(&ts, NULL);
        }
    case MODE_DISCARD:
        c->s.terminated = 1; /* the step is not taken: time and y stay at t */
        return fmi2Discard;
    case MODE_ERROR: c->s.phase = ERROR_STATE; return fmi2Error;
    case MODE_FATAL: c->s.phase = FATAL_STATE; return fmi2Fatal;
    default: /* MODE_NAN */
        c->s.v[VR_Y] = NAN;
        c->s.time = t + h;
        return fmi2OK;
    }
}

/* ---- common functions --------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component comp, fmi2Boolean loggingOn, size_t nCategories, const fmi2String categories[]) {
    Instance *c = comp;
    REQUIRE(c, ANY, "fmi2SetDebugLogging");
    if (nCategories == 0) {
        c->logMask = loggingOn ? ALL_CATEGORIES : 0u;
        return fmi2OK;
    }
    for (size_t i = 0; i < nCategories; i++) {
        int k = 0;
        while (k < N_CATEGORIES && strcmp(categories[i], CATEGORY[k]) != 0) k++;
        if (k == N_CATEGORIES) return fail(c, "fmi2SetDebugLogging: unknown log category '%s'", categories[i]);
        c->logMask = loggingOn ? c->logMask | (1u << k) : c->logMask & ~(1u << k);
    }
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Instance tmp = {.name = (char *)instanceName, .logMask = loggingOn ? ALL_CATEGORIES : 0u};
    Instance *c;
    (void)fmuResourceLocation;
    (void)visible;
    if (functions) tmp.cb = *functions;
    if (fmuType != fmi2CoSimulation) {
        fail(&tmp, "fmi2Instantiate: only co-simulation is supported");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, MODEL_GUID) != 0) {
        fail(&tmp, "fmi2Instantiate: GUID '%s' does not match '%s'", fmuGUID ? fmuGUID : "(null)", MODEL_GUID);
        return NULL;
    }
    c = calloc(1, sizeof *c);
    if (!c) return NULL;
    *c = tmp;
    c->name = strdup(instanceName ? instanceName : "Crasher");
    if (!c->name) {
        free(c);
        return NULL;
    }
    setDefaults(&c->s);
    logMsg(c, fmi2OK, LOG_EVENTS, "instantiated");
    return c;
}

void fmi2FreeInstance(fmi2Component comp) {
    Instance *c = comp;
    if (!c) return;
    free(c->name);
    free(c);
}

fmi2Status fmi2SetupExperiment(fmi2Component comp, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Instance *c = comp;
    (void)toleranceDefined, (void)tolerance, (void)stopTimeDefined, (void)stopTime;
    REQUIRE(c, BIT(INSTANTIATED), "fmi2SetupExperiment");
    c->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Instance *c = comp;
    REQUIRE(c, BIT(INSTANTIATED), "fmi2EnterInitializationMode");
    c->s.phase = INIT_MODE;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Instance *c = comp;
    REQUIRE(c, BIT(INIT_MODE), "fmi2ExitInitializationMode");
    c->s.phase = STEP_MODE;
    logMsg(c, fmi2OK, LOG_EVENTS, "initialized at t=%g: mode %d = %s at crash_time %g s", c->s.time, c->s.mode,
           MODE_NAME[c->s.mode], c->s.v[VR_CRASH_TIME]);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    Instance *c = comp;
    REQUIRE(c, BIT(INIT_MODE) | BIT(STEP_MODE), "fmi2Terminate");
    c->s.phase = TERMINATED;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Instance *c = comp;
    REQUIRE(c, ANY, "fmi2Reset");
    setDefaults(&c->s);
    logMsg(c, fmi2OK, LOG_EVENTS, "reset");
    return fmi2OK;
}

/* ---- variable access ---------------------------------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *c = comp;
    REQUIRE(c, ANY, "fmi2GetReal");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= N_REALS) return fail(c, "fmi2GetReal: unknown value reference %u", vr[i]);
        value[i] = c->s.v[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *c = comp;
    REQUIRE(c, BIT(INSTANTIATED) | BIT(INIT_MODE) | BIT(STEP_MODE), "fmi2SetReal");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] == VR_U) {
            c->s.v[VR_U] = value[i];
            continue;
        }
        if (vr[i] == VR_Y) return fail(c, "fmi2SetReal: y is an output and cannot be set");
        if (vr[i] >= N_REALS) return fail(c, "fmi2SetReal: unknown value reference %u", vr[i]);
        if (c->s.phase == STEP_MODE) return fail(c, "fmi2SetReal: parameters are fixed after initialization");
        if (vr[i] == VR_T && (!(value[i] > 0.0) || !isfinite(value[i])))
            return fail(c, "fmi2SetReal: T must be finite and > 0 (got %g)", value[i]);
        c->s.v[vr[i]] = value[i];
    }
    return fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    Instance *c = comp;
    REQUIRE(c, ANY, "fmi2GetInteger");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_MODE) return fail(c, "fmi2GetInteger: unknown value reference %u", vr[i]);
        value[i] = c->s.mode;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    Instance *c = comp;
    REQUIRE(c, BIT(INSTANTIATED) | BIT(INIT_MODE), "fmi2SetInteger");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_MODE) return fail(c, "fmi2SetInteger: unknown value reference %u", vr[i]);
        if (value[i] < 0 || value[i] >= N_MODES) return fail(c, "fmi2SetInteger: mode must be 0..5 (got %d)", value[i]);
        c->s.mode = value[i];
    }
    return fmi2OK;
}

/* No Boolean or String variables: only empty requests are valid. */
#define NO_VARIABLES(FN, T)                                                                  \
    fmi2Status FN(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, T value[]) { \
        Instance *c = comp;                                                                  \
        (void)value;                                                                         \
        REQUIRE(c, ANY, #FN);                                                                \
        return nvr == 0 ? fmi2OK : fail(c, #FN ": unknown value reference %u", vr[0]);       \
    }
NO_VARIABLES(fmi2GetBoolean, fmi2Boolean)
NO_VARIABLES(fmi2GetString, fmi2String)
NO_VARIABLES(fmi2SetBoolean, const fmi2Boolean)
NO_VARIABLES(fmi2SetString, const fmi2String)

/* ---- FMU state (lets a master roll back and retry after a discard) ------------------------ */

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    Instance *c = comp;
    REQUIRE(c, LIVE, "fmi2GetFMUstate");
    if (!*FMUstate && !(*FMUstate = malloc(sizeof(State)))) return fail(c, "fmi2GetFMUstate: out of memory");
    memcpy(*FMUstate, &c->s, sizeof(State));
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate) {
    Instance *c = comp;
    REQUIRE(c, LIVE, "fmi2SetFMUstate");
    if (!FMUstate || ((State *)FMUstate)->magic != STATE_MAGIC) return fail(c, "fmi2SetFMUstate: invalid FMU state");
    memcpy(&c->s, FMUstate, sizeof(State));
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    if (!comp) return fmi2Error;
    if (FMUstate) {
        free(*FMUstate);
        *FMUstate = NULL;
    }
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate, size_t *size) {
    Instance *c = comp;
    (void)FMUstate;
    REQUIRE(c, ANY, "fmi2SerializedFMUstateSize");
    *size = sizeof(State);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    Instance *c = comp;
    REQUIRE(c, ANY, "fmi2SerializeFMUstate");
    if (!FMUstate || size < sizeof(State)) return fail(c, "fmi2SerializeFMUstate: invalid state or buffer too small");
    memcpy(serializedState, FMUstate, sizeof(State));
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate) {
    Instance *c = comp;
    State s;
    REQUIRE(c, ANY, "fmi2DeSerializeFMUstate");
    if (size != sizeof(State)) return fail(c, "fmi2DeSerializeFMUstate: expected %zu bytes, got %zu", sizeof(State), size);
    memcpy(&s, serializedState, sizeof s);
    if (s.magic != STATE_MAGIC || s.phase > FATAL_STATE || s.mode < 0 || s.mode >= N_MODES)
        return fail(c, "fmi2DeSerializeFMUstate: not a Crasher state");
    if (!*FMUstate && !(*FMUstate = malloc(sizeof(State)))) return fail(c, "fmi2DeSerializeFMUstate: out of memory");
    memcpy(*FMUstate, &s, sizeof s);
    return fmi2OK;
}

/* ---- co-simulation ------------------------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *c = comp;
    const double t = currentCommunicationPoint, h = communicationStepSize, tc = c ? c->s.v[VR_CRASH_TIME] : 0.0;
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE(c, BIT(STEP_MODE), "fmi2DoStep");
    if (!(h > 0.0)) return fail(c, "fmi2DoStep: step size must be > 0 (got %g)", h);
    if (fabs(t - c->s.time) > 1e-9 * fmax(1.0, fabs(t)))
        return fail(c, "fmi2DoStep: communication point %.17g does not match the FMU time %.17g", t, c->s.time);
    if (t + h > tc + 1e-9 * fmax(1.0, fabs(tc))) return crash(c, t, h);
    c->s.v[VR_Y] = c->s.v[VR_U] + (c->s.v[VR_Y] - c->s.v[VR_U]) * exp(-h / c->s.v[VR_T]);
    c->s.time = t + h;
    c->s.terminated = 0;
    return fmi2OK;
}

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
    *value = c->s.terminated ? fmi2True : fmi2False;
    return fmi2OK;
}

/* ---- not supported: log and return fmi2Error ---------------------------------------------- */

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#define UNSUPPORTED(FN, ...)                    \
    fmi2Status FN(fmi2Component comp, __VA_ARGS__) { \
        Instance *c = comp;                     \
        REQUIRE(c, ANY, #FN);                   \
        return fail(c, #FN " is not supported"); \
    }

UNSUPPORTED(fmi2GetDirectionalDerivative, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
            const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[])
UNSUPPORTED(fmi2SetRealInputDerivatives, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[], const fmi2Real value[])
UNSUPPORTED(fmi2GetRealOutputDerivatives, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[], fmi2Real value[])
UNSUPPORTED(fmi2GetStatus, const fmi2StatusKind s, fmi2Status *value)
UNSUPPORTED(fmi2GetIntegerStatus, const fmi2StatusKind s, fmi2Integer *value)
UNSUPPORTED(fmi2GetStringStatus, const fmi2StatusKind s, fmi2String *value)
UNSUPPORTED(fmi2NewDiscreteStates, fmi2EventInfo *eventInfo)
UNSUPPORTED(fmi2CompletedIntegratorStep, fmi2Boolean noSetFMUStatePriorToCurrentPoint, fmi2Boolean *enterEventMode,
            fmi2Boolean *terminateSimulation)
UNSUPPORTED(fmi2SetTime, fmi2Real time)
UNSUPPORTED(fmi2SetContinuousStates, const fmi2Real x[], size_t nx)
UNSUPPORTED(fmi2GetDerivatives, fmi2Real derivatives[], size_t nx)
UNSUPPORTED(fmi2GetEventIndicators, fmi2Real eventIndicators[], size_t ni)
UNSUPPORTED(fmi2GetContinuousStates, fmi2Real x[], size_t nx)
UNSUPPORTED(fmi2GetNominalsOfContinuousStates, fmi2Real x_nominal[], size_t nx)
#pragma GCC diagnostic pop

/* unsupported functions without arguments besides the instance */
static fmi2Status unsupported(fmi2Component comp, const char *fn) {
    Instance *c = comp;
    REQUIRE(c, ANY, "unsupported");
    return fail(c, "%s is not supported", fn);
}
fmi2Status fmi2CancelStep(fmi2Component comp) { return unsupported(comp, "fmi2CancelStep"); }
fmi2Status fmi2EnterEventMode(fmi2Component comp) { return unsupported(comp, "fmi2EnterEventMode"); }
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) { return unsupported(comp, "fmi2EnterContinuousTimeMode"); }
