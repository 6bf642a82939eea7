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
 * The FMI 2.0 API is common/fmi2_common.h; MODEL_GUID is passed by tools/build_c_fmus.py from
 * modelDescription.xml.
 */
#include <stdint.h>

#define FMU_NAME "PositionPid"
#define CAN_GET_AND_SET_FMU_STATE 0
#define STATE_MAGIC 0x50504944u /* "PPID" (the state is never handed out) */

/* log categories, in the order of <LogCategories> */
enum { LOG_EVENTS, LOG_ERROR, N_CATEGORIES };
static const char *const CATEGORY[N_CATEGORIES] = {"logEvents", "logStatusError"};

/* value references (= index into State.v) */
enum { VR_MEAS, VR_REF, VR_FORCE, VR_KP, VR_KI, VR_KD, VR_TF, VR_FMIN, VR_FMAX, N_VARS };

/* The variables and the controller's memory. */
typedef struct {
    uint32_t magic;
    uint32_t phase;
    double time;
    double v[N_VARS];
    double integral;   /* I [N] */
    double derivative; /* D [mm/s] */
    double last;       /* previous measurement [mm] */
    int has_last;
} State;

#include "fmi2_common.h"

static void modelDefaults(State *s) {
    s->v[VR_KP] = 1.0e-3;
    s->v[VR_TF] = 0.01;
    s->v[VR_FMIN] = -1.0e6;
    s->v[VR_FMAX] = 1.0e6;
}

static double unclipped(const State *s) {
    return s->v[VR_KP] * (s->v[VR_REF] - s->v[VR_MEAS]) + s->integral + s->v[VR_KD] * s->derivative;
}

/* force, computed from the current inputs (direct feedthrough) */
static double modelGetReal(const State *s, unsigned vr) {
    return vr == VR_FORCE ? fmin(fmax(unclipped(s), s->v[VR_FMIN]), s->v[VR_FMAX]) : s->v[vr];
}

static fmi2Status modelCheckReal(Instance *c, unsigned vr, double value, const char *fn) {
    if (vr == VR_FORCE) return fail(c, "%s: force is an output and cannot be set", fn);
    if (vr == VR_TF && (!(value >= 0.0) || !isfinite(value)))
        return fail(c, "%s: Tf must be finite and >= 0 (got %g)", fn, value);
    return fmi2OK; /* inputs and tunable parameters */
}

static fmi2Status modelExitInitialization(Instance *c) {
    if (c->s.v[VR_FMIN] > c->s.v[VR_FMAX]) return fail(c, "F_min = %g exceeds F_max = %g", c->s.v[VR_FMIN], c->s.v[VR_FMAX]);
    logEvent(c, "initialized at t=%g: Kp=%g N/mm, Ki=%g, Kd=%g", c->s.time, c->s.v[VR_KP], c->s.v[VR_KI], c->s.v[VR_KD]);
    return fmi2OK;
}

static fmi2Status modelDoStep(Instance *c, double t, double h) {
    State *s = &c->s;
    const double e = s->v[VR_REF] - s->v[VR_MEAS];
    const double u = unclipped(s);
    const int saturated = (u >= s->v[VR_FMAX] && e > 0.0) || (u <= s->v[VR_FMIN] && e < 0.0);
    (void)t;
    if (!saturated) s->integral += s->v[VR_KI] * e * h;
    if (s->has_last) {
        const double rate = -(s->v[VR_MEAS] - s->last) / h;
        s->derivative += h / (s->v[VR_TF] + h) * (rate - s->derivative);
    }
    s->last = s->v[VR_MEAS];
    s->has_last = 1;
    return fmi2OK;
}
