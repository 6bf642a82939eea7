/*
 * FirstOrderLag -- FMI 2.0 co-simulation FMU (hand-written C, test fixture).
 *
 * Servo-valve / actuator lag   T * dy/dt = K * u - y,   y(t0) = y0,
 * solved exactly over each fmi2DoStep (the model is common/first_order_lag.h, shared with the FMI 3.0
 * FirstOrderLag3).  The FMI 2.0 API is common/fmi2_common.h; MODEL_GUID is passed by
 * tools/build_c_fmus.py from modelDescription.xml.
 */
#include <stdint.h>

#define FMU_NAME "FirstOrderLag"
#define CAN_GET_AND_SET_FMU_STATE 1
#define STATE_MAGIC 0x464f4c32u /* "FOL2" */

/* log categories, in the order of <LogCategories> */
enum { LOG_EVENTS, LOG_ERROR, N_CATEGORIES };
static const char *const CATEGORY[N_CATEGORIES] = {"logEvents", "logStatusError"};

/* value references (= index into State.v): the lag variables of first_order_lag.h */
enum { VR_U, VR_Y, VR_T, VR_K, VR_Y0, N_VARS };

typedef struct {
    uint32_t magic;
    uint32_t phase;
    double time;
    double v[N_VARS];
} State;

#define FMU_LOG_INSTANTIATED(c) \
    logEvent((c), "instantiated (T=%g s, K=%g, y0=%g N)", (c)->s.v[VR_T], (c)->s.v[VR_K], (c)->s.v[VR_Y0])

#include "fmi2_common.h"
#include "first_order_lag.h"

static int initialized(const State *s) { return s->phase == STEP_MODE || s->phase == TERMINATED; }

static void modelDefaults(State *s) { lagDefaults(s->v); }

static int modelStateValid(const State *s) { return s->phase <= TERMINATED; }

static double modelGetReal(const State *s, unsigned vr) { return lagGet(s->v, (int)vr, initialized(s)); }

static fmi2Status modelCheckReal(Instance *c, unsigned vr, double value, const char *fn) {
    return lagCheck(c, (int)vr, value, initialized(&c->s), fn);
}

static fmi2Status modelExitInitialization(Instance *c) {
    lagInitialize(c, c->s.v);
    return fmi2OK;
}

static fmi2Status modelDoStep(Instance *c, double t, double h) {
    (void)t;
    lagStep(c->s.v, h);
    return fmi2OK;
}
