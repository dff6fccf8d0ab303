/* A small FMI 2.0 Co-Simulation master for Tether.fmu, written against the standard's headers
 * only (FMPy ships them): it loads tether.so with dlopen (tether.dll with LoadLibrary where
 * built for Windows, by mingw-w64: tests/python/test_platforms.py runs it under wine), looks
 * every function it calls up by name, runs the hover scene through a full life cycle and
 * writes the outputs as CSV.
 *
 *   importer <tether.so> <guid> <out.csv> <input vrs> <output vrs> <segments vr> [steps] [h]
 *
 *   <input vrs>    9 comma-separated value references: airship.x, .y, .z, .vx, .vy, .vz,
 *                  .ax, .ay, .az (in this order)
 *   <output vrs>   12 comma-separated value references: body.x, .y, .z, .vx, .vy, .vz,
 *                  top.fx, .fy, .fz, top.tension, tether.length, tether.min_tension
 *   <segments vr>  the value reference of the Integer parameter tether.segments
 *   steps, h       number of communication steps (default 500) and their size (0.02 s)
 *
 * The value references come from modelDescription.xml, which the caller parses.
 *
 * Call sequence (tests/python/test_c_importer.py repeats it through FMPy):
 *   fmi2Instantiate (loggingOn) -> fmi2SetupExperiment(start 0, no tolerance, no stop time)
 *   -> fmi2SetInteger(tether.segments = 100, its default) -> fmi2EnterInitializationMode
 *   -> fmi2GetInteger(tether.segments) -> fmi2SetReal(inputs at t = 0)
 *   -> fmi2ExitInitializationMode
 *   -> row for t = 0, then for every step: fmi2DoStep(t, h); t += h; fmi2SetReal(inputs at t);
 *      fmi2GetReal(outputs); fmi2GetRealStatus(fmi2LastSuccessfulTime) == t; one CSV row
 *   -> fmi2FreeFMUstate -> fmi2Terminate -> fmi2FreeInstance -> dlclose.
 * Half way it takes an FMU state with fmi2GetFMUstate, runs a few steps ahead, rolls back with
 * fmi2SetFMUstate and runs them again: the replay must reproduce them bit for bit (those
 * steps are written to the CSV once, from the replay). The state is freed at the end.
 *
 * CSV columns: time, the 9 inputs set at that time, the 12 outputs; every value as %.17g
 * (which round-trips a double exactly).
 *
 * Exit status: 0 on success; 1 if any FMI call returned anything but fmi2OK, the FMU logged
 * a message with a status worse than fmi2OK, or a check failed; 2 on bad usage.
 */
#define _XOPEN_SOURCE 700 /* realpath, dlopen */

#include <errno.h>
#include <limits.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

/* The shared library: dlopen and friends, or their Windows counterparts. */
#ifdef _WIN32
#include <windows.h>
typedef HMODULE Library;
static Library open_library(const char *path) { return LoadLibraryA(path); }
static void *library_symbol(Library lib, const char *name) {
    FARPROC f = GetProcAddress(lib, name);
    void *sym;
    memcpy(&sym, &f, sizeof sym); /* a function pointer as a void * (same size on Win64) */
    return sym;
}
static int close_library(Library lib) { return FreeLibrary(lib) ? 0 : -1; }
static const char *library_error(void) {
    static char text[64];
    snprintf(text, sizeof text, "Windows error %lu", (unsigned long)GetLastError());
    return text;
}
/* The absolute path, malloc'd, with '/' as the separator. */
static char *absolute_path(const char *path) {
    char *p = _fullpath(NULL, path, 0), *q;
    for (q = p; q != NULL && *q != '\0'; q++) {
        if (*q == '\\') {
            *q = '/';
        }
    }
    return p;
}
/* file:///C:/... */
#define URI_PREFIX "file:///"
#else
#include <dlfcn.h>
typedef void *Library;
static Library open_library(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *library_symbol(Library lib, const char *name) {
    dlerror();
    return dlsym(lib, name);
}
static int close_library(Library lib) { return dlclose(lib); }
static const char *library_error(void) { return dlerror(); }
static char *absolute_path(const char *path) { return realpath(path, NULL); }
/* file:///tmp/... (the path's own '/' is the third) */
#define URI_PREFIX "file://"
#endif

#define N_IN 9
#define N_OUT 12
#define N_COLS (1 + N_IN + N_OUT)
/* Steps run ahead of the FMU state and replayed after fmi2SetFMUstate. */
#define ROLLBACK_STEPS 10

static const char *const IN_NAMES[N_IN] = {
    "airship.x", "airship.y", "airship.z", "airship.vx", "airship.vy", "airship.vz",
    "airship.ax", "airship.ay", "airship.az"};
static const char *const OUT_NAMES[N_OUT] = {
    "body.x", "body.y", "body.z", "body.vx", "body.vy", "body.vz",
    "top.fx", "top.fy", "top.fz", "top.tension", "tether.length", "tether.min_tension"};

/* The FMU's functions, each typed with the standard's fmi2...TYPE. */
typedef struct {
    fmi2GetTypesPlatformTYPE *GetTypesPlatform;
    fmi2GetVersionTYPE *GetVersion;
    fmi2InstantiateTYPE *Instantiate;
    fmi2FreeInstanceTYPE *FreeInstance;
    fmi2SetupExperimentTYPE *SetupExperiment;
    fmi2EnterInitializationModeTYPE *EnterInitializationMode;
    fmi2ExitInitializationModeTYPE *ExitInitializationMode;
    fmi2TerminateTYPE *Terminate;
    fmi2GetRealTYPE *GetReal;
    fmi2SetRealTYPE *SetReal;
    fmi2GetIntegerTYPE *GetInteger;
    fmi2SetIntegerTYPE *SetInteger;
    fmi2GetFMUstateTYPE *GetFMUstate;
    fmi2SetFMUstateTYPE *SetFMUstate;
    fmi2FreeFMUstateTYPE *FreeFMUstate;
    fmi2DoStepTYPE *DoStep;
    fmi2GetRealStatusTYPE *GetRealStatus;
} Api;

/* What the callbacks see through componentEnvironment. */
typedef struct {
    unsigned long messages;     /* log messages received */
    unsigned long bad_messages; /* ... with a status other than fmi2OK */
    long live_blocks;           /* allocateMemory minus freeMemory */
} Environment;

/* The worst status of any call; set by CALL. */
static int failed = 0;
static int fatal = 0;

static const char *status_name(fmi2Status s) {
    switch (s) {
    case fmi2OK: return "fmi2OK";
    case fmi2Warning: return "fmi2Warning";
    case fmi2Discard: return "fmi2Discard";
    case fmi2Error: return "fmi2Error";
    case fmi2Fatal: return "fmi2Fatal";
    case fmi2Pending: return "fmi2Pending";
    }
    return "(not a fmi2Status)";
}

/* The logger: the message is a printf format for the variadic arguments. */
static void logger(fmi2ComponentEnvironment env, fmi2String instance, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    char text[4096];
    va_list args;
    int n;
    Environment *e = (Environment *)env;

    va_start(args, message);
    n = vsnprintf(text, sizeof text, message ? message : "(null message)", args);
    va_end(args);
    if (n < 0) {
        snprintf(text, sizeof text, "(the message could not be formatted)");
    }
    fprintf(stderr, "[%s] %s %s: %s%s\n", status_name(status), instance ? instance : "(null)",
            category ? category : "(null)", text,
            n >= (int)sizeof text ? " [truncated]" : "");
    if (e != NULL) {
        e->messages++;
        if (status != fmi2OK) {
            e->bad_messages++;
        }
    }
}

/* allocateMemory/freeMemory, counting live blocks (the standard requires both). */
static Environment *memory_env = NULL;

static void *allocate_memory(size_t nobj, size_t size) {
    void *p = calloc(nobj, size);
    if (p != NULL && memory_env != NULL) {
        memory_env->live_blocks++;
    }
    return p;
}

static void free_memory(void *obj) {
    if (obj != NULL && memory_env != NULL) {
        memory_env->live_blocks--;
    }
    free(obj);
}

/* Checks the status of an FMI call: anything but fmi2OK fails the run. Evaluates to 1 if OK. */
static int check(fmi2Status s, const char *call) {
    if (s == fmi2OK) {
        return 1;
    }
    fprintf(stderr, "importer: %s returned %s\n", call, status_name(s));
    failed = 1;
    if (s == fmi2Fatal) {
        fatal = 1;
    }
    return 0;
}

#define CALL(expr) check((expr), #expr)

static int load_symbol(Library lib, const char *name, void *dest, size_t size) {
    void *sym = library_symbol(lib, name);
    if (sym == NULL) {
        const char *why = library_error();
        fprintf(stderr, "importer: dlsym(%s) failed: %s\n", name, why ? why : "NULL symbol");
        return 0;
    }
    if (size != sizeof sym) {
        fprintf(stderr, "importer: function pointers are not the size of void *\n");
        return 0;
    }
    /* POSIX guarantees that a void * from dlsym converts to a function pointer; memcpy does
     * the conversion without an ISO C cast between object and function pointers. */
    memcpy(dest, &sym, size);
    return 1;
}

static int load_api(Library lib, Api *api) {
    int ok = 1;
#define LOAD(field) ok &= load_symbol(lib, "fmi2" #field, &api->field, sizeof api->field)
    LOAD(GetTypesPlatform);
    LOAD(GetVersion);
    LOAD(Instantiate);
    LOAD(FreeInstance);
    LOAD(SetupExperiment);
    LOAD(EnterInitializationMode);
    LOAD(ExitInitializationMode);
    LOAD(Terminate);
    LOAD(GetReal);
    LOAD(SetReal);
    LOAD(GetInteger);
    LOAD(SetInteger);
    LOAD(GetFMUstate);
    LOAD(SetFMUstate);
    LOAD(FreeFMUstate);
    LOAD(DoStep);
    LOAD(GetRealStatus);
#undef LOAD
    return ok;
}

/* Parses exactly n comma-separated value references. */
static int parse_vrs(const char *text, fmi2ValueReference *vr, size_t n, const char *what) {
    const char *p = text;
    size_t i;
    for (i = 0; i < n; i++) {
        char *end;
        unsigned long v;
        errno = 0;
        if (*p < '0' || *p > '9') {
            break;
        }
        v = strtoul(p, &end, 10);
        if (errno != 0 || v > UINT_MAX || end == p) {
            break;
        }
        vr[i] = (fmi2ValueReference)v;
        p = end;
        if (i + 1 < n) {
            if (*p != ',') {
                break;
            }
            p++;
        }
    }
    if (i != n || *p != '\0') {
        fprintf(stderr, "importer: %s must be %lu comma-separated value references, not \"%s\"\n",
                what, (unsigned long)n, text);
        return 0;
    }
    return 1;
}

/* The file:// URI of the resources directory of the unzipped FMU that holds `so`
 * (<root>/binaries/linux64/tether.so -> file://<root>/resources), percent-encoded.
 * Returns a malloc'd string or NULL. */
static char *resource_uri(const char *so) {
    static const char hex[] = "0123456789ABCDEF";
    const char *const suffix = "/resources";
    char *path = absolute_path(so);
    char *uri, *q;
    size_t k, len;
    int up;

    if (path == NULL) {
        fprintf(stderr, "importer: realpath(%s): %s\n", so, strerror(errno));
        return NULL;
    }
    /* Up three levels: tether.so, linux64, binaries. */
    for (up = 0; up < 3; up++) {
        char *slash = strrchr(path, '/');
        if (slash == NULL) {
            break;
        }
        *slash = '\0';
    }
    len = strlen(path);
    uri = malloc(strlen(URI_PREFIX) + 3 * len + strlen(suffix) + 1);
    if (uri == NULL) {
        free(path);
        return NULL;
    }
    q = uri;
    memcpy(q, URI_PREFIX, strlen(URI_PREFIX));
    q += strlen(URI_PREFIX);
    for (k = 0; k < len; k++) {
        unsigned char c = (unsigned char)path[k];
        if ((c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
            c == '-' || c == '.' || c == '_' || c == '~' || c == '/' || c == ':') {
            *q++ = (char)c;
        } else {
            *q++ = '%';
            *q++ = hex[c >> 4];
            *q++ = hex[c & 15];
        }
    }
    strcpy(q, suffix);
    free(path);
    return uri;
}

/* The hover scene: the attachment on a circle of radius 5 m, period 40 s, in the x-z plane at
 * 3000 m, with its exact velocity and acceleration. The expressions are evaluated in the same
 * order as circle() in tests/python/tetherfmu.py, so both masters feed identical doubles. */
static void hover_inputs(double t, double u[N_IN]) {
    const double pi = 3.14159265358979323846;
    const double radius = 5.0, period = 40.0, altitude = 3000.0;
    const double w = 2.0 * pi / period;
    const double c = cos(w * t), s = sin(w * t);
    u[0] = radius * c;
    u[1] = 0.0;
    u[2] = altitude + radius * s;
    u[3] = -radius * w * s;
    u[4] = 0.0;
    u[5] = radius * w * c;
    u[6] = -radius * w * w * c;
    u[7] = 0.0;
    u[8] = -radius * w * w * s;
}

static int write_row(FILE *csv, const double row[N_COLS]) {
    int k;
    for (k = 0; k < N_COLS; k++) {
        if (fprintf(csv, k ? ",%.17g" : "%.17g", row[k]) < 0) {
            return 0;
        }
    }
    return fputc('\n', csv) != EOF;
}

static void usage(void) {
    fprintf(stderr,
            "usage: importer <tether.so> <guid> <out.csv> <9 input vrs> <12 output vrs> "
            "<tether.segments vr> [steps] [h]\n"
            "  vrs are comma-separated value references from modelDescription.xml\n");
}

int main(int argc, char **argv) {
    const char *so_path, *guid, *csv_path;
    fmi2ValueReference in_vr[N_IN], out_vr[N_OUT], seg_vr;
    long steps = 500;
    double h = 0.02;
    Library lib = NULL;
    Api api;
    Environment env = {0, 0, 0};
    fmi2CallbackFunctions callbacks;
    fmi2Component c = NULL;
    fmi2FMUstate state = NULL;
    char *uri = NULL;
    FILE *csv = NULL;
    double t = 0.0, t_saved = 0.0, u[N_IN], y[N_OUT], row[N_COLS], saved_row[N_COLS], last;
    double (*ahead)[N_COLS] = NULL; /* rows computed before the rollback */
    long i, save_at, n_ahead = 0;
    int initialized = 0, rolled_back = 0;
    fmi2Integer segments;
    const fmi2Integer default_segments = 100;
    const char *text;
    int k;

    /* ---- arguments ---- */
    if (argc < 7 || argc > 9) {
        usage();
        return 2;
    }
    so_path = argv[1];
    guid = argv[2];
    csv_path = argv[3];
    if (!parse_vrs(argv[4], in_vr, N_IN, "<input vrs>") ||
        !parse_vrs(argv[5], out_vr, N_OUT, "<output vrs>") ||
        !parse_vrs(argv[6], &seg_vr, 1, "<segments vr>")) {
        usage();
        return 2;
    }
    if (argc > 7) {
        char *end;
        errno = 0;
        steps = strtol(argv[7], &end, 10);
        if (errno != 0 || *end != '\0' || end == argv[7] || steps < 1 || steps > 100000000L) {
            fprintf(stderr, "importer: steps must be a positive integer, not \"%s\"\n", argv[7]);
            return 2;
        }
    }
    if (argc > 8) {
        char *end;
        errno = 0;
        h = strtod(argv[8], &end);
        if (errno != 0 || *end != '\0' || end == argv[8] || !(h > 0.0) || !isfinite(h)) {
            fprintf(stderr, "importer: h must be a positive number, not \"%s\"\n", argv[8]);
            return 2;
        }
    }
    /* The FMU state is taken after row save_at, ROLLBACK_STEPS (or fewer) steps are run
     * ahead and then replayed. */
    save_at = steps / 2;
    n_ahead = steps - save_at < ROLLBACK_STEPS ? steps - save_at : ROLLBACK_STEPS;

    /* ---- load ---- */
    lib = open_library(so_path);
    if (lib == NULL) {
        fprintf(stderr, "importer: dlopen(%s) failed: %s\n", so_path, library_error());
        return 1;
    }
    if (!load_api(lib, &api)) {
        failed = 1;
        goto unload;
    }
    text = api.GetVersion();
    if (text == NULL || strcmp(text, fmi2Version) != 0) {
        fprintf(stderr, "importer: fmi2GetVersion() = \"%s\", expected \"%s\"\n",
                text ? text : "(null)", fmi2Version);
        failed = 1;
        goto unload;
    }
    text = api.GetTypesPlatform();
    if (text == NULL || strcmp(text, fmi2TypesPlatform) != 0) {
        fprintf(stderr, "importer: fmi2GetTypesPlatform() = \"%s\", expected \"%s\"\n",
                text ? text : "(null)", fmi2TypesPlatform);
        failed = 1;
        goto unload;
    }
    uri = resource_uri(so_path);
    ahead = malloc(sizeof *ahead * (size_t)(n_ahead > 0 ? n_ahead : 1));
    csv = fopen(csv_path, "w");
    if (uri == NULL || ahead == NULL || csv == NULL) {
        if (csv == NULL) {
            fprintf(stderr, "importer: cannot write %s: %s\n", csv_path, strerror(errno));
        } else {
            fprintf(stderr, "importer: out of memory\n");
        }
        failed = 1;
        goto unload;
    }

    /* ---- instantiate ---- */
    memory_env = &env;
    callbacks.logger = logger;
    callbacks.allocateMemory = allocate_memory;
    callbacks.freeMemory = free_memory;
    callbacks.stepFinished = NULL; /* fmi2DoStep is synchronous */
    callbacks.componentEnvironment = &env;
    c = api.Instantiate("tether_c", fmi2CoSimulation, guid, uri, &callbacks, fmi2False, fmi2True);
    if (c == NULL) {
        fprintf(stderr, "importer: fmi2Instantiate returned NULL\n");
        failed = 1;
        goto unload;
    }

    /* ---- parameters, initialization ---- */
    if (!CALL(api.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0))) goto free_instance;
    if (!CALL(api.SetInteger(c, &seg_vr, 1, &default_segments))) goto free_instance;
    if (!CALL(api.EnterInitializationMode(c))) goto free_instance;
    /* (FMI 2.0 allows fmi2Get... from initialization mode on, not before.) */
    if (!CALL(api.GetInteger(c, &seg_vr, 1, &segments))) goto free_instance;
    if (segments != default_segments) {
        fprintf(stderr, "importer: tether.segments = %d after fmi2SetInteger(%d)\n",
                (int)segments, (int)default_segments);
        failed = 1;
        goto free_instance;
    }
    hover_inputs(t, u);
    if (!CALL(api.SetReal(c, in_vr, N_IN, u))) goto free_instance;
    if (!CALL(api.ExitInitializationMode(c))) goto free_instance;
    initialized = 1;

    /* ---- header and the row at t = 0 ---- */
    fprintf(csv, "time");
    for (k = 0; k < N_IN; k++) fprintf(csv, ",%s", IN_NAMES[k]);
    for (k = 0; k < N_OUT; k++) fprintf(csv, ",%s", OUT_NAMES[k]);
    fputc('\n', csv);

    if (!CALL(api.GetReal(c, out_vr, N_OUT, y))) goto terminate;
    row[0] = t;
    memcpy(row + 1, u, sizeof u);
    memcpy(row + 1 + N_IN, y, sizeof y);
    if (!write_row(csv, row)) goto write_error;

    /* ---- steps ---- */
    for (i = 0; i < steps; i++) {
        /* Within the window that is rolled back, the master may set an earlier state. */
        int ahead_of_state = state != NULL && !rolled_back;
        if (i == save_at && state == NULL) {
            if (!CALL(api.GetFMUstate(c, &state))) goto terminate;
            if (state == NULL) {
                fprintf(stderr, "importer: fmi2GetFMUstate gave a NULL state\n");
                failed = 1;
                goto terminate;
            }
            t_saved = t;
            memcpy(saved_row, row, sizeof row);
            ahead_of_state = 1;
        }
        if (!CALL(api.DoStep(c, t, h, ahead_of_state ? fmi2False : fmi2True))) goto terminate;
        t += h;
        hover_inputs(t, u);
        if (!CALL(api.SetReal(c, in_vr, N_IN, u))) goto terminate;
        if (!CALL(api.GetReal(c, out_vr, N_OUT, y))) goto terminate;
        if (!CALL(api.GetRealStatus(c, fmi2LastSuccessfulTime, &last))) goto terminate;
        if (last != t) {
            fprintf(stderr, "importer: fmi2LastSuccessfulTime = %.17g after the step to %.17g\n",
                    last, t);
            failed = 1;
            goto terminate;
        }
        row[0] = t;
        memcpy(row + 1, u, sizeof u);
        memcpy(row + 1 + N_IN, y, sizeof y);

        if (state != NULL && !rolled_back) {
            /* Running ahead of the state: keep the row, roll back after n_ahead of them. */
            memcpy(ahead[i - save_at], row, sizeof row);
            if (i - save_at + 1 == n_ahead) {
                if (!CALL(api.SetFMUstate(c, state))) goto terminate;
                rolled_back = 1;
                t = t_saved;
                if (!CALL(api.GetRealStatus(c, fmi2LastSuccessfulTime, &last))) goto terminate;
                if (last != t) {
                    fprintf(stderr, "importer: fmi2LastSuccessfulTime = %.17g after "
                            "fmi2SetFMUstate to the state at %.17g\n", last, t);
                    failed = 1;
                    goto terminate;
                }
                /* The inputs are part of the state: they are not set again, but read back
                 * (with the outputs) to check that they are the ones set at t_saved. */
                row[0] = t;
                if (!CALL(api.GetReal(c, in_vr, N_IN, row + 1))) goto terminate;
                if (!CALL(api.GetReal(c, out_vr, N_OUT, row + 1 + N_IN))) goto terminate;
                if (memcmp(row, saved_row, sizeof row) != 0) {
                    fprintf(stderr, "importer: after fmi2SetFMUstate the inputs and outputs "
                            "differ from those at t = %.17g:\n", t);
                    for (k = 0; k < N_COLS; k++) {
                        if (memcmp(&row[k], &saved_row[k], sizeof row[k]) != 0) {
                            fprintf(stderr, "  column %d: %.17g, was %.17g\n", k, row[k],
                                    saved_row[k]);
                        }
                    }
                    failed = 1;
                    goto terminate;
                }
                i = save_at - 1;
            }
            continue;
        }
        if (rolled_back && i < save_at + n_ahead &&
            memcmp(ahead[i - save_at], row, sizeof row) != 0) {
            fprintf(stderr, "importer: the step to t = %.17g replayed after fmi2SetFMUstate "
                    "differs from its first run:\n", t);
            for (k = 0; k < N_COLS; k++) {
                if (memcmp(&ahead[i - save_at][k], &row[k], sizeof row[k]) != 0) {
                    fprintf(stderr, "  column %d: %.17g then %.17g\n", k,
                            ahead[i - save_at][k], row[k]);
                }
            }
            failed = 1;
            goto terminate;
        }
        if (!write_row(csv, row)) goto write_error;
    }
    if (!rolled_back) {
        fprintf(stderr, "importer: the FMU state was never restored\n");
        failed = 1;
    }
    goto terminate;

write_error:
    fprintf(stderr, "importer: writing %s failed: %s\n", csv_path, strerror(errno));
    failed = 1;

terminate:
    /* fmi2Terminate is not allowed after fmi2Error or fmi2Fatal. */
    if (state != NULL && !fatal) {
        CALL(api.FreeFMUstate(c, &state));
        if (state != NULL) {
            fprintf(stderr, "importer: fmi2FreeFMUstate did not set the state to NULL\n");
            failed = 1;
        }
    }
    if (initialized && !failed) {
        CALL(api.Terminate(c));
    }

free_instance:
    if (!fatal) {
        api.FreeInstance(c);
        c = NULL;
    }

unload:
    if (csv != NULL && (ferror(csv) | fclose(csv)) != 0) {
        fprintf(stderr, "importer: closing %s failed: %s\n", csv_path, strerror(errno));
        failed = 1;
    }
    free(ahead);
    free(uri);
    if (c == NULL && close_library(lib) != 0) {
        fprintf(stderr, "importer: dlclose failed: %s\n", library_error());
        failed = 1;
    }
    if (env.bad_messages > 0) {
        fprintf(stderr, "importer: the FMU logged %lu message(s) with a status worse than "
                "fmi2OK\n", env.bad_messages);
        failed = 1;
    }
    if (env.live_blocks != 0) {
        fprintf(stderr, "importer: %ld block(s) from allocateMemory were not freed\n",
                env.live_blocks);
        failed = 1;
    }
    if (!failed) {
        fprintf(stderr, "importer: %ld steps of %g s done, %lu log message(s)\n", steps, h,
                env.messages);
    }
    return failed ? 1 : 0;
}
