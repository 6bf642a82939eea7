/*
 * HeldGain3 -- FMI 3.0 co-simulation FMU with Event Mode (hand-written C, test fixture).
 *
 * y = K * u, with the rule FMI 3.0 gives co-simulation outputs: in Step Mode a getter returns the output
 * of the last fmi3DoStep (or of the last Event Mode), whatever fmi3SetFloat64 set since; only in
 * Initialization Mode and in Event Mode (hasEventMode, entered when the importer instantiated with
 * eventModeUsed) is y recomputed from the current u. A master that re-reads y after a set in Step Mode
 * reads a stale value -- the fixture for tests of re-reading outputs (tests/platform/test_rereading.py
 * does the same on synthetic instances).
 *
 * The FMI 3.0 API is common/fmi3_common.h; MODEL_GUID (the instantiationToken) is passed by
 * tools/build_c_fmus.py.
 */
#include <stdint.h>

#include "fmi3Functions.h"

#define FMU_NAME "HeldGain3"
#define CAN_GET_AND_SET_FMU_STATE 1
#define STATE_MAGIC 0x48473333u /* "HG33" */

enum { LOG_EVENTS, LOG_ERROR, N_CATEGORIES };
static const char *const CATEGORY[N_CATEGORIES] = {"logEvents", "logStatusError"};

/* value references (= index into State.v; v[VR_TIME] is unused, time lives in State.time);
   v[VR_Y] holds the output of the last step or Event Mode */
enum { VR_TIME, VR_U, VR_Y, VR_K, N_VARS };

typedef struct {
    uint32_t magic;
    uint32_t phase;
    double time;
    double v[N_VARS];
} State;

#define FMU_LOG_INSTANTIATED(c) \
    logEvent((c), "%s instantiated (K=%g, eventModeUsed=%d)", (c)->name, (c)->s.v[VR_K], (int)(c)->eventModeUsed)

#include "fmi3_common.h"

/* ---- the model ---------------------------------------------------------------------------- */

static void modelDefaults(State *s) {
    s->v[VR_U] = 0.0;
    s->v[VR_K] = 1.0;
    s->v[VR_Y] = 0.0;
}

static int modelStateValid(const State *s) { return s->phase <= TERMINATED; }

/* the output y = K u where the standard lets it be recomputed, else the value held since the last step */
static double modelGetReal(const State *s, unsigned vr) {
    if (vr == VR_TIME) return s->time;
    if (vr == VR_Y && (s->phase == INIT_MODE || s->phase == EVENT_MODE)) return s->v[VR_K] * s->v[VR_U];
    return s->v[vr];
}

static fmi3Status modelCheckReal(Instance *c, unsigned vr, double value, const char *fn) {
    (void)value;
    if (vr == VR_TIME) return fail(c, "%s: time cannot be set", fn);
    if (vr == VR_Y) return fail(c, "%s: the output y cannot be set", fn);
    return fmi3OK;
}

/* hold y = K u: at the end of a step, of initialisation and of Event Mode */
static void hold(State *s) { s->v[VR_Y] = s->v[VR_K] * s->v[VR_U]; }

static void modelExitInitialization(Instance *c) { hold(&c->s); }

static void modelEnterStepMode(Instance *c) { hold(&c->s); }

static void modelDoStep(Instance *c, double t, double h) {
    (void)t, (void)h;
    hold(&c->s); /* u held over the step: y at t + h */
}
