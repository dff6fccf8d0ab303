/*
 * Airship.fmu: a minimal airship for coupling tests of Tether.fmu (FMI 2.0 Co-Simulation).
 *
 * A point mass m (the airship, neutrally buoyant: buoyancy cancels its own weight) held on
 * station by a PD controller, loaded by the tether's force on it (input force.*), by
 * aerodynamic drag of the hull in the wind (input wind.*) and by a constant disturbance force
 * (parameters disturbance.*):
 *
 *     m a = F_tether + F_control + F_drag + F_disturbance
 *     F_control     = -m omega^2 (p - p_station) - 2 zeta omega m v + (0, 0, feedforward_fz)
 *     F_drag        = 1/2 rho CdA |w - v| (w - v)
 *
 * The static gain is therefore 1 / (m omega^2): a constant force F moves the airship by
 * F / (m omega^2) from its station.
 *
 * fmi2DoStep integrates with classical RK4 in equal substeps no longer than
 * solver.max_substep, holding the inputs constant over the step. The integrated state also
 * carries the work each force does on the airship, so that kinetic energy and work can be
 * checked against each other. The acceleration (and the control and drag forces) are outputs
 * computed from the current state and the current inputs: ax depends directly on force.fx and
 * the wind, which ModelStructure declares, so a master may iterate the algebraic loop with the
 * tether at one communication point.
 *
 * All variables are Reals; value references are indices into one table (VARS below), which
 * must agree with modelDescription.xml beside this file (a test checks names, causalities,
 * variabilities and start values against each other).
 */

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

#define GUID "{5a1c0e7e-2b9d-4c38-9e61-a17c0d3f7b42}"
#define MODEL_IDENTIFIER "airship"

/* ---------------------------------------------------------------------------------------- */
/* Variables                                                                                 */

enum {
    FX, FY, FZ,                /* inputs: force of the tether on the airship */
    WX, WY, WZ,                /* inputs: wind (air velocity) at the hull */
    X, Y, Z, VX, VY, VZ, AX, AY, AZ,
    CFX, CFY, CFZ,             /* control force */
    DFX, DFY, DFZ,             /* hull drag */
    W_TETHER, W_CONTROL, W_DRAG, W_DIST,
    MASS, SX, SY, SZ, OMEGA, ZETA, FF_Z, DISTX, DISTY, DISTZ, CDA, RHO,
    X0, Y0, Z0, VX0, VY0, VZ0, MAX_SUBSTEP,
    NVARS
};

typedef enum { INPUT, OUTPUT, PARAMETER } Causality;
typedef enum { CONTINUOUS, FIXED, TUNABLE } Variability;

typedef struct {
    const char *name;
    Causality causality;
    Variability variability;
    double start, min, max;
} VarInfo;

#define INF HUGE_VAL
static const VarInfo VARS[NVARS] = {
    [FX] = {"force.fx", INPUT, CONTINUOUS, 0, -INF, INF},
    [FY] = {"force.fy", INPUT, CONTINUOUS, 0, -INF, INF},
    [FZ] = {"force.fz", INPUT, CONTINUOUS, 0, -INF, INF},
    [WX] = {"wind.vx", INPUT, CONTINUOUS, 0, -INF, INF},
    [WY] = {"wind.vy", INPUT, CONTINUOUS, 0, -INF, INF},
    [WZ] = {"wind.vz", INPUT, CONTINUOUS, 0, -INF, INF},
    [X] = {"x", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [Y] = {"y", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [Z] = {"z", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [VX] = {"vx", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [VY] = {"vy", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [VZ] = {"vz", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [AX] = {"ax", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [AY] = {"ay", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [AZ] = {"az", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [CFX] = {"control.fx", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [CFY] = {"control.fy", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [CFZ] = {"control.fz", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [DFX] = {"drag.fx", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [DFY] = {"drag.fy", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [DFZ] = {"drag.fz", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [W_TETHER] = {"work.tether", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [W_CONTROL] = {"work.control", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [W_DRAG] = {"work.drag", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [W_DIST] = {"work.disturbance", OUTPUT, CONTINUOUS, 0, -INF, INF},
    [MASS] = {"mass", PARAMETER, FIXED, 2000, 1e-6, 1e12},
    [SX] = {"station.x", PARAMETER, TUNABLE, 0, -1e9, 1e9},
    [SY] = {"station.y", PARAMETER, TUNABLE, 0, -1e9, 1e9},
    [SZ] = {"station.z", PARAMETER, TUNABLE, 3000, -1e9, 1e9},
    [OMEGA] = {"control.omega", PARAMETER, TUNABLE, 0.1, 0, 100},
    [ZETA] = {"control.zeta", PARAMETER, TUNABLE, 0.7, 0, 100},
    [FF_Z] = {"control.feedforward_fz", PARAMETER, TUNABLE, 0, -1e12, 1e12},
    [DISTX] = {"disturbance.fx", PARAMETER, TUNABLE, 0, -1e12, 1e12},
    [DISTY] = {"disturbance.fy", PARAMETER, TUNABLE, 0, -1e12, 1e12},
    [DISTZ] = {"disturbance.fz", PARAMETER, TUNABLE, 0, -1e12, 1e12},
    [CDA] = {"hull.cd_area", PARAMETER, TUNABLE, 5, 0, 1e6},
    [RHO] = {"air.density", PARAMETER, TUNABLE, 0.909, 0, 100},
    [X0] = {"initial.x", PARAMETER, FIXED, 0, -1e9, 1e9},
    [Y0] = {"initial.y", PARAMETER, FIXED, 0, -1e9, 1e9},
    [Z0] = {"initial.z", PARAMETER, FIXED, 3000, -1e9, 1e9},
    [VX0] = {"initial.vx", PARAMETER, FIXED, 0, -1e6, 1e6},
    [VY0] = {"initial.vy", PARAMETER, FIXED, 0, -1e6, 1e6},
    [VZ0] = {"initial.vz", PARAMETER, FIXED, 0, -1e6, 1e6},
    [MAX_SUBSTEP] = {"solver.max_substep", PARAMETER, FIXED, 0.005, 1e-6, 1},
};

/* ---------------------------------------------------------------------------------------- */
/* State machine (FMI 2.0 section 4.2.4)                                                     */

typedef enum {
    Instantiated = 1 << 0,
    InitializationMode = 1 << 1,
    StepComplete = 1 << 2,
    StepInProgress = 1 << 3,
    StepFailed = 1 << 4,
    StepCanceled = 1 << 5,
    Terminated = 1 << 6,
    Error = 1 << 7,
    Fatal = 1 << 8
} State;

#define MASK_SET_DEBUG_LOGGING (Instantiated | InitializationMode | StepComplete | StepInProgress | \
                                StepFailed | StepCanceled | Terminated | Error)
#define MASK_FREE (Instantiated | InitializationMode | StepComplete | StepFailed | StepCanceled | \
                   Terminated | Error)
#define MASK_SETUP (Instantiated)
#define MASK_ENTER_INIT (Instantiated)
#define MASK_EXIT_INIT (InitializationMode)
#define MASK_TERMINATE (StepComplete | StepFailed)
#define MASK_RESET MASK_FREE
#define MASK_GET (InitializationMode | StepComplete | StepFailed | StepCanceled | Terminated | Error)
#define MASK_SET (Instantiated | InitializationMode | StepComplete)
#define MASK_FMU_STATE MASK_FREE
#define MASK_DO_STEP (StepComplete)
#define MASK_STATUS (StepComplete | StepInProgress | StepFailed | Terminated)

/* Everything that determines the future of an instance: what an FMU state saves. */
typedef struct {
    State state;
    double time, start_time, stop_time;
    int stop_time_defined;
    double r[NVARS];  /* inputs, parameters and the integrated state (p, v, work) */
} Model;

typedef struct {
    Model m;
    char *name;
    fmi2CallbackFunctions cb;
    int logging_on;
    int log_events, log_errors;
} Instance;

#define SNAPSHOT_MAGIC 0x41697253u /* "AirS" */
typedef struct {
    unsigned magic;
    Model m;
} Snapshot;

/* ---------------------------------------------------------------------------------------- */
/* Logging                                                                                   */

static void logv(Instance *in, fmi2Status status, const char *category, const char *fmt,
                 va_list ap) {
    char msg[1024], esc[2048];
    size_t j = 0;
    if (!in || !in->cb.logger) return;
    if (status == fmi2OK || status == fmi2Warning) {
        if (!in->logging_on || !in->log_events) return;
    } else if (!in->log_errors) {
        return;
    }
    vsnprintf(msg, sizeof msg, fmt, ap);
    /* the logger takes a format string: protect any '%' in the message */
    for (size_t i = 0; msg[i] && j + 2 < sizeof esc; i++) {
        if (msg[i] == '%') esc[j++] = '%';
        esc[j++] = msg[i];
    }
    esc[j] = '\0';
    in->cb.logger(in->cb.componentEnvironment, in->name, status, category, esc);
}

static void log_event(Instance *in, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    logv(in, fmi2OK, "logEvents", fmt, ap);
    va_end(ap);
}

/* Logs an error, moves the instance to the Error state, returns fmi2Error. */
static fmi2Status fail(Instance *in, const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    logv(in, fmi2Error, "logStatusError", fmt, ap);
    va_end(ap);
    in->m.state = Error;
    return fmi2Error;
}

static const char *state_name(State s) {
    switch (s) {
    case Instantiated: return "Instantiated";
    case InitializationMode: return "InitializationMode";
    case StepComplete: return "StepComplete";
    case StepInProgress: return "StepInProgress";
    case StepFailed: return "StepFailed";
    case StepCanceled: return "StepCanceled";
    case Terminated: return "Terminated";
    case Error: return "Error";
    case Fatal: return "Fatal";
    }
    return "?";
}

/* NULL-safe check of the calling sequence; on refusal logs and returns nonzero. */
static int refused(Instance *in, const char *function, unsigned mask) {
    if (!in) return 1;
    if (in->m.state & mask) return 0;
    fail(in, "%s: not allowed in state %s", function, state_name(in->m.state));
    return 1;
}

#define CHECK(function, mask)                                                                   \
    Instance *in = (Instance *)c;                                                               \
    if (!in) return fmi2Error;                                                                  \
    if (refused(in, function, mask)) return fmi2Error

/* ---------------------------------------------------------------------------------------- */
/* Physics                                                                                   */

typedef struct { double p[3], v[3], w[4]; } Motion;

typedef struct {
    double f_tether[3], f_control[3], f_drag[3], f_dist[3], a[3];
} Forces;

static void forces(const double *r, const double p[3], const double v[3], Forces *f) {
    const double m = r[MASS], om = r[OMEGA], ze = r[ZETA];
    const double kp = m * om * om, kd = 2.0 * ze * om * m;
    const double station[3] = {r[SX], r[SY], r[SZ]};
    double rel[3], speed = 0.0;
    for (int i = 0; i < 3; i++) {
        rel[i] = r[WX + i] - v[i];
        speed += rel[i] * rel[i];
    }
    speed = sqrt(speed);
    for (int i = 0; i < 3; i++) {
        f->f_tether[i] = r[FX + i];
        f->f_control[i] = -kp * (p[i] - station[i]) - kd * v[i] + (i == 2 ? r[FF_Z] : 0.0);
        f->f_drag[i] = 0.5 * r[RHO] * r[CDA] * speed * rel[i];
        f->f_dist[i] = r[DISTX + i];
        f->a[i] = (f->f_tether[i] + f->f_control[i] + f->f_drag[i] + f->f_dist[i]) / m;
    }
}

static double dot(const double a[3], const double b[3]) {
    return a[0] * b[0] + a[1] * b[1] + a[2] * b[2];
}

static void derivative(const double *r, const Motion *y, Motion *dy) {
    Forces f;
    forces(r, y->p, y->v, &f);
    for (int i = 0; i < 3; i++) {
        dy->p[i] = y->v[i];
        dy->v[i] = f.a[i];
    }
    dy->w[0] = dot(f.f_tether, y->v);
    dy->w[1] = dot(f.f_control, y->v);
    dy->w[2] = dot(f.f_drag, y->v);
    dy->w[3] = dot(f.f_dist, y->v);
}

static void axpy(Motion *out, const Motion *y, double h, const Motion *dy) {
    const double *a = (const double *)y, *d = (const double *)dy;
    double *o = (double *)out;
    for (size_t i = 0; i < sizeof(Motion) / sizeof(double); i++) o[i] = a[i] + h * d[i];
}

static void load(const double *r, Motion *y) {
    for (int i = 0; i < 3; i++) {
        y->p[i] = r[X + i];
        y->v[i] = r[VX + i];
    }
    for (int i = 0; i < 4; i++) y->w[i] = r[W_TETHER + i];
}

static void store(double *r, const Motion *y) {
    for (int i = 0; i < 3; i++) {
        r[X + i] = y->p[i];
        r[VX + i] = y->v[i];
    }
    for (int i = 0; i < 4; i++) r[W_TETHER + i] = y->w[i];
}

/* RK4 over [t, t + h] in n equal substeps, inputs held. */
static void integrate(double *r, double h) {
    const int n = (int)ceil(h / r[MAX_SUBSTEP] - 1e-9);
    const double dt = h / (n < 1 ? 1 : n);
    Motion y, k1, k2, k3, k4, tmp;
    load(r, &y);
    for (int s = 0; s < (n < 1 ? 1 : n); s++) {
        derivative(r, &y, &k1);
        axpy(&tmp, &y, 0.5 * dt, &k1);
        derivative(r, &tmp, &k2);
        axpy(&tmp, &y, 0.5 * dt, &k2);
        derivative(r, &tmp, &k3);
        axpy(&tmp, &y, dt, &k3);
        derivative(r, &tmp, &k4);
        double *yy = (double *)&y;
        const double *a = (double *)&k1, *b = (double *)&k2, *cc = (double *)&k3, *d = (double *)&k4;
        for (size_t i = 0; i < sizeof(Motion) / sizeof(double); i++)
            yy[i] += dt / 6.0 * (a[i] + 2.0 * b[i] + 2.0 * cc[i] + d[i]);
    }
    store(r, &y);
}

/* The state at initialization: position and velocity from the initial.* parameters. */
static void initial_state(double *r) {
    for (int i = 0; i < 3; i++) {
        r[X + i] = r[X0 + i];
        r[VX + i] = r[VX0 + i];
    }
    for (int i = 0; i < 4; i++) r[W_TETHER + i] = 0.0;
}

/* The value of any variable: outputs that depend on the inputs are computed here. */
static double value_of(const double *r, int vr) {
    if (vr >= AX && vr <= DFZ) {
        Forces f;
        const double p[3] = {r[X], r[Y], r[Z]}, v[3] = {r[VX], r[VY], r[VZ]};
        forces(r, p, v, &f);
        if (vr <= AZ) return f.a[vr - AX];
        if (vr <= CFZ) return f.f_control[vr - CFX];
        return f.f_drag[vr - DFX];
    }
    return r[vr];
}

static void defaults(Model *m) {
    memset(m, 0, sizeof *m);
    m->state = Instantiated;
    for (int i = 0; i < NVARS; i++) m->r[i] = VARS[i].start;
    initial_state(m->r);
}

/* ---------------------------------------------------------------------------------------- */
/* Common functions                                                                          */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }

const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component c, fmi2Boolean loggingOn, size_t nCategories,
                               const fmi2String categories[]) {
    CHECK("fmi2SetDebugLogging", MASK_SET_DEBUG_LOGGING);
    if (nCategories > 0 && !categories)
        return fail(in, "fmi2SetDebugLogging: categories is NULL with nCategories = %zu", nCategories);
    in->logging_on = loggingOn ? 1 : 0;
    if (nCategories == 0) {
        in->log_events = in->log_errors = 1;
        return fmi2OK;
    }
    in->log_events = in->log_errors = 0;
    for (size_t i = 0; i < nCategories; i++) {
        const char *cat = categories[i];
        if (!cat) return fail(in, "fmi2SetDebugLogging: category %zu is NULL", i);
        if (!strcmp(cat, "logEvents")) in->log_events = 1;
        else if (!strcmp(cat, "logStatusError")) in->log_errors = 1;
        else if (!strcmp(cat, "logAll")) in->log_events = in->log_errors = 1;
        else return fail(in, "fmi2SetDebugLogging: unknown log category \"%s\"", cat);
    }
    return fmi2OK;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation,
                              const fmi2CallbackFunctions *functions, fmi2Boolean visible,
                              fmi2Boolean loggingOn) {
    (void)fmuResourceLocation;
    (void)visible;
    Instance tmp;
    memset(&tmp, 0, sizeof tmp);
    if (functions) tmp.cb = *functions;
    tmp.name = (char *)(instanceName ? instanceName : "airship");
    tmp.log_errors = 1;
    if (!instanceName || !*instanceName) {
        fail(&tmp, "fmi2Instantiate: instanceName must be a non-empty string");
        return NULL;
    }
    if (fmuType != fmi2CoSimulation) {
        fail(&tmp, "fmi2Instantiate: only Co-Simulation (fmuType = fmi2CoSimulation) is supported");
        return NULL;
    }
    if (!fmuGUID || strcmp(fmuGUID, GUID) != 0) {
        fail(&tmp, "fmi2Instantiate: GUID %s does not match this FMU's %s",
             fmuGUID ? fmuGUID : "(null)", GUID);
        return NULL;
    }
    Instance *in = calloc(1, sizeof *in);
    if (!in) return NULL;
    in->name = malloc(strlen(instanceName) + 1);
    if (!in->name) {
        free(in);
        return NULL;
    }
    strcpy(in->name, instanceName);
    in->cb = tmp.cb;
    in->logging_on = loggingOn ? 1 : 0;
    in->log_events = in->log_errors = 1;
    defaults(&in->m);
    log_event(in, "fmi2Instantiate: instance created");
    return in;
}

void fmi2FreeInstance(fmi2Component c) {
    Instance *in = (Instance *)c;
    if (!in || refused(in, "fmi2FreeInstance", MASK_FREE)) return;
    free(in->name);
    free(in);
}

fmi2Status fmi2SetupExperiment(fmi2Component c, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    CHECK("fmi2SetupExperiment", MASK_SETUP);
    if (!isfinite(startTime)) return fail(in, "fmi2SetupExperiment: startTime = %g must be finite", startTime);
    if (stopTimeDefined && !(stopTime >= startTime))
        return fail(in, "fmi2SetupExperiment: stopTime = %g must be >= startTime = %g", stopTime, startTime);
    if (toleranceDefined)
        log_event(in, "fmi2SetupExperiment: tolerance %g not used (fixed RK4 substeps)", tolerance);
    in->m.start_time = in->m.time = startTime;
    in->m.stop_time_defined = stopTimeDefined && isfinite(stopTime);
    in->m.stop_time = stopTime;
    return fmi2OK;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component c) {
    CHECK("fmi2EnterInitializationMode", MASK_ENTER_INIT);
    in->m.state = InitializationMode;
    return fmi2OK;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component c) {
    CHECK("fmi2ExitInitializationMode", MASK_EXIT_INIT);
    initial_state(in->m.r);
    in->m.time = in->m.start_time;
    in->m.state = StepComplete;
    log_event(in, "fmi2ExitInitializationMode: mass %g kg at (%g, %g, %g) m, station (%g, %g, %g) m",
              in->m.r[MASS], in->m.r[X], in->m.r[Y], in->m.r[Z], in->m.r[SX], in->m.r[SY], in->m.r[SZ]);
    return fmi2OK;
}

fmi2Status fmi2Terminate(fmi2Component c) {
    CHECK("fmi2Terminate", MASK_TERMINATE);
    in->m.state = Terminated;
    return fmi2OK;
}

fmi2Status fmi2Reset(fmi2Component c) {
    CHECK("fmi2Reset", MASK_RESET);
    defaults(&in->m);
    return fmi2OK;
}

/* ---------------------------------------------------------------------------------------- */
/* Getting and setting values                                                                */

static int unknown_vr(Instance *in, const char *function, fmi2ValueReference vr) {
    if (vr < NVARS) return 0;
    fail(in, "%s: unknown value reference %u", function, vr);
    return 1;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Real value[]) {
    CHECK("fmi2GetReal", MASK_GET);
    if (nvr > 0 && (!vr || !value)) return fail(in, "fmi2GetReal: NULL array with nvr = %zu", nvr);
    for (size_t i = 0; i < nvr; i++)
        if (unknown_vr(in, "fmi2GetReal", vr[i])) return fmi2Error;
    for (size_t i = 0; i < nvr; i++) value[i] = value_of(in->m.r, (int)vr[i]);
    return fmi2OK;
}

/* May variable v be set in the current state? (FMI 2.0 section 4.2.4: inputs always; tunable
 * parameters also after initialization; fixed ones only before fmi2ExitInitializationMode;
 * outputs never.) */
static const char *not_settable(const Instance *in, int v) {
    const int before_init = in->m.state & (Instantiated | InitializationMode);
    switch (VARS[v].causality) {
    case INPUT: return NULL;
    case OUTPUT: return "it is an output, computed by the FMU";
    case PARAMETER:
        if (VARS[v].variability == TUNABLE || before_init) return NULL;
        return "it is a fixed parameter, settable only before fmi2ExitInitializationMode";
    }
    return "?";
}

fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Real value[]) {
    CHECK("fmi2SetReal", MASK_SET);
    if (nvr > 0 && (!vr || !value)) return fail(in, "fmi2SetReal: NULL array with nvr = %zu", nvr);
    /* all values are checked before any takes effect */
    for (size_t i = 0; i < nvr; i++) {
        if (unknown_vr(in, "fmi2SetReal", vr[i])) return fmi2Error;
        const VarInfo *info = &VARS[vr[i]];
        const char *why = not_settable(in, (int)vr[i]);
        if (why) return fail(in, "fmi2SetReal: cannot set %s: %s", info->name, why);
        const double x = value[i];
        if (!isfinite(x) || x < info->min || x > info->max) {
            if (info->causality == INPUT)
                return fail(in, "fmi2SetReal: %s = %g refused: inputs must be finite", info->name, x);
            return fail(in, "fmi2SetReal: %s = %g is out of range [%g, %g]", info->name, x, info->min,
                        info->max);
        }
    }
    for (size_t i = 0; i < nvr; i++) in->m.r[vr[i]] = value[i];
    if (in->m.state & (Instantiated | InitializationMode)) initial_state(in->m.r);
    return fmi2OK;
}

static fmi2Status no_variables(Instance *in, const char *function, const fmi2ValueReference vr[],
                               size_t nvr) {
    /* this FMU has no Integer, Boolean or String variables */
    if (nvr == 0) return fmi2OK;
    if (!vr) return fail(in, "%s: NULL array with nvr = %zu", function, nvr);
    return fail(in, "%s: unknown value reference %u (this FMU has only Real variables)", function, vr[0]);
}

fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Integer value[]) {
    CHECK("fmi2GetInteger", MASK_GET);
    (void)value;
    return no_variables(in, "fmi2GetInteger", vr, nvr);
}

fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2Boolean value[]) {
    CHECK("fmi2GetBoolean", MASK_GET);
    (void)value;
    return no_variables(in, "fmi2GetBoolean", vr, nvr);
}

fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, fmi2String value[]) {
    CHECK("fmi2GetString", MASK_GET);
    (void)value;
    return no_variables(in, "fmi2GetString", vr, nvr);
}

fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Integer value[]) {
    CHECK("fmi2SetInteger", MASK_SET);
    (void)value;
    return no_variables(in, "fmi2SetInteger", vr, nvr);
}

fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2Boolean value[]) {
    CHECK("fmi2SetBoolean", MASK_SET);
    (void)value;
    return no_variables(in, "fmi2SetBoolean", vr, nvr);
}

fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t nvr, const fmi2String value[]) {
    CHECK("fmi2SetString", MASK_SET);
    (void)value;
    return no_variables(in, "fmi2SetString", vr, nvr);
}

/* ---------------------------------------------------------------------------------------- */
/* FMU state: the Model struct holds no pointers, so a copy is the whole state                */

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK("fmi2GetFMUstate", MASK_FMU_STATE);
    if (!FMUstate) return fail(in, "fmi2GetFMUstate: FMUstate is NULL");
    Snapshot *s = *FMUstate ? (Snapshot *)*FMUstate : malloc(sizeof *s);
    if (!s) return fail(in, "fmi2GetFMUstate: out of memory");
    s->magic = SNAPSHOT_MAGIC;
    s->m = in->m;
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate FMUstate) {
    CHECK("fmi2SetFMUstate", MASK_FMU_STATE);
    const Snapshot *s = (const Snapshot *)FMUstate;
    if (!s || s->magic != SNAPSHOT_MAGIC) return fail(in, "fmi2SetFMUstate: not a state of this FMU");
    in->m = s->m;
    return fmi2OK;
}

fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *FMUstate) {
    CHECK("fmi2FreeFMUstate", MASK_FMU_STATE);
    if (!FMUstate) return fail(in, "fmi2FreeFMUstate: FMUstate is NULL");
    free(*FMUstate);
    *FMUstate = NULL;
    return fmi2OK;
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate FMUstate, size_t *size) {
    CHECK("fmi2SerializedFMUstateSize", MASK_FMU_STATE);
    (void)FMUstate;
    if (!size) return fail(in, "fmi2SerializedFMUstateSize: size is NULL");
    *size = sizeof(Snapshot);
    return fmi2OK;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate FMUstate, fmi2Byte serializedState[],
                                 size_t size) {
    CHECK("fmi2SerializeFMUstate", MASK_FMU_STATE);
    const Snapshot *s = (const Snapshot *)FMUstate;
    if (!s || s->magic != SNAPSHOT_MAGIC) return fail(in, "fmi2SerializeFMUstate: not a state of this FMU");
    if (!serializedState || size < sizeof *s)
        return fail(in, "fmi2SerializeFMUstate: buffer of %zu bytes, %zu needed", size, sizeof *s);
    memcpy(serializedState, s, sizeof *s);
    return fmi2OK;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serializedState[], size_t size,
                                   fmi2FMUstate *FMUstate) {
    CHECK("fmi2DeSerializeFMUstate", MASK_FMU_STATE);
    Snapshot tmp;
    if (!serializedState || !FMUstate || size != sizeof tmp)
        return fail(in, "fmi2DeSerializeFMUstate: expected %zu bytes, got %zu", sizeof tmp, size);
    memcpy(&tmp, serializedState, sizeof tmp);
    if (tmp.magic != SNAPSHOT_MAGIC) return fail(in, "fmi2DeSerializeFMUstate: not a state of this FMU");
    Snapshot *s = *FMUstate ? (Snapshot *)*FMUstate : malloc(sizeof *s);
    if (!s) return fail(in, "fmi2DeSerializeFMUstate: out of memory");
    *s = tmp;
    *FMUstate = s;
    return fmi2OK;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown_ref[],
                                        size_t nUnknown, const fmi2ValueReference vKnown_ref[],
                                        size_t nKnown, const fmi2Real dvKnown[], fmi2Real dvUnknown[]) {
    CHECK("fmi2GetDirectionalDerivative", MASK_GET);
    (void)vUnknown_ref; (void)nUnknown; (void)vKnown_ref; (void)nKnown; (void)dvKnown; (void)dvUnknown;
    return fail(in, "fmi2GetDirectionalDerivative: not supported (providesDirectionalDerivative=false)");
}

/* ---------------------------------------------------------------------------------------- */
/* Co-Simulation                                                                             */

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    CHECK("fmi2SetRealInputDerivatives", MASK_SET);
    (void)vr; (void)nvr; (void)order; (void)value;
    return fail(in, "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs=false)");
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t nvr,
                                        const fmi2Integer order[], fmi2Real value[]) {
    CHECK("fmi2GetRealOutputDerivatives", StepComplete | StepFailed | StepCanceled | Terminated | Error);
    (void)vr; (void)nvr; (void)order; (void)value;
    return fail(in, "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder=0)");
}

fmi2Status fmi2DoStep(fmi2Component c, fmi2Real currentCommunicationPoint,
                      fmi2Real communicationStepSize, fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    CHECK("fmi2DoStep", MASK_DO_STEP);
    (void)noSetFMUStatePriorToCurrentPoint;
    const double t = currentCommunicationPoint, h = communicationStepSize, now = in->m.time;
    if (!(h > 0.0) || !isfinite(h))
        return fail(in, "fmi2DoStep: communicationStepSize = %g must be positive and finite", h);
    if (!isfinite(t) || fabs(t - now) > 1e-9 * fmax(1.0, fabs(now)))
        return fail(in, "fmi2DoStep: currentCommunicationPoint = %.17g s does not match the FMU's time %.17g s",
                    t, now);
    if (in->m.stop_time_defined && t + h > in->m.stop_time + 1e-9 * fmax(1.0, fabs(in->m.stop_time)))
        return fail(in, "fmi2DoStep: t + h = %.17g s is past stopTime = %.17g s", t + h, in->m.stop_time);
    if (h / in->m.r[MAX_SUBSTEP] > 1e8)
        return fail(in, "fmi2DoStep: communicationStepSize = %g s would take more than 1e8 substeps of "
                    "solver.max_substep = %g s", h, in->m.r[MAX_SUBSTEP]);
    integrate(in->m.r, h);
    in->m.time = t + h;
    return fmi2OK;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    CHECK("fmi2CancelStep", StepInProgress);
    return fail(in, "fmi2CancelStep: no asynchronous step to cancel");
}

/* Status queries: fmi2Discard for a kind this FMU does not provide (FMI 2.0 section 4.2.3). */
fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    CHECK("fmi2GetStatus", MASK_STATUS);
    (void)s; (void)value;
    return fmi2Discard; /* fmi2DoStepStatus: steps are never pending */
}

fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    CHECK("fmi2GetRealStatus", MASK_STATUS);
    if (s != fmi2LastSuccessfulTime) return fmi2Discard;
    if (!value) return fail(in, "fmi2GetRealStatus: value is NULL");
    *value = in->m.time;
    return fmi2OK;
}

fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    CHECK("fmi2GetIntegerStatus", MASK_STATUS);
    (void)s; (void)value;
    return fmi2Discard;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    CHECK("fmi2GetBooleanStatus", MASK_STATUS);
    if (s != fmi2Terminated) return fmi2Discard;
    if (!value) return fail(in, "fmi2GetBooleanStatus: value is NULL");
    *value = fmi2False; /* the airship never asks to end the simulation */
    return fmi2OK;
}

fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    CHECK("fmi2GetStringStatus", MASK_STATUS);
    (void)s; (void)value;
    return fmi2Discard;
}
