/* A small FMI 2.0 co-simulation master in plain C, for the platform tests (tests/wine/run.py).
 *
 * The same source is compiled natively with gcc (loads the linux64 .so with dlopen) and with
 * mingw-w64 for Windows (loads the win64 .dll with LoadLibrary, run under Wine), so that both
 * binaries of an FMU are driven by exactly the same master. It knows no variable names: the
 * driver reads the value references from modelDescription.xml and passes them.
 *
 *   master lifecycle --lib L --guid G --uri U --out VR,VR,...
 *       instantiate/setup/init/step/terminate/free with a logger, plus the refusals that must be
 *       logged (wrong GUID, call out of order); exit status 0 when every check holds.
 *   master loop --ctrl-lib L --ctrl-guid G --ctrl-uri U --ctrl-in VR --ctrl-link VR --ctrl-out VRS
 *               --plant-lib L --plant-guid G --plant-uri U --plant-in VR --plant-link VR
 *               --plant-out VRS
 *               --t-end T --h H --decim N --trace FILE
 *               [--save-at T --save PREFIX] [--resume PREFIX --t-start T [--reserialize PREFIX]]
 *       the closed loop (-in: the input fed by the other FMU, -link: the output fed to it),
 *       Gauss-Seidel with the controller first:
 *         controller.x <- plant.x; controller doStep; plant.u <- controller.u; plant doStep.
 *       Every N steps one trace line: t and every requested output of both FMUs, as the hex bits
 *       of the doubles (exact). --save writes PREFIX.ctrl / PREFIX.plant (serialized FMU states
 *       at t = --save-at); --resume starts from such files at --t-start instead of from t = 0;
 *       --reserialize writes the restored states serialized again (they must be the same bytes).
 *   master one --one-lib L --one-guid G --one-uri U --one-in VR --one-link VR --one-out VRS
 *              --t-end T --h H --decim N --trace FILE
 *       one FMU stepped alone (the loop's container FMU: -in and -link are not used), a trace
 *       line of t and the requested outputs every N steps and at the end.
 */
#include <inttypes.h>
#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#ifdef _WIN32
#include <windows.h>
typedef HMODULE lib_t;
static lib_t lib_open(const char *path) { return LoadLibraryA(path); }
static void *lib_sym(lib_t h, const char *name) { return (void *)GetProcAddress(h, name); }
static const char *lib_error(void) {
    static char buf[64];
    snprintf(buf, sizeof buf, "LoadLibrary error %lu", (unsigned long)GetLastError());
    return buf;
}
#else
#include <dlfcn.h>
typedef void *lib_t;
static lib_t lib_open(const char *path) { return dlopen(path, RTLD_NOW | RTLD_LOCAL); }
static void *lib_sym(lib_t h, const char *name) { return dlsym(h, name); }
static const char *lib_error(void) { return dlerror(); }
#endif

/* ---- FMI 2.0 types (fmi2TypesPlatform.h, fmi2FunctionTypes.h) -------------------------- */
typedef void *fmi2Component;
typedef void *fmi2ComponentEnvironment;
typedef void *fmi2FMUstate;
typedef unsigned int fmi2ValueReference;
typedef double fmi2Real;
typedef int fmi2Integer;
typedef int fmi2Boolean;
typedef char fmi2Char;
typedef const fmi2Char *fmi2String;
typedef char fmi2Byte;
typedef enum { fmi2OK, fmi2Warning, fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending } fmi2Status;
typedef enum { fmi2ModelExchange, fmi2CoSimulation } fmi2Type;
#define fmi2True 1
#define fmi2False 0

typedef void (*fmi2CallbackLogger)(fmi2ComponentEnvironment, fmi2String, fmi2Status, fmi2String,
                                   fmi2String, ...);
typedef struct {
    fmi2CallbackLogger logger;
    void *(*allocateMemory)(size_t, size_t);
    void (*freeMemory)(void *);
    void (*stepFinished)(fmi2ComponentEnvironment, fmi2Status);
    fmi2ComponentEnvironment componentEnvironment;
} fmi2CallbackFunctions;

typedef struct {
    const char *(*GetTypesPlatform)(void);
    const char *(*GetVersion)(void);
    fmi2Status (*SetDebugLogging)(fmi2Component, fmi2Boolean, size_t, const fmi2String[]);
    fmi2Component (*Instantiate)(fmi2String, fmi2Type, fmi2String, fmi2String,
                                 const fmi2CallbackFunctions *, fmi2Boolean, fmi2Boolean);
    void (*FreeInstance)(fmi2Component);
    fmi2Status (*SetupExperiment)(fmi2Component, fmi2Boolean, fmi2Real, fmi2Real, fmi2Boolean,
                                  fmi2Real);
    fmi2Status (*EnterInitializationMode)(fmi2Component);
    fmi2Status (*ExitInitializationMode)(fmi2Component);
    fmi2Status (*Terminate)(fmi2Component);
    fmi2Status (*GetReal)(fmi2Component, const fmi2ValueReference[], size_t, fmi2Real[]);
    fmi2Status (*SetReal)(fmi2Component, const fmi2ValueReference[], size_t, const fmi2Real[]);
    fmi2Status (*GetFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SetFMUstate)(fmi2Component, fmi2FMUstate);
    fmi2Status (*FreeFMUstate)(fmi2Component, fmi2FMUstate *);
    fmi2Status (*SerializedFMUstateSize)(fmi2Component, fmi2FMUstate, size_t *);
    fmi2Status (*SerializeFMUstate)(fmi2Component, fmi2FMUstate, fmi2Byte[], size_t);
    fmi2Status (*DeSerializeFMUstate)(fmi2Component, const fmi2Byte[], size_t, fmi2FMUstate *);
    fmi2Status (*DoStep)(fmi2Component, fmi2Real, fmi2Real, fmi2Boolean);
} Api;

static void die(const char *fmt, ...) {
    va_list ap;
    va_start(ap, fmt);
    fprintf(stderr, "master: ");
    vfprintf(stderr, fmt, ap);
    fprintf(stderr, "\n");
    va_end(ap);
    exit(1);
}

static void *need(lib_t h, const char *name) {
    void *p = lib_sym(h, name);
    if (!p) die("the binary does not export %s", name);
    return p;
}

static Api load(const char *path) {
    Api a;
    lib_t h = lib_open(path);
    if (!h) die("cannot load %s: %s", path, lib_error());
#define SYM(f) *(void **)(&a.f) = need(h, "fmi2" #f)
    SYM(GetTypesPlatform);
    SYM(GetVersion);
    SYM(SetDebugLogging);
    SYM(Instantiate);
    SYM(FreeInstance);
    SYM(SetupExperiment);
    SYM(EnterInitializationMode);
    SYM(ExitInitializationMode);
    SYM(Terminate);
    SYM(GetReal);
    SYM(SetReal);
    SYM(GetFMUstate);
    SYM(SetFMUstate);
    SYM(FreeFMUstate);
    SYM(SerializedFMUstateSize);
    SYM(SerializeFMUstate);
    SYM(DeSerializeFMUstate);
    SYM(DoStep);
#undef SYM
    return a;
}

/* ---- logger: counts messages per status, keeps the last one ----------------------------- */
typedef struct {
    unsigned long magic;
    int count[6];
    int total;
    char last[1024];
    fmi2Status last_status;
    int bad_env;
} Log;
#define LOG_MAGIC 0x4c4f47UL

static void logger(fmi2ComponentEnvironment env, fmi2String name, fmi2Status status,
                   fmi2String category, fmi2String message, ...) {
    Log *log = (Log *)env;
    char text[900];
    va_list ap;
    va_start(ap, message);
    vsnprintf(text, sizeof text, message ? message : "(null)", ap);
    va_end(ap);
    if (!log || log->magic != LOG_MAGIC) {
        fprintf(stderr, "master: logger called with a wrong componentEnvironment\n");
        if (log) log->bad_env = 1;
        return;
    }
    if (status >= 0 && status <= 5) log->count[status]++;
    log->total++;
    log->last_status = status;
    snprintf(log->last, sizeof log->last, "[%s] %s: %s", category ? category : "?",
             name ? name : "?", text);
    if (getenv("MASTER_VERBOSE")) fprintf(stderr, "log %d %s\n", (int)status, log->last);
}

static fmi2CallbackFunctions callbacks(Log *log) {
    fmi2CallbackFunctions cb;
    memset(log, 0, sizeof *log);
    log->magic = LOG_MAGIC;
    cb.logger = logger;
    cb.allocateMemory = calloc;
    cb.freeMemory = free;
    cb.stepFinished = NULL;
    cb.componentEnvironment = log;
    return cb;
}

/* ---- argument parsing ------------------------------------------------------------------- */
static int argc_g;
static char **argv_g;

static const char *opt(const char *name, const char *def) {
    int i;
    for (i = 2; i + 1 < argc_g; i++)
        if (strcmp(argv_g[i], name) == 0) return argv_g[i + 1];
    if (!def) die("missing option %s", name);
    return def;
}
static int has_opt(const char *name) {
    int i;
    for (i = 2; i < argc_g; i++)
        if (strcmp(argv_g[i], name) == 0) return 1;
    return 0;
}

/* "3,5,17" -> array of value references; returns the count. */
static size_t vr_list(const char *text, fmi2ValueReference *out, size_t cap) {
    size_t n = 0;
    const char *p = text;
    while (*p) {
        char *end;
        unsigned long v = strtoul(p, &end, 10);
        if (end == p) die("bad value reference list '%s'", text);
        if (n == cap) die("too many value references");
        out[n++] = (fmi2ValueReference)v;
        p = end;
        if (*p == ',') p++;
    }
    return n;
}

static int failures = 0;
static void check(int ok, const char *what) {
    printf("%s %s\n", ok ? "ok  " : "FAIL", what);
    if (!ok) failures++;
}

/* ---- lifecycle -------------------------------------------------------------------------- */
static int lifecycle(void) {
    const char *path = opt("--lib", NULL), *guid = opt("--guid", NULL);
    const char *uri = opt("--uri", NULL);
    fmi2ValueReference out[256];
    fmi2Real val[256];
    size_t n_out = vr_list(opt("--out", NULL), out, 256), i;
    Api a = load(path);
    Log log;
    fmi2CallbackFunctions cb = callbacks(&log);
    fmi2Component c;
    int k, finite = 1;

    check(strcmp(a.GetTypesPlatform(), "default") == 0, "fmi2GetTypesPlatform is \"default\"");
    check(strcmp(a.GetVersion(), "2.0") == 0, "fmi2GetVersion is \"2.0\"");

    /* a wrong GUID is refused, and the refusal is logged */
    c = a.Instantiate("wrong", fmi2CoSimulation, "{00000000-0000-0000-0000-000000000000}", uri,
                      &cb, fmi2False, fmi2False);
    check(c == NULL, "fmi2Instantiate with a wrong GUID returns NULL");
    check(log.count[fmi2Error] + log.count[fmi2Fatal] >= 1, "... and logs an error");
    printf("     logged: %s\n", log.last);
    if (c) a.FreeInstance(c);

    /* the normal life of an instance, with debug logging on */
    cb = callbacks(&log);
    c = a.Instantiate("life", fmi2CoSimulation, guid, uri, &cb, fmi2False, fmi2True);
    check(c != NULL, "fmi2Instantiate with the model's GUID");
    if (!c) return 1;
    check(a.SetDebugLogging(c, fmi2True, 0, NULL) == fmi2OK, "fmi2SetDebugLogging on");
    check(a.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2True, 1.0) == fmi2OK,
          "fmi2SetupExperiment [0, 1]");
    check(a.EnterInitializationMode(c) == fmi2OK, "fmi2EnterInitializationMode");
    check(a.ExitInitializationMode(c) == fmi2OK, "fmi2ExitInitializationMode");
    for (k = 0; k < 10; k++)
        if (a.DoStep(c, k * 1e-3, 1e-3, fmi2True) != fmi2OK) break;
    check(k == 10, "10 x fmi2DoStep of 1 ms");
    check(a.GetReal(c, out, n_out, val) == fmi2OK, "fmi2GetReal of every Real output");
    for (i = 0; i < n_out; i++) finite = finite && isfinite(val[i]);
    check(finite, "... all finite");
    /* out of order: a step that does not continue the last communication point */
    log.count[fmi2Error] = 0;
    check(a.DoStep(c, 0.5, 1e-3, fmi2True) == fmi2Error,
          "fmi2DoStep at a wrong communication point is fmi2Error");
    check(log.count[fmi2Error] >= 1 && strstr(log.last, "fmi2DoStep") != NULL,
          "... and the logged message names fmi2DoStep");
    printf("     logged: %s\n", log.last);
    a.FreeInstance(c);

    cb = callbacks(&log);
    c = a.Instantiate("life2", fmi2CoSimulation, guid, uri, &cb, fmi2False, fmi2False);
    check(c != NULL, "second instance");
    if (!c) return 1;
    check(a.SetupExperiment(c, fmi2False, 0.0, 0.0, fmi2False, 0.0) == fmi2OK,
          "fmi2SetupExperiment");
    check(a.EnterInitializationMode(c) == fmi2OK, "fmi2EnterInitializationMode");
    check(a.ExitInitializationMode(c) == fmi2OK, "fmi2ExitInitializationMode");
    check(a.DoStep(c, 0.0, 1e-3, fmi2True) == fmi2OK, "fmi2DoStep");
    check(a.Terminate(c) == fmi2OK, "fmi2Terminate");
    check(a.DoStep(c, 1e-3, 1e-3, fmi2True) == fmi2Error, "fmi2DoStep after fmi2Terminate is fmi2Error");
    a.FreeInstance(c);
    check(!log.bad_env, "the logger always got our componentEnvironment");
    printf("%s: %d failure(s)\n", failures ? "FAILED" : "passed", failures);
    return failures ? 1 : 0;
}

/* ---- closed loop ------------------------------------------------------------------------ */
typedef struct {
    Api a;
    fmi2Component c;
    Log log;
    fmi2CallbackFunctions cb;
    fmi2ValueReference in, out_link, outs[256];
    size_t n_outs;
    const char *name;
} Side;

static void status_ok(fmi2Status s, Side *f, const char *what, double t) {
    if (s != fmi2OK) die("%s: %s at t = %.17g returned %d (last log: %s)", f->name, what, t, (int)s,
                         f->log.last);
}

static void open_side(Side *f, const char *pre, const char *name) {
    char key[64];
    f->name = name;
#define K(s) (snprintf(key, sizeof key, "--%s-%s", pre, s), key)
    f->a = load(opt(K("lib"), NULL));
    f->cb = callbacks(&f->log);
    f->c = f->a.Instantiate(name, fmi2CoSimulation, opt(K("guid"), NULL), opt(K("uri"), NULL),
                            &f->cb, fmi2False, fmi2False);
    if (!f->c) die("%s: fmi2Instantiate failed: %s", name, f->log.last);
    f->in = (fmi2ValueReference)strtoul(opt(K("in"), NULL), NULL, 10);
    f->out_link = (fmi2ValueReference)strtoul(opt(K("link"), NULL), NULL, 10);
    f->n_outs = vr_list(opt(K("out"), NULL), f->outs, 256);
#undef K
    status_ok(f->a.SetupExperiment(f->c, fmi2False, 0.0, 0.0, fmi2False, 0.0), f, "setup", 0);
    status_ok(f->a.EnterInitializationMode(f->c), f, "enter init", 0);
    status_ok(f->a.ExitInitializationMode(f->c), f, "exit init", 0);
}

static void write_file(const char *path, const char *bytes, size_t n) {
    FILE *fp = fopen(path, "wb");
    if (!fp || fwrite(bytes, 1, n, fp) != n || fclose(fp) != 0) die("cannot write %s", path);
}

static char *read_file(const char *path, size_t *n) {
    FILE *fp = fopen(path, "rb");
    long len;
    char *buf;
    if (!fp) die("cannot read %s", path);
    fseek(fp, 0, SEEK_END);
    len = ftell(fp);
    fseek(fp, 0, SEEK_SET);
    buf = malloc(len > 0 ? (size_t)len : 1);
    if (!buf || fread(buf, 1, (size_t)len, fp) != (size_t)len) die("cannot read %s", path);
    fclose(fp);
    *n = (size_t)len;
    return buf;
}

static void save_state(Side *f, const char *path, double t) {
    fmi2FMUstate s = NULL;
    size_t n = 0;
    char *buf;
    status_ok(f->a.GetFMUstate(f->c, &s), f, "fmi2GetFMUstate", t);
    status_ok(f->a.SerializedFMUstateSize(f->c, s, &n), f, "fmi2SerializedFMUstateSize", t);
    buf = malloc(n ? n : 1);
    status_ok(f->a.SerializeFMUstate(f->c, s, buf, n), f, "fmi2SerializeFMUstate", t);
    write_file(path, buf, n);
    free(buf);
    status_ok(f->a.FreeFMUstate(f->c, &s), f, "fmi2FreeFMUstate", t);
}

static void restore_state(Side *f, const char *path) {
    fmi2FMUstate s = NULL;
    size_t n;
    char *buf = read_file(path, &n);
    status_ok(f->a.DeSerializeFMUstate(f->c, buf, n, &s), f, "fmi2DeSerializeFMUstate", -1);
    status_ok(f->a.SetFMUstate(f->c, s), f, "fmi2SetFMUstate", -1);
    status_ok(f->a.FreeFMUstate(f->c, &s), f, "fmi2FreeFMUstate", -1);
    free(buf);
}

static void bits(FILE *fp, double v) {
    uint64_t u;
    memcpy(&u, &v, sizeof u);
    fprintf(fp, " %016" PRIx64, u);
}

static void trace_row(FILE *fp, double t, Side *ctrl, Side *plant) {
    fmi2Real v[256];
    size_t i;
    bits(fp, t);
    status_ok(ctrl->a.GetReal(ctrl->c, ctrl->outs, ctrl->n_outs, v), ctrl, "fmi2GetReal", t);
    for (i = 0; i < ctrl->n_outs; i++) bits(fp, v[i]);
    status_ok(plant->a.GetReal(plant->c, plant->outs, plant->n_outs, v), plant, "fmi2GetReal", t);
    for (i = 0; i < plant->n_outs; i++) bits(fp, v[i]);
    fputc('\n', fp);
}

static int loop(void) {
    Side ctrl, plant;
    double h = atof(opt("--h", NULL)), t_end = atof(opt("--t-end", NULL));
    long decim = atol(opt("--decim", NULL));
    long n_steps = lround(t_end / h), k0 = 0, k_save = -1, k;
    const char *save = has_opt("--save") ? opt("--save", NULL) : NULL;
    const char *resume = has_opt("--resume") ? opt("--resume", NULL) : NULL;
    const char *reser = has_opt("--reserialize") ? opt("--reserialize", NULL) : NULL;
    char path[4096];
    FILE *trace;

    open_side(&ctrl, "ctrl", "controller");
    open_side(&plant, "plant", "plant");
    if (save) k_save = lround(atof(opt("--save-at", NULL)) / h);
    if (resume) {
        k0 = lround(atof(opt("--t-start", NULL)) / h);
        snprintf(path, sizeof path, "%s.ctrl", resume);
        restore_state(&ctrl, path);
        snprintf(path, sizeof path, "%s.plant", resume);
        restore_state(&plant, path);
        if (reser) {
            snprintf(path, sizeof path, "%s.ctrl", reser);
            save_state(&ctrl, path, k0 * h);
            snprintf(path, sizeof path, "%s.plant", reser);
            save_state(&plant, path, k0 * h);
        }
    }
    trace = fopen(opt("--trace", NULL), "w");
    if (!trace) die("cannot write the trace");
    for (k = k0; k < n_steps; k++) {
        double t = k * h, x, u;
        if ((k - k0) % decim == 0) trace_row(trace, t, &ctrl, &plant);
        if (k == k_save) {
            snprintf(path, sizeof path, "%s.ctrl", save);
            save_state(&ctrl, path, t);
            snprintf(path, sizeof path, "%s.plant", save);
            save_state(&plant, path, t);
        }
        /* Gauss-Seidel, controller first */
        status_ok(plant.a.GetReal(plant.c, &plant.out_link, 1, &x), &plant, "get x", t);
        status_ok(ctrl.a.SetReal(ctrl.c, &ctrl.in, 1, &x), &ctrl, "set x", t);
        status_ok(ctrl.a.DoStep(ctrl.c, t, h, fmi2True), &ctrl, "fmi2DoStep", t);
        status_ok(ctrl.a.GetReal(ctrl.c, &ctrl.out_link, 1, &u), &ctrl, "get u", t);
        status_ok(plant.a.SetReal(plant.c, &plant.in, 1, &u), &plant, "set u", t);
        status_ok(plant.a.DoStep(plant.c, t, h, fmi2True), &plant, "fmi2DoStep", t);
    }
    trace_row(trace, n_steps * h, &ctrl, &plant);
    if (fclose(trace) != 0) die("cannot write the trace");
    status_ok(ctrl.a.Terminate(ctrl.c), &ctrl, "fmi2Terminate", t_end);
    status_ok(plant.a.Terminate(plant.c), &plant, "fmi2Terminate", t_end);
    ctrl.a.FreeInstance(ctrl.c);
    plant.a.FreeInstance(plant.c);
    printf("loop: %ld steps from t = %.6g to %.6g\n", n_steps - k0, k0 * h, n_steps * h);
    return 0;
}

/* ---- one FMU alone (the loop's container FMU, target/fmu/ClosedLoop.fmu) ------------------- */
static int one(void) {
    Side f;
    double h = atof(opt("--h", NULL)), t_end = atof(opt("--t-end", NULL));
    long decim = atol(opt("--decim", NULL)), n_steps = lround(t_end / h), k;
    fmi2Real v[256];
    size_t i;
    FILE *trace;

    open_side(&f, "one", "loop");
    trace = fopen(opt("--trace", NULL), "w");
    if (!trace) die("cannot write the trace");
    for (k = 0; k <= n_steps; k++) {
        double t = k * h;
        if (k % decim == 0 || k == n_steps) {
            bits(trace, t);
            status_ok(f.a.GetReal(f.c, f.outs, f.n_outs, v), &f, "fmi2GetReal", t);
            for (i = 0; i < f.n_outs; i++) bits(trace, v[i]);
            fputc('\n', trace);
        }
        if (k < n_steps) status_ok(f.a.DoStep(f.c, t, h, fmi2True), &f, "fmi2DoStep", t);
    }
    if (fclose(trace) != 0) die("cannot write the trace");
    status_ok(f.a.Terminate(f.c), &f, "fmi2Terminate", t_end);
    f.a.FreeInstance(f.c);
    printf("one: %ld steps to t = %.6g\n", n_steps, n_steps * h);
    return 0;
}

int main(int argc, char **argv) {
    argc_g = argc;
    argv_g = argv;
    setvbuf(stdout, NULL, _IONBF, 0);
    if (argc >= 2 && strcmp(argv[1], "lifecycle") == 0) return lifecycle();
    if (argc >= 2 && strcmp(argv[1], "loop") == 0) return loop();
    if (argc >= 2 && strcmp(argv[1], "one") == 0) return one();
    fprintf(stderr, "usage: master lifecycle|loop|one [options] (see the comment in master.c)\n");
    return 2;
}
