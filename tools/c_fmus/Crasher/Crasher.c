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
 * The FMI 2.0 API is common/fmi2_common.h; MODEL_GUID is passed by tools/build_c_fmus.py from
 * modelDescription.xml.
 */
#define _POSIX_C_SOURCE 200809L /* nanosleep */
#include <stdint.h>
#include <time.h>

#define FMU_NAME "Crasher"
#define CAN_GET_AND_SET_FMU_STATE 1 /* lets a master roll back and retry after a discard */
#define STATE_MAGIC 0x43525348u     /* "CRSH" */

enum { LOG_EVENTS, LOG_WARNING, LOG_DISCARD, LOG_ERROR, LOG_FATAL, N_CATEGORIES };
static const char *const CATEGORY[N_CATEGORIES] = {"logEvents", "logStatusWarning", "logStatusDiscard", "logStatusError",
                                                   "logStatusFatal"};

/* Real value references (= index into State.v); the Integer `mode` has value reference 4 */
enum { VR_U, VR_Y, VR_T, VR_CRASH_TIME, N_REALS };
enum { VR_MODE = 4 };
enum { MODE_SEGFAULT, MODE_HANG, MODE_DISCARD, MODE_ERROR, MODE_FATAL, MODE_NAN, N_MODES };
static const char *const MODE_NAME[N_MODES] = {"segfault", "hang", "fmi2Discard", "fmi2Error", "fmi2Fatal", "NaN output"};

typedef struct {
    uint32_t magic;
    uint32_t phase;
    int32_t mode;
    int32_t terminated; /* fmi2Terminated status after a discard */
    double time;
    double v[N_REALS];
} State;

#define FMU_LOG_TERMINATED(c) ((void)(c)) /* fmi2Terminate logs nothing */
#define FMU_TERMINATED(s) ((s)->terminated)
#define FMU_HAS_INTEGERS /* mode, defined below */

#include "fmi2_common.h"
#include "first_order_lag.h"

static void modelDefaults(State *s) {
    s->mode = MODE_ERROR;
    s->v[VR_T] = 0.02;
    s->v[VR_CRASH_TIME] = 1.0;
}

static int modelStateValid(const State *s) { return s->phase <= FATAL_STATE && s->mode >= 0 && s->mode < N_MODES; }

static double modelGetReal(const State *s, unsigned vr) { return s->v[vr]; }

/* u is an input; T and crash_time are fixed parameters */
static fmi2Status modelCheckReal(Instance *c, unsigned vr, double value, const char *fn) {
    if (vr == VR_U) return fmi2OK;
    if (vr == VR_Y) return lagOutputIsFixed(c, fn);
    if (c->s.phase == STEP_MODE) return fail(c, "%s: parameters are fixed after initialization", fn);
    return vr == VR_T ? lagCheckTimeConstant(c, value, fn) : fmi2OK;
}

fmi2Status fmi2GetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    Instance *c = comp;
    REQUIRE(c, ANY, "fmi2GetInteger");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_MODE) return unknownVariable(c, vr[i], "fmi2GetInteger");
        value[i] = c->s.mode;
    }
    return fmi2OK;
}

fmi2Status fmi2SetInteger(fmi2Component comp, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    Instance *c = comp;
    REQUIRE(c, BIT(INSTANTIATED) | BIT(INIT_MODE), "fmi2SetInteger");
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] != VR_MODE) return unknownVariable(c, vr[i], "fmi2SetInteger");
        if (value[i] < 0 || value[i] >= N_MODES) return fail(c, "fmi2SetInteger: mode must be 0..5 (got %d)", value[i]);
        c->s.mode = value[i];
    }
    return fmi2OK;
}

static fmi2Status modelExitInitialization(Instance *c) {
    logEvent(c, "initialized at t=%g: mode %d = %s at crash_time %g s", c->s.time, c->s.mode, MODE_NAME[c->s.mode],
             c->s.v[VR_CRASH_TIME]);
    return fmi2OK;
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
    default: /* MODE_NAN: fmi2OK, and fmi2DoStep advances the time to t + h */
        c->s.v[VR_Y] = NAN;
        return fmi2OK;
    }
}

static fmi2Status modelDoStep(Instance *c, double t, double h) {
    const double tc = c->s.v[VR_CRASH_TIME];
    if (t + h > tc + 1e-9 * fmax(1.0, fabs(tc))) return crash(c, t, h);
    c->s.v[VR_Y] = lagResponse(c->s.v[VR_Y], c->s.v[VR_U], h, c->s.v[VR_T]);
    c->s.terminated = 0;
    return fmi2OK;
}
