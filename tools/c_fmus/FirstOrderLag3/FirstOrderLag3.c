/*
 * FirstOrderLag3 -- FMI 3.0 co-simulation FMU (hand-written C, test fixture).
 *
 * Same model as FirstOrderLag (FMI 2.0):  T * dy/dt = K * u - y,  y(t0) = y0,
 * solved exactly over each fmi3DoStep with u held:  y <- K u + (y - K u) * exp(-h / T)
 * (common/first_order_lag.h).  The FMI 3.0 API is common/fmi3_common.h; MODEL_GUID (the
 * instantiationToken) is passed by tools/build_c_fmus.py.
 */
#include <stdint.h>

#include "fmi3Functions.h"

#define FMU_NAME "FirstOrderLag3"
#define CAN_GET_AND_SET_FMU_STATE 1
#define STATE_MAGIC 0x464f4c33u /* "FOL3" */

enum { LOG_EVENTS, LOG_ERROR, N_CATEGORIES };
static const char *const CATEGORY[N_CATEGORIES] = {"logEvents", "logStatusError"};

/* value references (= index into State.v; v[VR_TIME] is unused, time lives in State.time),
   then the lag variables of first_order_lag.h */
enum { VR_TIME, VR_U, VR_Y, VR_T, VR_K, VR_Y0, N_VARS };

typedef struct {
    uint32_t magic;
    uint32_t phase;
    double time;
    double v[N_VARS];
} State;

#define FMU_LOG_INSTANTIATED(c) \
    logEvent((c), "%s instantiated (T=%g s, K=%g, y0=%g N)", (c)->name, (c)->s.v[VR_T], (c)->s.v[VR_K], (c)->s.v[VR_Y0])

#include "fmi3_common.h"
#include "first_order_lag.h"

/* ---- the model ---------------------------------------------------------------------------- */

static int initialized(const State *s) { return s->phase >= EVENT_MODE; }

/* the lag variables of first_order_lag.h: State.v after v[VR_TIME] */
static double *lag(State *s) { return s->v + VR_U; }

static void modelDefaults(State *s) { lagDefaults(lag(s)); }

static int modelStateValid(const State *s) { return s->phase <= TERMINATED; }

static double modelGetReal(const State *s, unsigned vr) {
    return vr == VR_TIME ? s->time : lagGet(s->v + VR_U, (int)vr - VR_U, initialized(s));
}

static fmi3Status modelCheckReal(Instance *c, unsigned vr, double value, const char *fn) {
    if (vr == VR_TIME) return fail(c, "%s: time cannot be set", fn);
    return lagCheck(c, (int)vr - VR_U, value, initialized(&c->s), fn);
}

static void modelExitInitialization(Instance *c) { lagInitialize(c, lag(&c->s)); }

static void modelEnterStepMode(Instance *c) { (void)c; }

static void modelDoStep(Instance *c, double t, double h) {
    (void)t;
    lagStep(lag(&c->s), h);
}
