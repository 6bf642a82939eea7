/*
 * PositionPid -- FMI 2.0 co-simulation FMU (hand-written C, test fixture): a "third-party" controller.
 *
 * A position PID that works in millimetres, as a controller from another tool might:
 *     e = reference - measurement                     [mm]
 *     force = clip(Kp*e + I + Kd*D, F_min, F_max)       [N]   (direct feedthrough of both inputs)
 * Over each communication step h (inputs held):
 *     I <- I + Ki*e*h unless the output is saturated and e pushes it further (conditional integration),
 *     D <- D + h/(Tf + h) * (-(measurement - measurement_prev)/h - D)   (filtered derivative of -y,
 *     backward Euler; no derivative kick on reference steps), from the second step on.
 * The same algorithm as biouuv's PidController (components/demo/pid.py), in other units and with other
 * variable names, so that replacing one by the other is exact up to round-off.
 *
 * It does NOT support FMU state: canGetAndSetFMUstate="false", and fmi2Get/Set/FreeFMUstate and the
 * serialization functions log and return fmi2Error.
 *
 * Every fmi2 function of fmi2Functions.h is defined (fmpy binds them all at load time);
 * those this model does not support log and return fmi2Error.
 * MODEL_GUID is passed by tools/build_c_fmus.py from modelDescription.xml.
 */
#define _POSIX_C_SOURCE 200809L /* strdup */
#include <math.h>
#include <stdarg.h>
#include <stdint.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#ifndef MODEL_GUID
#error "MODEL_GUID must be defined (tools/build_c_fmus.py passes the guid of modelDescription.xml)"
#endif

/* value references (= index into State.v) */
enum { VR_MEAS, VR_REF, VR_FORCE, VR_KP, VR_KI, VR_KD, VR_TF, VR_FMIN, VR_FMAX, N_VARS };

typedef enum { INSTANTIATED, INIT_MODE, STEP_MODE, TERMINATED } Phase;

/* log categories, in the order of <LogCategories> */
enum { LOG_EVENTS, LOG_ERROR, N_CATEGORIES };
static const char *const CATEGORY[N_CATEGORIES] = {"logEvents", "logStatusError"};
#define ALL_CATEGORIES ((1u << N_CATEGORIES) - 1u)

/* The controller's memory besides its variables. */
typedef struct {
    uint32_t phase;
    double time;
    double v[N_VARS];
    double integral;   /* I [N] */
    double derivative; /* D [mm/s] */
    double last;       /* previous measurement [mm] */
    int has_last;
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
    /* the logger treats its message as a printf format: escape '%' */
    for (size_t i = 0; msg[i] && j + 2 < sizeof esc; i++) {
        if (msg[i] == '%') esc[j++] = '%';
        esc[j++] = msg[i];
    }
    esc[j] = '\0';
    c->cb.logger(c->cb.componentEnvironment, c->name ? c->name : "PositionPid", status, CATEGORY[cat], esc);
}

__attribute__((format(printf, 3, 4))) static void logEvent(const Instance *c, int cat, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, fmi2OK, cat, fmt, ap);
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

/* fmi2Error unless the instance is in one of the phases of mask (bit per Phase). */
#define REQUIRE(c, mask, fn)                                                          \
    do {                                                                              \
        if (!(c)) return fmi2Error;                                                   \
        if (!((mask) & (1u << (c)->s.phase))) return fail((c), fn ": illegal call in phase %u", (c)->s.phase); \
    } while (0)
#define ANY ((1u << INSTANTIATED) | (1u << INIT_MODE) | (1u << STEP_MODE) | (1u << TERMINATED))
#define BEFORE_STEP ((1u << INSTANTIATED) | (1u << INIT_MODE))

static void setDefaults(State *s) {
    memset(s, 0, sizeof *s);
    s->phase = INSTANTIATED;
    s->v[VR_KP] = 1.0e-3;
    s->v[VR_TF] = 0.01;
    s->v[VR_FMIN] = -1.0e6;
    s->v[VR_FMAX] = 1.0e6;
}

static double unclipped(const State *s) {
    return s->v[VR_KP] * (s->v[VR_REF] - s->v[VR_MEAS]) + s->integral + s->v[VR_KD] * s->derivative;
}

/* force, computed from the current inputs (direct feedthrough) */
static double output(const State *s) { return fmin(fmax(unclipped(s), s->v[VR_FMIN]), s->v[VR_FMAX]); }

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
    (void)fmuResourceLocation; /* no resources */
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
    c->name = strdup(instanceName ? instanceName : "PositionPid");
    if (!c->name) {
        free(c);
        return NULL;
    }
    setDefaults(&c->s);
    logEvent(c, LOG_EVENTS, "instantiated");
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
    (void)toleranceDefined; /* a discrete controller: tolerance and stop time are not needed */
    (void)tolerance;
    (void)stopTimeDefined;
    (void)stopTime;
    REQUIRE(c, 1u << INSTANTIATED, "fmi2SetupExperiment");
    c->s.time = startTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component comp) {
    Instance *c = comp;
    REQUIRE(c, 1u << INSTANTIATED, "fmi2EnterInitializationMode");
    c->s.phase = INIT_MODE;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component comp) {
    Instance *c = comp;
    REQUIRE(c, 1u << INIT_MODE, "fmi2ExitInitializationMode");
    if (c->s.v[VR_FMIN] > c->s.v[VR_FMAX]) return fail(c, "F_min = %g exceeds F_max = %g", c->s.v[VR_FMIN], c->s.v[VR_FMAX]);
    c->s.phase = STEP_MODE;
    logEvent(c, LOG_EVENTS, "initialized at t=%g: Kp=%g N/mm, Ki=%g, Kd=%g", c->s.time, c->s.v[VR_KP], c->s.v[VR_KI], c->s.v[VR_KD]);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component comp) {
    Instance *c = comp;
    REQUIRE(c, (1u << INIT_MODE) | (1u << STEP_MODE), "fmi2Terminate");
    c->s.phase = TERMINATED;
    logEvent(c, LOG_EVENTS, "terminated at t=%g", c->s.time);
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component comp) {
    Instance *c = comp;
    REQUIRE(c, ANY, "fmi2Reset");
    setDefaults(&c->s);
    logEvent(c, LOG_EVENTS, "reset");
    return fmi2OK;
}

/* ---- variable access ---------------------------------------------------------------------- */

fmi2Status fmi2GetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    Instance *c = comp;
    REQUIRE(c, ANY, "fmi2GetReal");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= N_VARS) return fail(c, "fmi2GetReal: unknown value reference %u", vr[i]);
        value[i] = vr[i] == VR_FORCE ? output(&c->s) : c->s.v[vr[i]];
    }
    return fmi2OK;
}

fmi2Status fmi2SetReal(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    Instance *c = comp;
    REQUIRE(c, BEFORE_STEP | (1u << STEP_MODE), "fmi2SetReal");
    for (size_t i = 0; i < nvr; i++) {
        switch (vr[i]) {
        case VR_FORCE: return fail(c, "fmi2SetReal: force is an output and cannot be set");
        case VR_TF:
            if (!(value[i] >= 0.0) || !isfinite(value[i])) return fail(c, "fmi2SetReal: Tf must be finite and >= 0 (got %g)", value[i]);
            break;
        case VR_MEAS:
        case VR_REF:
        case VR_KP:
        case VR_KI:
        case VR_KD:
        case VR_FMIN:
        case VR_FMAX: break;
        default: return fail(c, "fmi2SetReal: unknown value reference %u", vr[i]);
        }
        c->s.v[vr[i]] = value[i];
    }
    return fmi2OK;
}

/* This model has no Integer, Boolean or String variables: only empty requests are valid. */
#define NO_VARIABLES(FN, T)                                                              \
    fmi2Status FN(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, T value[]) { \
        (void)value;                                                                     \
        if (!comp) return fmi2Error;                                                     \
        return nvr == 0 ? fmi2OK : fail(comp, #FN ": unknown value reference %u", vr[0]); \
    }
NO_VARIABLES(fmi2GetInteger, fmi2Integer)
NO_VARIABLES(fmi2GetBoolean, fmi2Boolean)
NO_VARIABLES(fmi2GetString, fmi2String)
NO_VARIABLES(fmi2SetInteger, const fmi2Integer)
NO_VARIABLES(fmi2SetBoolean, const fmi2Boolean)
NO_VARIABLES(fmi2SetString, const fmi2String)

/* ---- FMU state: not supported (canGetAndSetFMUstate="false") --------------------------------- */

fmi2Status fmi2GetFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return comp ? fail(comp, "fmi2GetFMUstate is not supported (canGetAndSetFMUstate=\"false\")") : fmi2Error;
}
fmi2Status fmi2SetFMUstate(fmi2Component comp, fmi2FMUstate FMUstate) {
    (void)FMUstate;
    return comp ? fail(comp, "fmi2SetFMUstate is not supported (canGetAndSetFMUstate=\"false\")") : fmi2Error;
}
fmi2Status fmi2FreeFMUstate(fmi2Component comp, fmi2FMUstate *FMUstate) {
    (void)FMUstate;
    return comp ? fail(comp, "fmi2FreeFMUstate is not supported (canGetAndSetFMUstate=\"false\")") : fmi2Error;
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component comp, fmi2FMUstate FMUstate, size_t *size) {
    (void)FMUstate;
    (void)size;
    return comp ? fail(comp, "fmi2SerializedFMUstateSize is not supported") : fmi2Error;
}
fmi2Status fmi2SerializeFMUstate(fmi2Component comp, fmi2FMUstate FMUstate, fmi2Byte serializedState[], size_t size) {
    (void)FMUstate;
    (void)serializedState;
    (void)size;
    return comp ? fail(comp, "fmi2SerializeFMUstate is not supported") : fmi2Error;
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component comp, const fmi2Byte serializedState[], size_t size, fmi2FMUstate *FMUstate) {
    (void)serializedState;
    (void)size;
    (void)FMUstate;
    return comp ? fail(comp, "fmi2DeSerializeFMUstate is not supported") : fmi2Error;
}

/* ---- co-simulation ------------------------------------------------------------------------ */

fmi2Status fmi2DoStep(fmi2Component comp, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Instance *c = comp;
    const double t = currentCommunicationPoint, h = communicationStepSize;
    (void)noSetFMUStatePriorToCurrentPoint;
    REQUIRE(c, 1u << STEP_MODE, "fmi2DoStep");
    if (!(h > 0.0)) return fail(c, "fmi2DoStep: step size must be > 0 (got %g)", h);
    if (fabs(t - c->s.time) > 1e-9 * fmax(1.0, fabs(t)))
        return fail(c, "fmi2DoStep: communication point %.17g does not match the FMU time %.17g", t, c->s.time);
    {
        State *s = &c->s;
        const double e = s->v[VR_REF] - s->v[VR_MEAS];
        const double u = unclipped(s);
        const int saturated = (u >= s->v[VR_FMAX] && e > 0.0) || (u <= s->v[VR_FMIN] && e < 0.0);
        if (!saturated) s->integral += s->v[VR_KI] * e * h;
        if (s->has_last) {
            const double rate = -(s->v[VR_MEAS] - s->last) / h;
            s->derivative += h / (s->v[VR_TF] + h) * (rate - s->derivative);
        }
        s->last = s->v[VR_MEAS];
        s->has_last = 1;
    }
    c->s.time = t + h;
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
    *value = fmi2False; /* never asks the master to stop */
    return fmi2OK;
}

/* ---- not supported: log and return fmi2Error ---------------------------------------------- */

#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wunused-parameter"
#define UNSUPPORTED(FN, ...) \
    fmi2Status FN(fmi2Component comp, __VA_ARGS__) { return comp ? fail(comp, #FN " is not supported") : fmi2Error; }

UNSUPPORTED(fmi2GetDirectionalDerivative, const fmi2ValueReference vUnknown_ref[], size_t nUnknown,
            const fmi2ValueReference vKnown_ref[], size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[])
/* co-simulation extras (canInterpolateInputs="false", maxOutputDerivativeOrder="0", synchronous doStep) */
UNSUPPORTED(fmi2SetRealInputDerivatives, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[], const fmi2Real value[])
UNSUPPORTED(fmi2GetRealOutputDerivatives, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer order[], fmi2Real value[])
UNSUPPORTED(fmi2GetStatus, const fmi2StatusKind s, fmi2Status *value)
UNSUPPORTED(fmi2GetIntegerStatus, const fmi2StatusKind s, fmi2Integer *value)
UNSUPPORTED(fmi2GetStringStatus, const fmi2StatusKind s, fmi2String *value)
fmi2Status fmi2CancelStep(fmi2Component comp) { return comp ? fail(comp, "fmi2CancelStep is not supported") : fmi2Error; }
/* model exchange: this FMU is co-simulation only */
UNSUPPORTED(fmi2NewDiscreteStates, fmi2EventInfo *eventInfo)
UNSUPPORTED(fmi2CompletedIntegratorStep, fmi2Boolean noSetFMUStatePriorToCurrentPoint, fmi2Boolean *enterEventMode,
            fmi2Boolean *terminateSimulation)
UNSUPPORTED(fmi2SetTime, fmi2Real time)
UNSUPPORTED(fmi2SetContinuousStates, const fmi2Real x[], size_t nx)
UNSUPPORTED(fmi2GetDerivatives, fmi2Real derivatives[], size_t nx)
UNSUPPORTED(fmi2GetEventIndicators, fmi2Real eventIndicators[], size_t ni)
UNSUPPORTED(fmi2GetContinuousStates, fmi2Real x[], size_t nx)
UNSUPPORTED(fmi2GetNominalsOfContinuousStates, fmi2Real x_nominal[], size_t nx)
fmi2Status fmi2EnterEventMode(fmi2Component comp) { return comp ? fail(comp, "fmi2EnterEventMode is not supported") : fmi2Error; }
fmi2Status fmi2EnterContinuousTimeMode(fmi2Component comp) {
    return comp ? fail(comp, "fmi2EnterContinuousTimeMode is not supported") : fmi2Error;
}
#pragma GCC diagnostic pop
