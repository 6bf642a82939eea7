/*
 * fmu_common.h -- the part of the hand-written test FMUs that FMI 2.0 and FMI 3.0 share.
 *
 * Not included by a model directly: fmi2_common.h (FMI 2.0) and fmi3_common.h (FMI 3.0) include it
 * after they have defined
 *
 *   from the model
 *     FMU_NAME             model identifier: default instance name, "not a <FMU_NAME> state"
 *     CAN_GET_AND_SET_FMU_STATE   1 or 0, as canGetAndSetFMUstate in modelDescription.xml (0: no
 *                          FMU-state helpers, and no modelStateValid hook)
 *     STATE_MAGIC          value of State.magic: guards FMU-state pointers and serialized states
 *     LOG_EVENTS, LOG_ERROR, N_CATEGORIES, CATEGORY[]   log categories, in the order of <LogCategories>
 *     State                everything an FMU state must capture, plain data (copied with memcpy), with
 *                          members uint32_t magic, uint32_t phase, double time and double v[]: the
 *                          Real/Float64 variables, indexed by value reference (0 .. FMU_N_REALS - 1)
 *   from the FMI version
 *     Phase                the phases of an instance, among them INSTANTIATED (= 0), STEP_MODE, TERMINATED
 *     Instance             State s; char *name; unsigned logMask (one bit per category); + the callbacks
 *     Status, STATUS_OK, STATUS_ERROR, STATUS_FATAL   the API's status type and values
 *     ANY                  the phases (bit per Phase) in which the instance can still be used at all
 *     FATAL_PHASES         the phases in which every call answers STATUS_FATAL (0u: none)
 *
 * and defines vlog() (below) after it.  Everything here is static (most of it static inline: a model
 * uses only part of it), so the library exports only the FMI functions of the API layer.
 *
 * The model implements these hooks (static functions defined after the include):
 *   void modelDefaults(State *s)                 start values; s is zeroed with magic and phase set
 *   double modelGetReal(const State *s, unsigned vr)        value of a Real variable (outputs computed)
 *   Status modelCheckReal(Instance *c, unsigned vr, double value, const char *fn)
 *                                                STATUS_OK if value may be stored in State.v[vr] now,
 *                                                else fail(c, "%s: ...", fn, ...)
 *   int modelStateValid(const State *s)          0 if deserialized bytes are no state of this model
 *                                                (only with CAN_GET_AND_SET_FMU_STATE)
 */
#ifndef FMU_COMMON_H
#define FMU_COMMON_H

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifndef MODEL_GUID
#error "MODEL_GUID must be defined (tools/build_c_fmus.py passes the guid/instantiationToken of modelDescription.xml)"
#endif
#ifndef CAN_GET_AND_SET_FMU_STATE
#error "the model must define CAN_GET_AND_SET_FMU_STATE (1 or 0, as canGetAndSetFMUstate in modelDescription.xml)"
#endif

#define BIT(p) (1u << (p))
#define ALL_CATEGORIES ((1u << N_CATEGORIES) - 1u)
#define FMU_N_REALS (sizeof(((State *)0)->v) / sizeof(double))

/* Hooks of the model (see above). */
static void modelDefaults(State *s);
static double modelGetReal(const State *s, unsigned vr);
static Status modelCheckReal(Instance *c, unsigned vr, double value, const char *fn);

/* ---- logging ------------------------------------------------------------------------------ */

/* Pass a message to the instance's logger if category cat is on; defined by the API layer. */
static void vlog(const Instance *c, Status status, int cat, const char *fmt, va_list ap);

__attribute__((format(printf, 4, 5))) static inline void logMsg(const Instance *c, Status status, int cat, const char *fmt,
                                                                ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, status, cat, fmt, ap);
    va_end(ap);
}

/* Log an event (status OK, category logEvents). */
__attribute__((format(printf, 2, 3))) static inline void logEvent(const Instance *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, STATUS_OK, LOG_EVENTS, fmt, ap);
    va_end(ap);
}

/* Log an error (category logStatusError) and return STATUS_ERROR. */
__attribute__((format(printf, 2, 3))) static inline Status fail(const Instance *c, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    vlog(c, STATUS_ERROR, LOG_ERROR, fmt, ap);
    va_end(ap);
    return STATUS_ERROR;
}

/* In a function returning Status: STATUS_ERROR for a NULL instance, STATUS_FATAL in FATAL_PHASES,
   and a logged STATUS_ERROR unless the instance is in one of the phases of mask (bit per Phase). */
#define REQUIRE(c, mask, fn)                                                                                    \
    do {                                                                                                        \
        if (!(c)) return STATUS_ERROR;                                                                          \
        if (FATAL_PHASES & BIT((c)->s.phase)) return STATUS_FATAL;                                              \
        if (!((mask) & BIT((c)->s.phase))) return fail((c), "%s: illegal call in phase %u", fn, (c)->s.phase); \
    } while (0)

/* fmiXSetDebugLogging: switch the given categories (none given: all of them) on or off. */
static inline Status setDebugLogging(Instance *c, int loggingOn, size_t nCategories, const char *const categories[],
                                     const char *fn) {
    REQUIRE(c, ANY, fn);
    if (nCategories == 0) {
        c->logMask = loggingOn ? ALL_CATEGORIES : 0u;
        return STATUS_OK;
    }
    for (size_t i = 0; i < nCategories; i++) {
        int k = 0;
        while (k < N_CATEGORIES && strcmp(categories[i], CATEGORY[k]) != 0) k++;
        if (k == N_CATEGORIES) return fail(c, "%s: unknown log category '%s'", fn, categories[i]);
        c->logMask = loggingOn ? c->logMask | (1u << k) : c->logMask & ~(1u << k);
    }
    return STATUS_OK;
}

/* ---- instances ---------------------------------------------------------------------------- */

/* The state at instantiation and after fmiXReset. */
static inline void resetState(State *s) {
    memset(s, 0, sizeof *s);
    s->magic = STATE_MAGIC;
    s->phase = INSTANTIATED;
    modelDefaults(s);
}

/* True unless token is the guid/instantiationToken this FMU was built with. */
static inline int wrongToken(const char *token) { return !token || strcmp(token, MODEL_GUID) != 0; }

/* A new instance: a copy of proto (callbacks, logging) with its own copy of the name and the start
   state; NULL if out of memory. */
static inline Instance *newInstance(const Instance *proto, const char *instanceName) {
    const char *name = instanceName ? instanceName : FMU_NAME;
    const size_t size = strlen(name) + 1;
    Instance *c = calloc(1, sizeof *c);
    if (!c) return NULL;
    *c = *proto;
    c->name = malloc(size);
    if (!c->name) {
        free(c);
        return NULL;
    }
    memcpy(c->name, name, size);
    resetState(&c->s);
    return c;
}

static inline void freeInstance(Instance *c) {
    if (!c) return;
    free(c->name);
    free(c);
}

static inline Status resetInstance(Instance *c, const char *fn) {
    REQUIRE(c, ANY, fn);
    resetState(&c->s);
    logEvent(c, "reset");
    return STATUS_OK;
}

#ifndef FMU_LOG_TERMINATED /* the model may log fmiXTerminate differently, or not at all */
#define FMU_LOG_TERMINATED(c) logEvent((c), "terminated at t=%g", (c)->s.time)
#endif

/* A change of phase allowed from the phases `from`, e.g. fmiXEnterInitializationMode. */
static inline Status enterPhase(Instance *c, unsigned from, Phase to, const char *fn) {
    REQUIRE(c, from, fn);
    c->s.phase = to;
    return STATUS_OK;
}

static inline Status terminateInstance(Instance *c, unsigned phases, const char *fn) {
    const Status status = enterPhase(c, phases, TERMINATED, fn);
    if (status == STATUS_OK) FMU_LOG_TERMINATED(c);
    return status;
}

/* ---- variables ---------------------------------------------------------------------------- */

static inline Status unknownVariable(const Instance *c, unsigned vr, const char *fn) {
    return fail(c, "%s: unknown value reference %u", fn, vr);
}

/* fmiXGet<Type> for a type the model has no variables of: only empty requests are valid. */
static inline Status noVariables(Instance *c, const unsigned vr[], size_t nvr, const char *fn) {
    REQUIRE(c, ANY, fn);
    return nvr == 0 ? STATUS_OK : unknownVariable(c, vr[0], fn);
}

/* fmi2GetReal / fmi3GetFloat64 (nValues: the FMI 3 array length; FMI 2 passes nvr). */
static inline Status getReals(Instance *c, const unsigned vr[], size_t nvr, double value[], size_t nValues,
                              const char *fn) {
    REQUIRE(c, ANY, fn);
    if (nValues != nvr) return fail(c, "%s: nValues (%zu) != nValueReferences (%zu)", fn, nValues, nvr);
    for (size_t i = 0; i < nvr; i++) {
        if (vr[i] >= FMU_N_REALS) return unknownVariable(c, vr[i], fn);
        value[i] = modelGetReal(&c->s, vr[i]);
    }
    return STATUS_OK;
}

/* fmi2SetReal / fmi3SetFloat64: each value is checked by the model, then stored in State.v. */
static inline Status setReals(Instance *c, unsigned phases, const unsigned vr[], size_t nvr, const double value[],
                              size_t nValues, const char *fn) {
    REQUIRE(c, phases, fn);
    if (nValues != nvr) return fail(c, "%s: nValues (%zu) != nValueReferences (%zu)", fn, nValues, nvr);
    for (size_t i = 0; i < nvr; i++) {
        Status status;
        if (vr[i] >= FMU_N_REALS) return unknownVariable(c, vr[i], fn);
        status = modelCheckReal(c, vr[i], value[i], fn);
        if (status != STATUS_OK) return status;
        c->s.v[vr[i]] = value[i];
    }
    return STATUS_OK;
}

/* ---- FMU state: snapshots of State (malloc'ed copies) ------------------------------------- */

#if CAN_GET_AND_SET_FMU_STATE

static int modelStateValid(const State *s);

static inline Status getState(Instance *c, unsigned phases, void **FMUstate, const char *fn) {
    REQUIRE(c, phases, fn);
    if (!*FMUstate && !(*FMUstate = malloc(sizeof(State)))) return fail(c, "%s: out of memory", fn);
    memcpy(*FMUstate, &c->s, sizeof(State));
    return STATUS_OK;
}

static inline Status setState(Instance *c, unsigned phases, const void *FMUstate, const char *fn) {
    REQUIRE(c, phases, fn);
    if (!FMUstate || ((const State *)FMUstate)->magic != STATE_MAGIC) return fail(c, "%s: invalid FMU state", fn);
    memcpy(&c->s, FMUstate, sizeof(State));
    return STATUS_OK;
}

static inline Status freeState(const Instance *c, void **FMUstate) {
    if (!c) return STATUS_ERROR;
    if (FMUstate) {
        free(*FMUstate);
        *FMUstate = NULL;
    }
    return STATUS_OK;
}

static inline Status stateSize(Instance *c, size_t *size, const char *fn) {
    REQUIRE(c, ANY, fn);
    *size = sizeof(State);
    return STATUS_OK;
}

static inline Status serializeState(Instance *c, const void *FMUstate, void *bytes, size_t size, const char *fn) {
    REQUIRE(c, ANY, fn);
    if (!FMUstate || size < sizeof(State)) return fail(c, "%s: invalid state or buffer too small", fn);
    memcpy(bytes, FMUstate, sizeof(State));
    return STATUS_OK;
}

static inline Status deserializeState(Instance *c, const void *bytes, size_t size, void **FMUstate, const char *fn) {
    State s;
    REQUIRE(c, ANY, fn);
    if (size != sizeof(State)) return fail(c, "%s: expected %zu bytes, got %zu", fn, sizeof(State), size);
    memcpy(&s, bytes, sizeof s);
    if (s.magic != STATE_MAGIC || !modelStateValid(&s)) return fail(c, "%s: not a %s state", fn, FMU_NAME);
    if (!*FMUstate && !(*FMUstate = malloc(sizeof(State)))) return fail(c, "%s: out of memory", fn);
    memcpy(*FMUstate, &s, sizeof s);
    return STATUS_OK;
}

/* The six FMU-state functions of the API, named as the FMI version spells them (Byte: its byte
   type; getSetPhases: where fmiXGet/SetFMUState are allowed).  The instance and state types of
   FMI 2 and 3 are both void *. */
#define FMU_STATE_FUNCTIONS(Byte, getSetPhases, GET, SET, FREE, SIZE, SERIALIZE, DESERIALIZE)                          \
    Status GET(void *inst, void **FMUstate) { return getState(inst, getSetPhases, FMUstate, #GET); }                   \
    Status SET(void *inst, void *FMUstate) { return setState(inst, getSetPhases, FMUstate, #SET); }                    \
    Status FREE(void *inst, void **FMUstate) { return freeState(inst, FMUstate); }                                     \
    Status SIZE(void *inst, void *FMUstate, size_t *size) {                                                            \
        (void)FMUstate;                                                                                                \
        return stateSize(inst, size, #SIZE);                                                                           \
    }                                                                                                                  \
    Status SERIALIZE(void *inst, void *FMUstate, Byte bytes[], size_t size) {                                          \
        return serializeState(inst, FMUstate, bytes, size, #SERIALIZE);                                                \
    }                                                                                                                  \
    Status DESERIALIZE(void *inst, const Byte bytes[], size_t size, void **FMUstate) {                                 \
        return deserializeState(inst, bytes, size, FMUstate, #DESERIALIZE);                                            \
    }

#endif /* CAN_GET_AND_SET_FMU_STATE */

/* ---- co-simulation ------------------------------------------------------------------------ */

/* The checks of fmiXDoStep before the model steps: step mode, h > 0, t = the FMU's time. */
static inline Status checkStep(Instance *c, double t, double h, const char *fn) {
    REQUIRE(c, BIT(STEP_MODE), fn);
    if (!(h > 0.0)) return fail(c, "%s: step size must be > 0 (got %g)", fn, h);
    if (fabs(t - c->s.time) > 1e-9 * fmax(1.0, fabs(t)))
        return fail(c, "%s: communication point %.17g does not match the FMU time %.17g", fn, t, c->s.time);
    return STATUS_OK;
}

/* Every function of the API the model does not support logs and returns STATUS_ERROR. */
static inline Status unsupported(Instance *c, const char *fn) {
    REQUIRE(c, ANY, fn);
    return fail(c, "%s is not supported", fn);
}

/* Define the API function FN, whose arguments after the instance are ..., as not supported (use
   between "#pragma GCC diagnostic ignored -Wunused-parameter" push/pop). */
#define UNSUPPORTED(FN, ...) \
    Status FN(void *inst, __VA_ARGS__) { return unsupported(inst, #FN); }
#define UNSUPPORTED0(FN) \
    Status FN(void *inst) { return unsupported(inst, #FN); }

#endif /* FMU_COMMON_H */
