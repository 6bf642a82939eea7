/*
 * first_order_lag.h -- the lag model of FirstOrderLag (FMI 2.0) and FirstOrderLag3 (FMI 3.0); the
 * Crasher uses its step and its check of T.
 *
 *     T * dy/dt = K * u - y,   y(t0) = y0
 *
 * Each step holds u constant and applies the exact solution
 *     y <- K u + (y - K u) * exp(-h / T),
 * so any (variable) communication step size gives the closed-form result.  y is a state: it does
 * not depend on u within a step (no direct feedthrough).
 *
 * The variables, in value-reference order, form the array lag[LAG_N] (FirstOrderLag: State.v;
 * FirstOrderLag3 has `time` first: State.v + 1).  Include after fmi2_common.h / fmu_common.h.
 */
#ifndef FIRST_ORDER_LAG_H
#define FIRST_ORDER_LAG_H

enum { LAG_U, LAG_Y, LAG_T, LAG_K, LAG_Y0, LAG_N };

/* The response after h of a lag with time constant T, from y towards target. */
static inline double lagResponse(double y, double target, double h, double T) { return target + (y - target) * exp(-h / T); }

static inline void lagDefaults(double lag[LAG_N]) {
    lag[LAG_T] = 0.02;
    lag[LAG_K] = 1.0;
}

/* y is calculated: before initialization it equals y0 */
static inline double lagGet(const double lag[LAG_N], int var, int initialized) {
    return var == LAG_Y && !initialized ? lag[LAG_Y0] : lag[var];
}

static inline Status lagCheckTimeConstant(const Instance *c, double T, const char *fn) {
    if (!(T > 0.0) || !isfinite(T)) return fail(c, "%s: T must be finite and > 0 (got %g)", fn, T);
    return STATUS_OK;
}

static inline Status lagOutputIsFixed(const Instance *c, const char *fn) {
    return fail(c, "%s: y is an output and cannot be set", fn);
}

/* May value be stored in lag variable var now? (fn: the setter, for the error message) */
static inline Status lagCheck(const Instance *c, int var, double value, int initialized, const char *fn) {
    switch (var) {
    case LAG_Y: return lagOutputIsFixed(c, fn);
    case LAG_T: return lagCheckTimeConstant(c, value, fn);
    case LAG_Y0: return initialized ? fail(c, "%s: y0 is fixed after initialization", fn) : STATUS_OK;
    default: return STATUS_OK; /* u, K */
    }
}

/* Leaving initialization mode: y starts at y0. */
static inline void lagInitialize(Instance *c, double lag[LAG_N]) {
    lag[LAG_Y] = lag[LAG_Y0];
    logEvent(c, "initialized at t=%g: y=%g N, T=%g s, K=%g", c->s.time, lag[LAG_Y], lag[LAG_T], lag[LAG_K]);
}

static inline void lagStep(double lag[LAG_N], double h) {
    lag[LAG_Y] = lagResponse(lag[LAG_Y], lag[LAG_K] * lag[LAG_U], h, lag[LAG_T]);
}

#endif /* FIRST_ORDER_LAG_H */
