/*
 * fmi2_host.c - a minimal, generic FMI 2.0 co-simulation host in plain C99.
 *
 * It runs one FMU from its unzipped folder, with no Python of its own: it dlopen()s
 * <fmu_dir>/binaries/linux64/<model_identifier>.so, instantiates it for co-simulation,
 * sets parameters, initialises, steps at a fixed step with constant inputs and prints the
 * outputs. tests/test_c_host.py builds it and compares it with the same FMU run in FMPy.
 *
 * Build (the headers are the FMI 2.0 headers FMPy ships in fmpy/c-code):
 *
 *     cc -std=c99 -Wall -Wextra -O2 -I "$(python -c 'import fmpy, os; \
 *        print(os.path.join(os.path.dirname(fmpy.__file__), "c-code"))')" \
 *        -o fmi2_host tests/c_host/fmi2_host.c -ldl
 *
 * Usage:
 *
 *     fmi2_host [--time] FMU_DIR MODEL_IDENTIFIER GUID STEP_SIZE N_STEPS SPEC_FILE
 *
 * A pythonfmu FMU's binary is not linked to libpython; run the host with the Python the FMU
 * was built with preloaded and its dependencies (numpy) on the path:
 *
 *     LD_PRELOAD=<LIBDIR>/<LDLIBRARY>   (sysconfig of that Python: libpython3.X.so)
 *     PYTHONHOME=<sys.base_prefix>      (of that Python; never a virtualenv's folder)
 *     PYTHONPATH=<the site-packages folder holding numpy>
 *
 *   FMU_DIR           the unzipped FMU (holding modelDescription.xml, binaries/, resources/)
 *   MODEL_IDENTIFIER  CoSimulation/@modelIdentifier of modelDescription.xml (names the .so)
 *   GUID              fmiModelDescription/@guid of modelDescription.xml
 *   STEP_SIZE         communication step [s]
 *   N_STEPS           number of fmi2DoStep calls
 *   SPEC_FILE         what to set and read, one item per line ('#' starts a comment that runs
 *                     to the end of the line):
 *
 *       start T          start time (default 0)
 *       real VR VALUE    Real parameter (or start value), set right after fmi2Instantiate
 *       integer VR VALUE Integer parameter, set right after fmi2Instantiate
 *       string VR VALUE  String parameter (VALUE: the rest of the line, without a '#'), set
 *                        likewise
 *       input VR VALUE   Real input held constant: all inputs are set in one fmi2SetReal,
 *                        in initialisation mode and again before every fmi2DoStep
 *       output VR        Real output, printed in the order given
 *
 * Sequence: fmi2Instantiate(co-simulation, resource location file://<FMU_DIR>/resources) ->
 * set real/integer/string -> fmi2SetupExperiment(start, no tolerance, no stop time) ->
 * fmi2EnterInitializationMode -> set inputs -> fmi2ExitInitializationMode -> print row 0 ->
 * for k = 0 .. N_STEPS-1: set inputs, fmi2DoStep(start + k*STEP_SIZE, STEP_SIZE), print
 * row k+1 -> fmi2Terminate -> fmi2FreeInstance.
 *
 * --time: the stepping cost instead of the rows. The same sequence, but the loop writes nothing:
 * each of its N_STEPS steps is fmi2SetReal of the inputs, fmi2DoStep and fmi2GetReal of the
 * outputs, and clock_gettime(CLOCK_MONOTONIC) is read around the whole loop and around the
 * instantiation (fmi2Instantiate to the end of fmi2ExitInitializationMode; for this project's
 * FMUs, which start Python in a host that has none, the start of Python with it). It prints the
 * header line with the executable, then
 *
 *     # instantiation S s (fmi2Instantiate to fmi2ExitInitializationMode)
 *     # N steps in S s: U us/step (fmi2SetReal of I inputs, fmi2DoStep, fmi2GetReal of O outputs)
 *
 * and the last row only ("time out1 out2 ...", %.17g: the row the rows mode prints last).
 *
 * Output (stdout): two header lines starting with '#' (the executable, from /proc/self/exe;
 * the columns, "time vrN ..."), then N_STEPS+1 rows "time out1 out2 ..."
 * separated by single spaces, every number printed with %.17g (it reads back bit-exact).
 * FMU log messages go to stderr.
 *
 * Every fmi2Status is checked: fmi2OK goes on, fmi2Warning is reported on stderr and goes on,
 * anything else (fmi2Discard, fmi2Error, fmi2Fatal, fmi2Pending) is reported on stderr with
 * the function and the time and ends the program with exit status 1. Exit status 2: wrong
 * arguments, a bad spec file, or an FMU that cannot be loaded.
 */

#define _XOPEN_SOURCE 700 /* POSIX.1-2008 with XSI: dlopen, realpath, strdup */

#include <dlfcn.h>
#include <errno.h>
#include <limits.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>
#include <unistd.h>

#include "fmi2FunctionTypes.h"

#define MAX_ITEMS 256
#define MAX_LINE 4096

/* ---- the FMU's functions ------------------------------------------------------------------ */

static struct {
    void *library;
    fmi2GetVersionTYPE *getVersion;
    fmi2GetTypesPlatformTYPE *getTypesPlatform;
    fmi2InstantiateTYPE *instantiate;
    fmi2FreeInstanceTYPE *freeInstance;
    fmi2SetupExperimentTYPE *setupExperiment;
    fmi2EnterInitializationModeTYPE *enterInitializationMode;
    fmi2ExitInitializationModeTYPE *exitInitializationMode;
    fmi2TerminateTYPE *terminate;
    fmi2SetRealTYPE *setReal;
    fmi2SetIntegerTYPE *setInteger;
    fmi2SetStringTYPE *setString;
    fmi2GetRealTYPE *getReal;
    fmi2DoStepTYPE *doStep;
} fmu;

static fmi2Component instance = NULL;

static void end_pythonfmu(void);

/* ---- what the spec file asks for ---------------------------------------------------------- */

typedef struct {
    fmi2ValueReference vr;
    fmi2Real value;
} RealItem;

typedef struct {
    fmi2ValueReference vr;
    fmi2Integer value;
} IntegerItem;

typedef struct {
    fmi2ValueReference vr;
    char *value;
} StringItem;

static double start_time = 0.0;
static RealItem reals[MAX_ITEMS];
static size_t n_reals = 0;
static IntegerItem integers[MAX_ITEMS];
static size_t n_integers = 0;
static StringItem strings[MAX_ITEMS];
static size_t n_strings = 0;
static fmi2ValueReference input_vrs[MAX_ITEMS];
static fmi2Real input_values[MAX_ITEMS];
static size_t n_inputs = 0;
static fmi2ValueReference outputs[MAX_ITEMS];
static size_t n_outputs = 0;

/* ---- helpers ------------------------------------------------------------------------------ */

static const char *status_name(fmi2Status status)
{
    switch (status) {
    case fmi2OK: return "fmi2OK";
    case fmi2Warning: return "fmi2Warning";
    case fmi2Discard: return "fmi2Discard";
    case fmi2Error: return "fmi2Error";
    case fmi2Fatal: return "fmi2Fatal";
    case fmi2Pending: return "fmi2Pending";
    }
    return "unknown fmi2Status";
}

static void die(int code, const char *format, ...)
{
    va_list args;
    fprintf(stderr, "fmi2_host: error: ");
    va_start(args, format);
    vfprintf(stderr, format, args);
    va_end(args);
    fputc('\n', stderr);
    exit(code);
}

/* Check the status a call returned; on anything worse than a warning free the instance (not
 * after fmi2Fatal, when no further call is allowed) and exit 1 (see end_pythonfmu). */
static void check(fmi2Status status, const char *function, double time)
{
    if (status == fmi2OK)
        return;
    if (status == fmi2Warning) {
        fprintf(stderr, "fmi2_host: warning: %s returned fmi2Warning at t = %.17g s\n", function, time);
        return;
    }
    fprintf(stderr, "fmi2_host: error: %s returned %s at t = %.17g s\n", function, status_name(status), time);
    if (status != fmi2Fatal && instance != NULL)
        fmu.freeInstance(instance);
    end_pythonfmu();
    exit(1);
}

/* The FMU's log callback: category and message on stderr. FMI 2.0 log messages are printf
 * formats whose arguments follow. */
static void logger(fmi2ComponentEnvironment environment, fmi2String instance_name, fmi2Status status,
                   fmi2String category, fmi2String message, ...)
{
    va_list args;
    (void)environment;
    fprintf(stderr, "[%s] %s [%s]: ", status_name(status), instance_name ? instance_name : "?",
            category ? category : "");
    va_start(args, message);
    vfprintf(stderr, message ? message : "", args);
    va_end(args);
    fputc('\n', stderr);
}

static void *symbol(const char *name)
{
    void *address = dlsym(fmu.library, name);
    if (address == NULL)
        die(2, "the FMU binary has no function %s: %s", name, dlerror());
    return address;
}

/* POSIX guarantees that a dlsym() result converts to a function pointer; copying the bits
 * keeps ISO C's -pedantic quiet. */
#define LOAD(field, name)                                  \
    do {                                                   \
        void *address_ = symbol(name);                     \
        memcpy(&fmu.field, &address_, sizeof address_);    \
    } while (0)

static void load(const char *fmu_dir, const char *model_identifier)
{
    char path[PATH_MAX];
    if (snprintf(path, sizeof path, "%s/binaries/linux64/%s.so", fmu_dir, model_identifier) >= (int)sizeof path)
        die(2, "path too long: %s", fmu_dir);
    fmu.library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (fmu.library == NULL)
        die(2, "cannot load %s: %s (a pythonfmu FMU needs libpython loaded first: LD_PRELOAD)", path, dlerror());
    LOAD(getVersion, "fmi2GetVersion");
    LOAD(getTypesPlatform, "fmi2GetTypesPlatform");
    LOAD(instantiate, "fmi2Instantiate");
    LOAD(freeInstance, "fmi2FreeInstance");
    LOAD(setupExperiment, "fmi2SetupExperiment");
    LOAD(enterInitializationMode, "fmi2EnterInitializationMode");
    LOAD(exitInitializationMode, "fmi2ExitInitializationMode");
    LOAD(terminate, "fmi2Terminate");
    LOAD(setReal, "fmi2SetReal");
    LOAD(setInteger, "fmi2SetInteger");
    LOAD(setString, "fmi2SetString");
    LOAD(getReal, "fmi2GetReal");
    LOAD(doStep, "fmi2DoStep");
    if (strcmp(fmu.getVersion(), "2.0") != 0)
        die(2, "%s implements FMI %s, not 2.0", path, fmu.getVersion());
    if (strcmp(fmu.getTypesPlatform(), fmi2TypesPlatform) != 0)
        die(2, "%s has types platform %s, not %s", path, fmu.getTypesPlatform(), fmi2TypesPlatform);
}

static double parse_real(const char *text, const char *what, int line)
{
    char *end;
    double value;
    errno = 0;
    value = strtod(text, &end);
    if (end == text || *end != '\0' || errno == ERANGE)
        die(2, "spec line %d: %s '%s' is not a number", line, what, text);
    return value;
}

static long parse_integer(const char *text, const char *what, long low, long high, int line)
{
    char *end;
    long value;
    errno = 0;
    value = strtol(text, &end, 10);
    if (end == text || *end != '\0' || errno == ERANGE || value < low || value > high)
        die(2, "spec line %d: %s '%s' is not an integer in [%ld, %ld]", line, what, text, low, high);
    return value;
}

static fmi2ValueReference parse_vr(const char *text, int line)
{
    char *end;
    unsigned long value;
    errno = 0;
    value = strtoul(text, &end, 10);
    if (end == text || *end != '\0' || errno == ERANGE || text[0] == '-' || value > 0xFFFFFFFFUL)
        die(2, "spec line %d: value reference '%s' is not an unsigned 32-bit integer", line, text);
    return (fmi2ValueReference)value;
}

static void read_spec(const char *spec_path)
{
    char buffer[MAX_LINE];
    int line = 0;
    FILE *file = fopen(spec_path, "r");
    if (file == NULL)
        die(2, "cannot open spec file %s: %s", spec_path, strerror(errno));
    while (fgets(buffer, sizeof buffer, file) != NULL) {
        char *keyword, *first, *rest;
        size_t length = strlen(buffer);
        line++;
        if (length > 0 && buffer[length - 1] != '\n' && !feof(file))
            die(2, "spec line %d is longer than %d characters", line, MAX_LINE - 2);
        if (strchr(buffer, '#') != NULL)
            *strchr(buffer, '#') = '\0';
        length = strlen(buffer);
        while (length > 0 && strchr(" \t\r\n", buffer[length - 1]) != NULL)
            buffer[--length] = '\0';
        keyword = strtok(buffer, " \t");
        if (keyword == NULL)
            continue;
        first = strtok(NULL, " \t");
        rest = strtok(NULL, "");  /* the rest of the line */
        if (rest != NULL)
            rest += strspn(rest, " \t");
        if (strcmp(keyword, "start") == 0) {
            if (first == NULL || rest != NULL)
                die(2, "spec line %d: expected 'start T'", line);
            start_time = parse_real(first, "start time", line);
        } else if (strcmp(keyword, "output") == 0) {
            if (first == NULL || rest != NULL)
                die(2, "spec line %d: expected 'output VR'", line);
            if (n_outputs == MAX_ITEMS)
                die(2, "spec line %d: more than %d outputs", line, MAX_ITEMS);
            outputs[n_outputs++] = parse_vr(first, line);
        } else if (strcmp(keyword, "real") == 0) {
            if (first == NULL || rest == NULL || strpbrk(rest, " \t") != NULL)
                die(2, "spec line %d: expected 'real VR VALUE'", line);
            if (n_reals == MAX_ITEMS)
                die(2, "spec line %d: more than %d real items", line, MAX_ITEMS);
            reals[n_reals].vr = parse_vr(first, line);
            reals[n_reals].value = parse_real(rest, "value", line);
            n_reals++;
        } else if (strcmp(keyword, "input") == 0) {
            if (first == NULL || rest == NULL || strpbrk(rest, " \t") != NULL)
                die(2, "spec line %d: expected 'input VR VALUE'", line);
            if (n_inputs == MAX_ITEMS)
                die(2, "spec line %d: more than %d inputs", line, MAX_ITEMS);
            input_vrs[n_inputs] = parse_vr(first, line);
            input_values[n_inputs] = parse_real(rest, "value", line);
            n_inputs++;
        } else if (strcmp(keyword, "integer") == 0) {
            if (first == NULL || rest == NULL)
                die(2, "spec line %d: expected 'integer VR VALUE'", line);
            if (n_integers == MAX_ITEMS)
                die(2, "spec line %d: more than %d integer items", line, MAX_ITEMS);
            integers[n_integers].vr = parse_vr(first, line);
            integers[n_integers].value = (fmi2Integer)parse_integer(rest, "value", -2147483647L - 1, 2147483647L,
                                                                    line);
            n_integers++;
        } else if (strcmp(keyword, "string") == 0) {
            if (first == NULL)
                die(2, "spec line %d: expected 'string VR VALUE'", line);
            if (n_strings == MAX_ITEMS)
                die(2, "spec line %d: more than %d string items", line, MAX_ITEMS);
            strings[n_strings].vr = parse_vr(first, line);
            strings[n_strings].value = strdup(rest != NULL ? rest : "");
            if (strings[n_strings].value == NULL)
                die(2, "out of memory");
            n_strings++;
        } else {
            die(2, "spec line %d: unknown keyword '%s' (start, real, integer, string, input, output)", line,
                keyword);
        }
    }
    if (ferror(file))
        die(2, "cannot read spec file %s", spec_path);
    fclose(file);
    if (n_outputs == 0)
        die(2, "spec file %s names no output", spec_path);
}

/* file://<absolute dir>/resources. pythonfmu 0.7.0 only strips "file://" and turns "%20" into
 * spaces, so the path is written as is apart from spaces. */
static char *resource_location(const char *fmu_dir)
{
    char absolute[PATH_MAX];
    const char *prefix = "file://", *suffix = "/resources", *c;
    char *uri, *out;
    if (realpath(fmu_dir, absolute) == NULL)
        die(2, "no FMU folder %s: %s", fmu_dir, strerror(errno));
    uri = malloc(strlen(prefix) + 3 * strlen(absolute) + strlen(suffix) + 1);
    if (uri == NULL)
        die(2, "out of memory");
    out = uri + sprintf(uri, "%s", prefix);
    for (c = absolute; *c; c++) {
        if (*c == ' ')
            out += sprintf(out, "%%20");
        else
            *out++ = *c;
    }
    strcpy(out, suffix);
    return uri;
}

/* pythonfmu 0.7.0 only: end the Python interpreter the FMU started, before exit().
 *
 * The FMU's library keeps the interpreter in a C++ static std::shared_ptr and resets it from
 * an __attribute__((destructor)) function, finalizePythonInterpreter. At exit() glibc runs the
 * C++ static destructors (atexit handlers) before the libraries' destructor functions, so the
 * reset runs on an already destroyed shared_ptr and decrements a count in freed memory: a
 * heap corruption that, depending on which allocation reused the block, aborts the process
 * after main has returned: "free(): corrupted unsorted chunks" from libgfortran's exit
 * handler (numpy's OpenBLAS loads it), SIGABRT, exit status 134. The heap layout decides:
 * without this call the host aborted in every run from a shell with only the three variables
 * above (env -i) and stdout to a file or a pipe, but not with stdout to /dev/null, with a full
 * environment or under pytest; valgrind reports the invalid access in every run. Calling the
 * exported finalizePythonInterpreter once
 * all instances are freed resets the pointer while it is alive (Py_Finalize runs then), and
 * leaves both later calls nothing to do. Other FMUs do not export it; nothing happens then. */
static void end_pythonfmu(void)
{
    void *address = dlsym(fmu.library, "finalizePythonInterpreter");
    void (*finalize)(void);
    if (address == NULL)
        return;
    memcpy(&finalize, &address, sizeof address);
    finalize();
}

/* All inputs in one fmi2SetReal call, in the order of the spec file. */
static void set_inputs(double time)
{
    if (n_inputs > 0)
        check(fmu.setReal(instance, input_vrs, n_inputs, input_values), "fmi2SetReal (inputs)", time);
}

static void print_row(double time, fmi2Real *values)
{
    size_t i;
    check(fmu.getReal(instance, outputs, n_outputs, values), "fmi2GetReal (outputs)", time);
    printf("%.17g", time);
    for (i = 0; i < n_outputs; i++)
        printf(" %.17g", values[i]);
    putchar('\n');
}

/* [s] CLOCK_MONOTONIC. */
static double now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

/* --time: N_STEPS steps of set inputs, fmi2DoStep, get outputs, with nothing written; then the
 * cost per step and the last row. */
static void timed_steps(double step_size, long n_steps, fmi2Real *values)
{
    double started, wall;
    long k;
    size_t i;
    check(fmu.getReal(instance, outputs, n_outputs, values), "fmi2GetReal (outputs)", start_time);
    started = now();
    for (k = 0; k < n_steps; k++) {
        double time = start_time + (double)k * step_size;
        set_inputs(time);
        check(fmu.doStep(instance, time, step_size, fmi2True), "fmi2DoStep", time);
        check(fmu.getReal(instance, outputs, n_outputs, values), "fmi2GetReal (outputs)", time + step_size);
    }
    wall = now() - started;
    printf("# %ld steps in %.9f s: %.6g us/step (fmi2SetReal of %u inputs, fmi2DoStep, fmi2GetReal of %u "
           "outputs)\n", n_steps, wall, n_steps > 0 ? wall / (double)n_steps * 1e6 : 0.0, (unsigned)n_inputs,
           (unsigned)n_outputs);
    printf("%.17g", start_time + (double)n_steps * step_size);
    for (i = 0; i < n_outputs; i++)
        printf(" %.17g", values[i]);
    putchar('\n');
}

int main(int argc, char **argv)
{
    const char *fmu_dir, *model_identifier, *guid;
    double step_size;
    long n_steps, k;
    char *resources, *end;
    fmi2Real values[MAX_ITEMS];
    fmi2CallbackFunctions callbacks;
    size_t i;
    int timed = argc > 1 && strcmp(argv[1], "--time") == 0;
    double started, instantiation;

    if (timed) {
        argv[1] = argv[0];
        argv++;
        argc--;
    }
    if (argc != 7) {
        fprintf(stderr, "usage: %s [--time] FMU_DIR MODEL_IDENTIFIER GUID STEP_SIZE N_STEPS SPEC_FILE\n"
                        "(the spec file format is described at the top of fmi2_host.c)\n", argv[0]);
        return 2;
    }
    fmu_dir = argv[1];
    model_identifier = argv[2];
    guid = argv[3];
    errno = 0;
    step_size = strtod(argv[4], &end);
    if (end == argv[4] || *end != '\0' || errno == ERANGE || !(step_size > 0))
        die(2, "STEP_SIZE '%s' is not a positive number", argv[4]);
    errno = 0;
    n_steps = strtol(argv[5], &end, 10);
    if (end == argv[5] || *end != '\0' || errno == ERANGE || n_steps < 0)
        die(2, "N_STEPS '%s' is not a non-negative integer", argv[5]);
    read_spec(argv[6]);

    load(fmu_dir, model_identifier);
    resources = resource_location(fmu_dir);

    callbacks.logger = logger;
    callbacks.allocateMemory = calloc;
    callbacks.freeMemory = free;
    callbacks.stepFinished = NULL;
    callbacks.componentEnvironment = NULL;

    /* loggingOn = fmi2True: pythonfmu 0.7.0 passes no message at all to the logger without it,
     * not even the error that explains a refused step or a rejected parameter. */
    started = now();
    instance = fmu.instantiate(model_identifier, fmi2CoSimulation, guid, resources, &callbacks, fmi2False,
                               fmi2True);
    if (instance == NULL) {
        fprintf(stderr, "fmi2_host: error: fmi2Instantiate of %s failed (resource location %s)\n",
                model_identifier, resources);
        end_pythonfmu();
        return 1;
    }

    for (i = 0; i < n_reals; i++)
        check(fmu.setReal(instance, &reals[i].vr, 1, &reals[i].value), "fmi2SetReal (parameter)", start_time);
    for (i = 0; i < n_integers; i++)
        check(fmu.setInteger(instance, &integers[i].vr, 1, &integers[i].value), "fmi2SetInteger (parameter)",
              start_time);
    for (i = 0; i < n_strings; i++) {
        fmi2String value = strings[i].value;
        check(fmu.setString(instance, &strings[i].vr, 1, &value), "fmi2SetString (parameter)", start_time);
    }

    check(fmu.setupExperiment(instance, fmi2False, 0.0, start_time, fmi2False, 0.0), "fmi2SetupExperiment",
          start_time);
    check(fmu.enterInitializationMode(instance), "fmi2EnterInitializationMode", start_time);
    set_inputs(start_time);
    check(fmu.exitInitializationMode(instance), "fmi2ExitInitializationMode", start_time);
    instantiation = now() - started;

    /* The process image, for whoever wants to check that no Python executable runs this. */
    {
        char self[PATH_MAX];
        ssize_t length = readlink("/proc/self/exe", self, sizeof self - 1);
        self[length > 0 ? length : 0] = '\0';
        printf("# fmi2_host: executable %s, FMU %s\n", length > 0 ? self : "?", model_identifier);
    }
    if (timed) {
        printf("# instantiation %.9f s (fmi2Instantiate to fmi2ExitInitializationMode)\n", instantiation);
        timed_steps(step_size, n_steps, values);
    } else {
        printf("# time");
        for (i = 0; i < n_outputs; i++)
            printf(" vr%u", (unsigned)outputs[i]);
        putchar('\n');
        print_row(start_time, values);
        for (k = 0; k < n_steps; k++) {
            double time = start_time + (double)k * step_size;
            set_inputs(time);
            check(fmu.doStep(instance, time, step_size, fmi2True), "fmi2DoStep", time);
            print_row(start_time + (double)(k + 1) * step_size, values);
        }
    }

    check(fmu.terminate(instance), "fmi2Terminate", start_time + (double)n_steps * step_size);
    fmu.freeInstance(instance);
    instance = NULL;
    if (fflush(stdout) != 0)
        die(2, "cannot write the output");
    end_pythonfmu();
    /* Unload the FMU, as a host does when it is done with one (on Linux a C++ library with
     * STB_GNU_UNIQUE symbols, as pythonfmu's is, stays mapped all the same). */
    if (dlclose(fmu.library) != 0)
        die(2, "dlclose of the FMU failed: %s", dlerror());
    free(resources);
    for (i = 0; i < n_strings; i++)
        free(strings[i].value);
    return 0;
}
