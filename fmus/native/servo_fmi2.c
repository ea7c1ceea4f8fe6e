/*
 * servo-line's FMI 2.0 co-simulation binary for the Python slaves (the slaves in fmus/).
 *
 * One source for every FMU: build_fmus.py compiles it into each FMU's binaries/linux64/ as
 * <modelIdentifier>.so. It runs the slave class that pythonfmu's builder packs into resources/
 * (the slave module named in resources/slavemodule.txt, pythonfmu's Python side, and this
 * project's fmus/ and models/ packages), through the same Python API pythonfmu's own binary uses
 * (Fmi2Slave: setup_experiment, do_step, get_real, ..., _get_fmu_state and the log queue).
 *
 * Python. The binary is not linked to libpython. If the process already runs Python (FMPy, this
 * orchestrator, libcosim inside Python), it uses that interpreter. Otherwise it loads one itself:
 * the libpython named by the environment variable SERVO_LINE_PYTHON (a Python 3 executable, asked
 * for its library, home and site-packages), else the one recorded in
 * resources/servo-line-python.txt when the FMU was built. libpython is loaded RTLD_GLOBAL, so
 * that extension modules (numpy) resolve its symbols; the interpreter is started without signal
 * handlers and never finalised (a host's exit cannot crash in it). Every entry point that calls
 * Python takes the GIL (PyGILState_Ensure), so instances may be stepped on any thread; once
 * initialisation has ended, fmi2DoStep, fmi2SetReal and fmi2GetReal of the model's inputs and
 * outputs call its compiled step and touch its variables without Python (Kernel, below), and
 * take the GIL only where the step hands something to Python. Only the stable C API is
 * used, resolved by name, so any CPython 3.8 or newer will do. When no Python can be loaded,
 * fmi2Instantiate returns NULL and says why and what to set, through the logger and on stderr.
 *
 * Isolation. build_fmus.py packs the FMU's Python code as one package of its build,
 * resources/servo_line_<digits of the sources' hash>/ with models, fmus and pythonfmu as its
 * subpackages (their imports of each other renamed at build time), and names the slave module in
 * resources/servo-line-slave.txt. The loader (below) imports that package by its folder, without
 * touching sys.path, and the slave module in it with Python's own import: the FMUs of one build
 * share one copy in a process, another build's FMUs and a host that has its own `models`, `fmus`
 * or `pythonfmu` keep theirs. The package's bytecode for the building Python comes with it (each
 * folder's pycache/, renamed __pycache__ where the FMU was unzipped, hash-checked against the
 * sources): no host compiles it again. Each FMU's folder is added to the package's search path,
 * so that it still imports when the folder of the first FMU is gone (a host that unzips into a
 * temporary folder and removes it).
 *
 * Status. A refused step is fmi2Discard (the slave's do_step returned False): the instance is then
 * in FMI 2.0's stepFailed, where fmi2GetRealStatus(fmi2LastSuccessfulTime) gives the end of the
 * last step taken and fmi2GetBooleanStatus(fmi2Terminated) true (the refusal is final; the slave
 * logged why). A Python exception in a step or at the end of initialisation (a parameter
 * rejected, with the slave's message naming parameter, value and rule) is fmi2Error and the error
 * state, after which the host may read, free or reset the instance; fmi2Fatal only where the
 * instance cannot go on (its Python object could not be made). Every function checks the state of
 * FMI 2.0's calling sequence (Phase, below): a call out of order changes nothing, returns
 * fmi2Error and says which state allows it; a NULL instance is fmi2Error. fmi2FreeInstance is
 * safe after any status. Errors and warnings always reach the logger; other messages only with
 * loggingOn.
 *
 * C99, libc and libdl only (no C++ runtime); see build_fmus.py for the glibc version it needs.
 */
#define _GNU_SOURCE
#include <dlfcn.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/types.h>
#include <wchar.h>

#include "fmi2Functions.h"

/* Bind libdl's symbols to their oldest version, so that the binary loads with glibc before 2.34
 * (where dlopen moved into libc); newer glibc keeps these versions for compatibility. */
#if defined(__x86_64__) && defined(__GLIBC__)
__asm__(".symver dlopen,dlopen@GLIBC_2.2.5");
__asm__(".symver dlsym,dlsym@GLIBC_2.2.5");
__asm__(".symver dlerror,dlerror@GLIBC_2.2.5");
__asm__(".symver dladdr,dladdr@GLIBC_2.2.5");
#endif

#define ENV_PYTHON "SERVO_LINE_PYTHON"
#define CONFIG_FILE "servo-line-python.txt"
#define HERE "servo-line FMU"

/* ---- the Python C API, resolved by name -------------------------------------------------- */

typedef struct _object PyObject;
typedef ssize_t Py_ssize_t;
typedef int PyGILState_STATE;

#define PY_FILE_INPUT 257

static struct {
    int (*Py_IsInitialized)(void);
    void (*Py_InitializeEx)(int);
    void *(*PyEval_SaveThread)(void);
    PyGILState_STATE (*PyGILState_Ensure)(void);
    void (*PyGILState_Release)(PyGILState_STATE);
    void (*Py_IncRef)(PyObject *);
    void (*Py_DecRef)(PyObject *);
    PyObject *(*PyImport_ImportModule)(const char *);
    PyObject *(*PyObject_GetAttrString)(PyObject *, const char *);
    PyObject *(*PyObject_CallObject)(PyObject *, PyObject *);
    PyObject *(*PyObject_Call)(PyObject *, PyObject *, PyObject *);
    PyObject *(*PyTuple_New)(Py_ssize_t);
    int (*PyTuple_SetItem)(PyObject *, Py_ssize_t, PyObject *);
    PyObject *(*PyList_New)(Py_ssize_t);
    int (*PyList_SetItem)(PyObject *, Py_ssize_t, PyObject *);
    Py_ssize_t (*PyList_Size)(PyObject *);
    int (*PyList_SetSlice)(PyObject *, Py_ssize_t, Py_ssize_t, PyObject *);
    PyObject *(*PySequence_GetItem)(PyObject *, Py_ssize_t);
    Py_ssize_t (*PySequence_Size)(PyObject *);
    PyObject *(*PyLong_FromLong)(long);
    long (*PyLong_AsLong)(PyObject *);
    PyObject *(*PyFloat_FromDouble)(double);
    double (*PyFloat_AsDouble)(PyObject *);
    PyObject *(*PyBool_FromLong)(long);
    int (*PyObject_IsTrue)(PyObject *);
    PyObject *(*PyUnicode_FromString)(const char *);
    PyObject *(*PyUnicode_AsUTF8String)(PyObject *);
    PyObject *(*PyObject_Str)(PyObject *);
    PyObject *(*PyBytes_FromStringAndSize)(const char *, Py_ssize_t);
    int (*PyBytes_AsStringAndSize)(PyObject *, char **, Py_ssize_t *);
    PyObject *(*PyErr_Occurred)(void);
    void (*PyErr_Fetch)(PyObject **, PyObject **, PyObject **);
    void (*PyErr_Clear)(void);
    PyObject *(*PyDict_New)(void);
    int (*PyDict_SetItemString)(PyObject *, const char *, PyObject *);
    PyObject *(*PyDict_GetItemString)(PyObject *, const char *);
    PyObject *(*Py_CompileString)(const char *, const char *, int);
    PyObject *(*PyEval_EvalCode)(PyObject *, PyObject *, PyObject *);
    PyObject *None; /* _Py_NoneStruct: Py_None */
    /* optional: to start an interpreter of our own */
    void (*Py_SetPythonHome)(const wchar_t *);
    wchar_t *(*Py_DecodeLocale)(const char *, size_t *);
} py;

static const char *REQUIRED[] = {
    "Py_IsInitialized", "Py_InitializeEx", "PyEval_SaveThread", "PyGILState_Ensure", "PyGILState_Release",
    "Py_IncRef", "Py_DecRef", "PyImport_ImportModule", "PyObject_GetAttrString", "PyObject_CallObject",
    "PyObject_Call", "PyTuple_New", "PyTuple_SetItem", "PyList_New", "PyList_SetItem", "PyList_Size",
    "PyList_SetSlice", "PySequence_GetItem", "PySequence_Size", "PyLong_FromLong", "PyLong_AsLong",
    "PyFloat_FromDouble", "PyFloat_AsDouble", "PyBool_FromLong", "PyObject_IsTrue", "PyUnicode_FromString",
    "PyUnicode_AsUTF8String", "PyObject_Str", "PyBytes_FromStringAndSize", "PyBytes_AsStringAndSize",
    "PyErr_Occurred", "PyErr_Fetch", "PyErr_Clear", "PyDict_New", "PyDict_SetItemString",
    "PyDict_GetItemString", "Py_CompileString", "PyEval_EvalCode", "_Py_NoneStruct",
};
static const char *OPTIONAL[] = {"Py_SetPythonHome", "Py_DecodeLocale"};

/* The loader (run once per process): imports an FMU's slave from the build's package in its resources. */
static const char LOADER[] =
    "import importlib, importlib.util, os, sys\n"
    "_seen = set()\n"
    "def _package(name, resources):\n"
    "    module = sys.modules.get(name)\n"
    "    if module is None:\n"
    "        folder = os.path.join(resources, name)\n"
    "        spec = importlib.util.spec_from_file_location(name, os.path.join(folder, '__init__.py'),\n"
    "                                                      submodule_search_locations=[folder])\n"
    "        if spec is None:\n"
    "            raise ImportError(f'no package {name} in {resources}')\n"
    "        module = importlib.util.module_from_spec(spec)\n"
    "        sys.modules[name] = module\n"
    "        try:\n"
    "            spec.loader.exec_module(module)\n"
    "        except BaseException:\n"
    "            del sys.modules[name]\n"
    "            raise\n"
    "    return module\n"
    "def _search_here_too(name, resources):\n"
    "    for qualified, module in list(sys.modules.items()):\n"
    "        path = getattr(module, '__path__', None)\n"
    "        if (qualified == name or qualified.startswith(name + '.')) and isinstance(path, list):\n"
    "            folder = os.path.join(resources, *qualified.split('.'))\n"
    "            if folder not in path and os.path.isdir(folder):\n"
    "                path.append(folder)\n"
    "def _bytecode(folder):\n"
    "    for where, folders, _ in os.walk(folder):\n"
    "        if 'pycache' in folders:\n"
    "            folders.remove('pycache')\n"
    "            try:\n"
    "                os.rename(os.path.join(where, 'pycache'), os.path.join(where, '__pycache__'))\n"
    "            except OSError:\n"
    "                pass\n"
    "def load(resources, identifier):\n"
    "    with open(os.path.join(resources, 'servo-line-slave.txt')) as f:\n"
    "        qualified = f.readline().strip()\n"
    "    name = qualified.split('.')[0]\n"
    "    if (name, resources) not in _seen:\n"
    "        _bytecode(os.path.join(resources, name))\n"
    "        _package(name, resources)\n"
    "        _search_here_too(name, resources)\n"
    "        _seen.add((name, resources))\n"
    "    module = importlib.import_module(qualified)\n"
    "    base = importlib.import_module(name + '.pythonfmu').Fmi2Slave\n"
    "    found = [c for c in vars(module).values() if isinstance(c, type) and issubclass(c, base)\n"
    "             and c.__module__ == module.__name__]\n"
    "    named = [c for c in found if c.__name__ == identifier]\n"
    "    if not (named or found):\n"
    "        raise ImportError(f'{module.__name__} defines no Fmi2Slave')\n"
    "    return (named or found)[0]\n";

static void *libpython = NULL;
static int python_ready = 0;
static PyObject *loader_globals = NULL;

static int resolve(void *handle, char *why, size_t n) {
    size_t i;
    void **slots = (void **)&py;
    size_t required = sizeof REQUIRED / sizeof REQUIRED[0];
    for (i = 0; i < required; i++) {
        slots[i] = dlsym(handle, REQUIRED[i]);
        if (slots[i] == NULL) {
            snprintf(why, n, "the Python library has no %s (a Python 3.8 or newer is needed)", REQUIRED[i]);
            return -1;
        }
    }
    for (i = 0; i < sizeof OPTIONAL / sizeof OPTIONAL[0]; i++) slots[required + i] = dlsym(handle, OPTIONAL[i]);
    return 0;
}

/* ---- where Python is ----------------------------------------------------------------------- */

typedef struct {
    char library[4096];
    char home[4096];
    char paths[8][4096];
    int npaths;
    char source[4200];
} PythonConfig;

static void chomp(char *s) {
    size_t n = strlen(s);
    while (n > 0 && (s[n - 1] == '\n' || s[n - 1] == '\r')) s[--n] = '\0';
}

static void parse_config_line(PythonConfig *config, char *line) {
    chomp(line);
    if (strncmp(line, "library=", 8) == 0) {
        snprintf(config->library, sizeof config->library, "%s", line + 8);
    } else if (strncmp(line, "home=", 5) == 0) {
        snprintf(config->home, sizeof config->home, "%s", line + 5);
    } else if (strncmp(line, "path=", 5) == 0 && config->npaths < 8) {
        snprintf(config->paths[config->npaths++], sizeof config->paths[0], "%s", line + 5);
    }
}

/* The same key=value lines resources/servo-line-python.txt holds, asked of another Python. */
static const char ASK[] =
    "import os, sys, sysconfig\n"
    "d = sysconfig.get_config_var\n"
    "print('library=' + os.path.join(d('LIBDIR') or '', d('INSTSONAME') or d('LDLIBRARY') or ''))\n"
    "print('home=' + sys.base_prefix)\n"
    "seen = set()\n"
    "for m in ('numpy', 'scipy'):\n"
    "    try:\n"
    "        p = os.path.dirname(os.path.dirname(__import__(m).__file__))\n"
    "    except ImportError:\n"
    "        continue\n"
    "    if p not in seen:\n"
    "        seen.add(p); print('path=' + p)\n";

/* Run executable -c ASK and read its answer (popen, with the script in a temporary file). */
static int query_python(const char *executable, PythonConfig *config, char *why, size_t n) {
    char script_path[] = "/tmp/servo-line-python-XXXXXX";
    char command[9000], line[4200];
    FILE *pipe, *script;
    int fd, status;
    const char *c;
    size_t k = 0;
    fd = mkstemp(script_path);
    if (fd < 0 || (script = fdopen(fd, "w")) == NULL) {
        snprintf(why, n, "cannot write a temporary file to ask %s=%s", ENV_PYTHON, executable);
        return -1;
    }
    fputs(ASK, script);
    fclose(script);
    command[k++] = '\'';
    for (c = executable; *c && k < 4200; c++) {
        if (*c == '\'') {
            memcpy(command + k, "'\\''", 4);
            k += 4;
        } else {
            command[k++] = *c;
        }
    }
    snprintf(command + k, sizeof command - k, "' -I '%s' 2>/dev/null", script_path);
    pipe = popen(command, "r");
    if (pipe == NULL) {
        remove(script_path);
        snprintf(why, n, "cannot run %s=%s", ENV_PYTHON, executable);
        return -1;
    }
    while (fgets(line, sizeof line, pipe) != NULL) parse_config_line(config, line);
    status = pclose(pipe);
    remove(script_path);
    if (status != 0 || config->library[0] == '\0') {
        snprintf(why, n, "%s=%s is not a Python 3 interpreter that answers (it exited with status %d)", ENV_PYTHON,
                 executable, status);
        return -1;
    }
    snprintf(config->source, sizeof config->source, "%s=%s", ENV_PYTHON, executable);
    return 0;
}

static int read_config(const char *resources, PythonConfig *config, char *why, size_t n) {
    char path[4200], line[4200];
    FILE *f;
    snprintf(path, sizeof path, "%s/%s", resources, CONFIG_FILE);
    f = fopen(path, "r");
    if (f == NULL) {
        snprintf(why, n, "the FMU has no %s (it records the Python it was built with)", path);
        return -1;
    }
    while (fgets(line, sizeof line, f) != NULL) parse_config_line(config, line);
    fclose(f);
    snprintf(config->source, sizeof config->source, "the Python recorded in %s", path);
    return 0;
}

static void set_home(const char *home) {
    if (py.Py_SetPythonHome != NULL && py.Py_DecodeLocale != NULL) {
        wchar_t *wide = py.Py_DecodeLocale(home, NULL); /* kept: Python holds on to it */
        if (wide != NULL) {
            py.Py_SetPythonHome(wide);
            return;
        }
    }
    setenv("PYTHONHOME", home, 1);
}

/* Make Python usable in this process; 0, or -1 with the reason in why. */
static int ensure_python(const char *resources, char *why, size_t n) {
    int (*initialized)(void);
    PythonConfig config;
    const char *chosen;
    if (python_ready) return 0;
    memset(&config, 0, sizeof config);

    initialized = (int (*)(void))dlsym(RTLD_DEFAULT, "Py_IsInitialized");
    if (initialized != NULL && initialized()) { /* a host that runs Python: use it */
        if (resolve(RTLD_DEFAULT, why, n) != 0) return -1;
        python_ready = 1;
        return 0;
    }
    chosen = getenv(ENV_PYTHON);
    if (chosen != NULL && chosen[0] != '\0') {
        if (query_python(chosen, &config, why, n) != 0) return -1;
    } else if (read_config(resources, &config, why, n) != 0) {
        return -1;
    }
    libpython = dlopen(config.library, RTLD_NOW | RTLD_GLOBAL);
    if (libpython == NULL) {
        const char *error = dlerror();
        snprintf(why, n, "cannot load the Python library %s (%s): %s", config.library, config.source,
                 error ? error : "unknown error");
        return -1;
    }
    if (resolve(libpython, why, n) != 0) return -1;
    if (!py.Py_IsInitialized()) {
        PythonConfig *c = &config;
        int i;
        PyGILState_STATE gil;
        PyObject *sys, *path;
        (void)gil;
        if (c->home[0] != '\0') set_home(c->home);
        py.Py_InitializeEx(0); /* no signal handlers: the host's stay */
        if (!py.Py_IsInitialized()) {
            snprintf(why, n, "the Python of %s did not start", config.source);
            return -1;
        }
        sys = py.PyImport_ImportModule("sys");
        path = sys ? py.PyObject_GetAttrString(sys, "path") : NULL;
        for (i = 0; path != NULL && i < c->npaths; i++) {
            PyObject *entry = py.PyUnicode_FromString(c->paths[i]);
            PyObject *append = py.PyObject_GetAttrString(path, "append");
            PyObject *args = py.PyTuple_New(1);
            PyObject *done;
            py.PyTuple_SetItem(args, 0, entry);
            done = py.PyObject_CallObject(append, args);
            if (done) py.Py_DecRef(done);
            py.Py_DecRef(args);
            py.Py_DecRef(append);
        }
        if (path) py.Py_DecRef(path);
        if (sys) py.Py_DecRef(sys);
        py.PyErr_Clear();
        py.PyEval_SaveThread(); /* release the GIL: every entry point takes it */
    }
    python_ready = 1;
    return 0;
}

/* ---- instances ------------------------------------------------------------------------------ */

#define CACHE 16

/* The model's compiled step (the slave's _kernel_table(), models/interface.py Model.kernel), once
 * initialisation has ended: fmi2DoStep calls it, and fmi2SetReal/fmi2GetReal of the model's inputs
 * and outputs read and write its variables, without Python and without the GIL. A code other than 0
 * from the step hands it to the slave's _after_kernel_step (with the GIL), which reports it as
 * do_step does. owner holds the model while the addresses are in use (NULL: Python answers all). */
typedef struct {
    PyObject *owner;
    int (*step)(void *model, double t, double h);
    void (*refresh)(void *model);
    void *model;
    double **address; /* by value reference; NULL where Python answers */
    size_t size;
} Kernel;

typedef struct {
    fmi2ValueReference *vr;
    size_t n;
    PyObject *list;
} VrList;

typedef struct {
    char *name;
    char *identifier;
    char *resources;
    fmi2CallbackFunctions callbacks;
    int logging_on;
    int visible;
    PyObject *cls;
    PyObject *slave;
    PyObject *queue;
    PyObject *get_real, *set_real, *get_integer, *set_integer, *get_boolean, *set_boolean, *get_string,
        *set_string, *do_step;
    VrList cache[CACHE];
    int next;
    char **strings;
    size_t nstrings;
    Kernel kernel;
    int phase;             /* the state of FMI 2.0's calling sequence (Phase, below) */
    double last_time;      /* the end of the last step taken (fmi2LastSuccessfulTime) */
    int wants_to_stop;     /* a step was refused (fmi2Terminated) */
} Component;

/* ---- FMI 2.0's calling sequence --------------------------------------------------------------
 * The states of the standard's co-simulation state machine (FMI 2.0.4, section 4.2.4) an instance
 * can be in here (fmi2DoStep is never asynchronous: no stepInProgress, no stepCanceled), and which
 * of them each function may be called in. A call out of order changes nothing and returns
 * fmi2Error, saying what was called, in which state, and where it may be. */
typedef enum {
    INSTANTIATED = 1,
    INITIALIZATION_MODE = 2,
    STEP_COMPLETE = 4,
    STEP_FAILED = 8,
    TERMINATED = 16,
    ERROR_STATE = 32,
    FATAL_STATE = 64
} Phase;

#define PHASES 7
#define ANY_PHASE (INSTANTIATED | INITIALIZATION_MODE | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR_STATE)
#define READABLE (INITIALIZATION_MODE | STEP_COMPLETE | STEP_FAILED | TERMINATED | ERROR_STATE)
#define WRITABLE (INSTANTIATED | INITIALIZATION_MODE | STEP_COMPLETE)
#define STATUS_READABLE (STEP_COMPLETE | STEP_FAILED | TERMINATED)

static const char *PHASE_NAMES[PHASES] = {"instantiated", "initialization mode", "step complete", "step failed",
                                          "terminated", "error", "fatal"};

static void say(const fmi2CallbackFunctions *cb, const char *name, fmi2Status status, const char *category,
                const char *message) {
    if (cb != NULL && cb->logger != NULL) {
        cb->logger(cb->componentEnvironment, name ? name : HERE, status, category, "%s", message);
    } else {
        fprintf(stderr, "%s %s: %s\n", HERE, name ? name : "", message);
    }
}

static void logf_(Component *c, fmi2Status status, const char *format, ...) {
    char message[8192];
    va_list args;
    va_start(args, format);
    vsnprintf(message, sizeof message, format, args);
    va_end(args);
    say(c ? &c->callbacks : NULL, c ? c->name : NULL, status, status >= fmi2Error ? "logStatusError" : "logAll",
        message);
}

static const char *phase_name(int phase) {
    int i;
    for (i = 0; i < PHASES; i++) {
        if (phase == 1 << i) return PHASE_NAMES[i];
    }
    return "unknown";
}

/* Whether c may take `function` in its state (one of `phases`); if not, logged (fmi2Error). */
static int in_phase(Component *c, const char *function, int phases) {
    char allowed[256] = "";
    size_t used = 0;
    int i;
    if (c == NULL) return 0;
    if (c->phase & phases) return 1;
    for (i = 0; i < PHASES; i++) {
        if (phases & (1 << i)) {
            used += (size_t)snprintf(allowed + used, sizeof allowed - used, "%s%s", used ? ", " : "", PHASE_NAMES[i]);
            if (used >= sizeof allowed) break;
        }
    }
    logf_(c, fmi2Error, "%s may not be called in the state '%s' (FMI 2.0 allows it in: %s)", function,
          phase_name(c->phase), allowed);
    return 0;
}

/* The state after a call that returned `status`: `next` if it succeeded, error or fatal if it
 * failed so, else unchanged; the status. */
static fmi2Status moved(Component *c, fmi2Status status, int next) {
    if (c == NULL) return status;
    if (status <= fmi2Warning && next) c->phase = next;
    if (status == fmi2Error) c->phase = ERROR_STATE;
    if (status == fmi2Fatal) c->phase = FATAL_STATE;
    return status;
}

static char *copy(const char *s) {
    size_t n = strlen(s) + 1;
    char *d = malloc(n);
    if (d) memcpy(d, s, n);
    return d;
}

/* The message of the pending Python exception (cleared), "Type: message", into out. */
static void exception_text(char *out, size_t n) {
    PyObject *type = NULL, *value = NULL, *tb = NULL, *name = NULL, *text = NULL, *utf8 = NULL;
    char *s = NULL, *t = NULL;
    Py_ssize_t len = 0;
    py.PyErr_Fetch(&type, &value, &tb);
    if (type) name = py.PyObject_GetAttrString(type, "__name__");
    if (value) text = py.PyObject_Str(value);
    snprintf(out, n, "unknown error");
    if (name && (utf8 = py.PyUnicode_AsUTF8String(name)) && py.PyBytes_AsStringAndSize(utf8, &t, &len) == 0) {
        snprintf(out, n, "%s", t);
    }
    if (utf8) py.Py_DecRef(utf8);
    utf8 = NULL;
    if (text && (utf8 = py.PyUnicode_AsUTF8String(text)) && py.PyBytes_AsStringAndSize(utf8, &s, &len) == 0 &&
        s[0]) {
        size_t used = strlen(out);
        snprintf(out + used, n - used, ": %s", s);
    }
    if (utf8) py.Py_DecRef(utf8);
    if (name) py.Py_DecRef(name);
    if (text) py.Py_DecRef(text);
    if (type) py.Py_DecRef(type);
    if (value) py.Py_DecRef(value);
    if (tb) py.Py_DecRef(tb);
    py.PyErr_Clear();
}

/* Forward what the slave logged (its log_queue) to the host's logger, then empty the queue. */
static void flush_log(Component *c) {
    Py_ssize_t i, n;
    if (c->queue == NULL) return;
    n = py.PyList_Size(c->queue);
    if (n <= 0) return;
    for (i = 0; i < n; i++) {
        PyObject *entry = py.PySequence_GetItem(c->queue, i);
        PyObject *status = entry ? py.PyObject_GetAttrString(entry, "status") : NULL;
        PyObject *msg = entry ? py.PyObject_GetAttrString(entry, "msg") : NULL;
        PyObject *category = entry ? py.PyObject_GetAttrString(entry, "category") : NULL;
        PyObject *msg8 = msg ? py.PyUnicode_AsUTF8String(msg) : NULL;
        PyObject *cat8 = category ? py.PyUnicode_AsUTF8String(category) : NULL; /* None: no category */
        char *m = NULL, *k = NULL;
        Py_ssize_t len;
        long level = status ? py.PyLong_AsLong(status) : 0;
        if (msg8) py.PyBytes_AsStringAndSize(msg8, &m, &len);
        if (cat8) py.PyBytes_AsStringAndSize(cat8, &k, &len);
        py.PyErr_Clear();
        if (m != NULL && (level >= fmi2Warning || c->logging_on)) {
            /* the slave writes FMI messages, printf formats with '%%' for '%' */
            if (c->callbacks.logger != NULL) {
                c->callbacks.logger(c->callbacks.componentEnvironment, c->name, (fmi2Status)level,
                                    k ? k : "logAll", m);
            } else {
                fprintf(stderr, "%s %s: %s\n", HERE, c->name, m);
            }
        }
        if (msg8) py.Py_DecRef(msg8);
        if (cat8) py.Py_DecRef(cat8);
        if (msg) py.Py_DecRef(msg);
        if (category) py.Py_DecRef(category);
        if (status) py.Py_DecRef(status);
        if (entry) py.Py_DecRef(entry);
    }
    py.PyList_SetSlice(c->queue, 0, n, NULL);
    py.PyErr_Clear();
}

static PyObject *method(Component *c, const char *name) {
    PyObject *m = py.PyObject_GetAttrString(c->slave, name);
    if (m == NULL) py.PyErr_Clear();
    return m;
}

static void release_kernel(Component *c) {
    if (c->kernel.owner != NULL) py.Py_DecRef(c->kernel.owner);
    free(c->kernel.address);
    memset(&c->kernel, 0, sizeof c->kernel);
}

/* Take the slave's kernel (with the GIL held), after initialisation ends or a state is set;
 * without one (the pure path, or a slave of pythonfmu's layout) Python answers every call. */
static void bind_kernel(Component *c) {
    PyObject *fn, *table, *item, *list;
    Py_ssize_t k, n;
    release_kernel(c);
    fn = method(c, "_kernel_table");
    table = fn ? py.PyObject_CallObject(fn, NULL) : NULL;
    if (fn) py.Py_DecRef(fn);
    if (table == NULL || table == py.None || py.PySequence_Size(table) != 5) {
        py.PyErr_Clear();
        if (table) py.Py_DecRef(table);
        return;
    }
    item = py.PySequence_GetItem(table, 3);
    c->kernel.size = item ? (size_t)py.PyLong_AsLong(item) : 0;
    if (item) py.Py_DecRef(item);
    list = py.PySequence_GetItem(table, 4);
    n = list ? py.PySequence_Size(list) : -1;
    c->kernel.address = n >= 0 && c->kernel.size > 0 ? calloc(c->kernel.size, sizeof(double *)) : NULL;
    for (k = 0; c->kernel.address != NULL && k + 1 < n; k += 2) {
        PyObject *vr = py.PySequence_GetItem(list, k), *at = py.PySequence_GetItem(list, k + 1);
        long index = vr ? py.PyLong_AsLong(vr) : -1;
        if (index >= 0 && (size_t)index < c->kernel.size && at) c->kernel.address[index] = (double *)py.PyLong_AsLong(at);
        if (vr) py.Py_DecRef(vr);
        if (at) py.Py_DecRef(at);
    }
    if (list) py.Py_DecRef(list);
    item = py.PySequence_GetItem(table, 0);
    c->kernel.step = item ? (int (*)(void *, double, double))py.PyLong_AsLong(item) : NULL;
    if (item) py.Py_DecRef(item);
    item = py.PySequence_GetItem(table, 1);
    c->kernel.refresh = item ? (void (*)(void *))py.PyLong_AsLong(item) : NULL;
    if (item) py.Py_DecRef(item);
    item = py.PySequence_GetItem(table, 2);
    c->kernel.model = item;
    if (item) py.Py_DecRef(item); /* the table holds it */
    if (py.PyErr_Occurred() || c->kernel.address == NULL || !c->kernel.step || !c->kernel.refresh || !item) {
        py.PyErr_Clear();
        py.Py_DecRef(table);
        free(c->kernel.address);
        memset(&c->kernel, 0, sizeof c->kernel);
        return;
    }
    c->kernel.owner = table;
}

/* The variables of vr[] in the kernel, or NULL if Python must answer (one of them is not). */
static int kernel_has(const Component *c, const fmi2ValueReference vr[], size_t n) {
    size_t k;
    if (c == NULL || c->kernel.owner == NULL || (n > 0 && vr == NULL)) return 0;
    for (k = 0; k < n; k++) {
        if (vr[k] >= c->kernel.size || c->kernel.address[vr[k]] == NULL) return 0;
    }
    return 1;
}

static void release_slave(Component *c) {
    int i;
    release_kernel(c);
    PyObject **held[] = {&c->slave, &c->queue, &c->get_real, &c->set_real, &c->get_integer, &c->set_integer,
                         &c->get_boolean, &c->set_boolean, &c->get_string, &c->set_string, &c->do_step};
    for (i = 0; i < (int)(sizeof held / sizeof held[0]); i++) {
        if (*held[i] != NULL) py.Py_DecRef(*held[i]);
        *held[i] = NULL;
    }
    for (i = 0; i < CACHE; i++) {
        if (c->cache[i].list) py.Py_DecRef(c->cache[i].list);
        free(c->cache[i].vr);
        c->cache[i].list = NULL;
        c->cache[i].vr = NULL;
        c->cache[i].n = 0;
    }
}

/* A new slave object from the class (instantiation and fmi2Reset); 0 or -1 (logged). */
static int make_slave(Component *c) {
    PyObject *args = py.PyTuple_New(0), *kwargs = py.PyDict_New(), *value;
    char why[4096];
    value = py.PyUnicode_FromString(c->name);
    py.PyDict_SetItemString(kwargs, "instance_name", value);
    py.Py_DecRef(value);
    value = py.PyUnicode_FromString(c->resources);
    py.PyDict_SetItemString(kwargs, "resources", value);
    py.Py_DecRef(value);
    value = py.PyBool_FromLong(c->visible);
    py.PyDict_SetItemString(kwargs, "visible", value);
    py.Py_DecRef(value);
    c->slave = py.PyObject_Call(c->cls, args, kwargs);
    py.Py_DecRef(args);
    py.Py_DecRef(kwargs);
    if (c->slave == NULL) {
        exception_text(why, sizeof why);
        logf_(c, fmi2Fatal, "cannot create the slave %s: %s", c->identifier, why);
        return -1;
    }
    c->queue = method(c, "log_queue");
    c->get_real = method(c, "get_real");
    c->set_real = method(c, "set_real");
    c->get_integer = method(c, "get_integer");
    c->set_integer = method(c, "set_integer");
    c->get_boolean = method(c, "get_boolean");
    c->set_boolean = method(c, "set_boolean");
    c->get_string = method(c, "get_string");
    c->set_string = method(c, "set_string");
    c->do_step = method(c, "do_step");
    flush_log(c);
    return 0;
}

/* The slave class of this FMU (its module imported once per process and build). */
static PyObject *slave_class(Component *c, char *why, size_t n) {
    PyObject *load, *args, *cls;
    if (loader_globals == NULL) {
        PyObject *code, *builtins, *done;
        loader_globals = py.PyDict_New();
        builtins = py.PyImport_ImportModule("builtins");
        py.PyDict_SetItemString(loader_globals, "__builtins__", builtins);
        py.Py_DecRef(builtins);
        code = py.Py_CompileString(LOADER, "<servo-line FMU loader>", PY_FILE_INPUT);
        done = code ? py.PyEval_EvalCode(code, loader_globals, loader_globals) : NULL;
        if (code) py.Py_DecRef(code);
        if (done == NULL) {
            exception_text(why, n);
            py.Py_DecRef(loader_globals);
            loader_globals = NULL;
            return NULL;
        }
        py.Py_DecRef(done);
    }
    load = py.PyDict_GetItemString(loader_globals, "load"); /* borrowed */
    args = py.PyTuple_New(2);
    py.PyTuple_SetItem(args, 0, py.PyUnicode_FromString(c->resources));
    py.PyTuple_SetItem(args, 1, py.PyUnicode_FromString(c->identifier));
    cls = py.PyObject_CallObject(load, args);
    py.Py_DecRef(args);
    if (cls == NULL) exception_text(why, n);
    return cls;
}

static int hex(int ch) {
    if (ch >= '0' && ch <= '9') return ch - '0';
    if (ch >= 'a' && ch <= 'f') return ch - 'a' + 10;
    if (ch >= 'A' && ch <= 'F') return ch - 'A' + 10;
    return -1;
}

/* The folder a file URI names (file:///a/b, file:/a/b, or a plain path), percent-decoded. */
static char *uri_path(const char *uri) {
    const char *s = uri;
    char *out, *o;
    size_t n;
    if (strncmp(s, "file://", 7) == 0) {
        s += 7;
        if (*s != '/') { /* file://host/path: only localhost */
            const char *slash = strchr(s, '/');
            s = slash ? slash : s + strlen(s);
        }
    } else if (strncmp(s, "file:", 5) == 0) {
        s += 5;
    }
    n = strlen(s);
    out = o = malloc(n + 1);
    if (out == NULL) return NULL;
    while (*s) {
        if (s[0] == '%' && hex(s[1]) >= 0 && hex(s[2]) >= 0) {
            *o++ = (char)(hex(s[1]) * 16 + hex(s[2]));
            s += 3;
        } else {
            *o++ = *s++;
        }
    }
    while (o > out + 1 && o[-1] == '/') o--;
    *o = '\0';
    return out;
}

/* The model identifier: the name this library was loaded as (binaries/linux64/<id>.so). */
static void identifier_of(char *out, size_t n) {
    Dl_info info;
    const char *base, *dot;
    snprintf(out, n, "unknown");
    if (dladdr((void *)&identifier_of, &info) == 0 || info.dli_fname == NULL) return;
    base = strrchr(info.dli_fname, '/');
    base = base ? base + 1 : info.dli_fname;
    dot = strrchr(base, '.');
    snprintf(out, n, "%.*s", (int)(dot ? (size_t)(dot - base) : strlen(base)), base);
}

static void free_component(Component *c) {
    size_t i;
    if (c == NULL) return;
    for (i = 0; i < c->nstrings; i++) free(c->strings[i]);
    free(c->strings);
    free(c->name);
    free(c->identifier);
    free(c->resources);
    free(c);
}

/* ---- the FMI 2.0 functions -------------------------------------------------------------------- */

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    char why[8192], identifier[256];
    Component *c;
    PyGILState_STATE gil;
    const char *name = instanceName ? instanceName : "";
    if (fmuType != fmi2CoSimulation) {
        say(functions, name, fmi2Error, "logStatusError", "this FMU supports co-simulation only");
        return NULL;
    }
    if (fmuResourceLocation == NULL || fmuGUID == NULL) {
        say(functions, name, fmi2Error, "logStatusError", "fmi2Instantiate needs the GUID and the resource location");
        return NULL;
    }
    c = calloc(1, sizeof *c);
    if (c == NULL) return NULL;
    identifier_of(identifier, sizeof identifier);
    c->name = copy(name);
    c->identifier = copy(identifier);
    c->resources = uri_path(fmuResourceLocation);
    c->visible = visible;
    c->logging_on = loggingOn;
    if (functions != NULL) c->callbacks = *functions;
    if (c->name == NULL || c->identifier == NULL || c->resources == NULL) {
        free_component(c);
        return NULL;
    }
    if (ensure_python(c->resources, why, sizeof why) != 0) {
        char message[9000];
        snprintf(message, sizeof message,
                 "%s: no usable Python: %s. The FMU runs its model in Python 3 with numpy (and scipy for a Line "
                 "with unsteady friction): set %s to such a Python interpreter (e.g. %s=/usr/bin/python3), or "
                 "rebuild the FMU with it (python build_fmus.py)", identifier, why, ENV_PYTHON, ENV_PYTHON);
        say(&c->callbacks, c->name, fmi2Error, "logStatusError", message);
        if (c->callbacks.logger != NULL) fprintf(stderr, "%s %s: %s\n", HERE, c->name, message);
        free_component(c);
        return NULL;
    }
    gil = py.PyGILState_Ensure();
    c->cls = slave_class(c, why, sizeof why);
    if (c->cls == NULL) {
        logf_(c, fmi2Error, "%s: cannot load its Python code from %s: %s", identifier, c->resources, why);
        py.PyGILState_Release(gil);
        free_component(c);
        return NULL;
    }
    if (make_slave(c) != 0) {
        release_slave(c);
        py.Py_DecRef(c->cls);
        py.PyGILState_Release(gil);
        free_component(c);
        return NULL;
    }
    py.PyGILState_Release(gil);
    c->phase = INSTANTIATED;
    return c;
}

void fmi2FreeInstance(fmi2Component component) {
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    if (c == NULL) return;
    gil = py.PyGILState_Ensure();
    flush_log(c);
    release_slave(c);
    if (c->cls) py.Py_DecRef(c->cls);
    py.PyGILState_Release(gil);
    free_component(c);
}

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t n, const fmi2String categories[]) {
    Component *c = (Component *)component;
    (void)n;
    (void)categories;
    if (!in_phase(c, "fmi2SetDebugLogging", ANY_PHASE)) return fmi2Error;
    c->logging_on = loggingOn;
    return fmi2OK;
}

/* Whether a get or set of n values may go on: in one of `phases`, with the arrays it needs. */
static int may_access(Component *c, const char *what, int phases, const fmi2ValueReference vr[], size_t n,
                      const void *values) {
    if (!in_phase(c, what, phases) || c->slave == NULL) return 0;
    if (n > 0 && (vr == NULL || values == NULL)) {
        logf_(c, fmi2Error, "%s: %lu values with no value reference or value array (NULL)", what, (unsigned long)n);
        return 0;
    }
    return 1;
}

/* Call fn(args) (a new reference to args is taken over); the result or NULL (logged as an
 * error naming `what`). The GIL is held by the caller. */
static PyObject *call(Component *c, const char *what, PyObject *fn, PyObject *args) {
    PyObject *result;
    char why[8192];
    if (fn == NULL) {
        logf_(c, fmi2Error, "%s: the slave has no such method", what);
        if (args) py.Py_DecRef(args);
        return NULL;
    }
    result = py.PyObject_CallObject(fn, args);
    if (args) py.Py_DecRef(args);
    if (result == NULL) {
        exception_text(why, sizeof why); /* first: no Python call may run with an exception pending */
        flush_log(c);
        logf_(c, fmi2Error, "%s failed: %s", what, why);
        return NULL;
    }
    flush_log(c);
    return result;
}

static fmi2Status call_method(Component *c, const char *name, PyObject *args) {
    PyGILState_STATE gil;
    PyObject *fn, *result;
    if (c == NULL || c->slave == NULL) return fmi2Error;
    gil = py.PyGILState_Ensure();
    fn = method(c, name);
    result = call(c, name, fn, args);
    if (fn) py.Py_DecRef(fn);
    if (result) py.Py_DecRef(result);
    py.PyGILState_Release(gil);
    return result ? fmi2OK : fmi2Error;
}

static PyObject *none(void) {
    py.Py_IncRef(py.None);
    return py.None;
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *args;
    fmi2Status status;
    if (!in_phase(c, "fmi2SetupExperiment", INSTANTIATED) || c->slave == NULL) return fmi2Error;
    gil = py.PyGILState_Ensure();
    args = py.PyTuple_New(3);
    py.PyTuple_SetItem(args, 0, py.PyFloat_FromDouble(startTime));
    py.PyTuple_SetItem(args, 1, stopTimeDefined ? py.PyFloat_FromDouble(stopTime) : none());
    py.PyTuple_SetItem(args, 2, toleranceDefined ? py.PyFloat_FromDouble(tolerance) : none());
    py.PyGILState_Release(gil);
    status = moved(c, call_method(c, "setup_experiment", args), 0);
    if (status == fmi2OK) c->last_time = startTime;
    return status;
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    Component *c = (Component *)component;
    if (!in_phase(c, "fmi2EnterInitializationMode", INSTANTIATED)) return fmi2Error;
    return moved(c, call_method(c, "enter_initialization_mode", NULL), INITIALIZATION_MODE);
}

static fmi2Status with_kernel(Component *c, fmi2Status status) {
    PyGILState_STATE gil;
    if (status != fmi2OK || c == NULL || c->slave == NULL) return status;
    gil = py.PyGILState_Ensure();
    bind_kernel(c);
    py.PyGILState_Release(gil);
    return status;
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    Component *c = (Component *)component;
    if (!in_phase(c, "fmi2ExitInitializationMode", INITIALIZATION_MODE)) return fmi2Error;
    return moved(c, with_kernel(c, call_method(c, "exit_initialization_mode", NULL)), STEP_COMPLETE);
}

fmi2Status fmi2Terminate(fmi2Component component) {
    Component *c = (Component *)component;
    if (!in_phase(c, "fmi2Terminate", STEP_COMPLETE | STEP_FAILED)) return fmi2Error;
    return moved(c, call_method(c, "terminate", NULL), TERMINATED);
}

fmi2Status fmi2Reset(fmi2Component component) {
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    int failed;
    if (!in_phase(c, "fmi2Reset", ANY_PHASE) || c->cls == NULL) return fmi2Error;
    gil = py.PyGILState_Ensure();
    release_slave(c);
    failed = make_slave(c);
    py.PyGILState_Release(gil);
    c->last_time = 0.0;
    c->wants_to_stop = 0;
    return moved(c, failed ? fmi2Fatal : fmi2OK, INSTANTIATED);
}

/* A Python tuple of the value references, kept per instance for vr arrays seen before (a master
 * asks for the same ones every step, and the slave keeps its fast accessor per tuple); a new
 * reference. */
static PyObject *vr_list(Component *c, const fmi2ValueReference vr[], size_t n) {
    int i;
    VrList *slot;
    PyObject *list;
    size_t k;
    for (i = 0; i < CACHE; i++) {
        VrList *e = &c->cache[i];
        if (e->list != NULL && e->n == n && memcmp(e->vr, vr, n * sizeof vr[0]) == 0) {
            py.Py_IncRef(e->list);
            return e->list;
        }
    }
    list = py.PyTuple_New((Py_ssize_t)n);
    if (list == NULL) return NULL;
    for (k = 0; k < n; k++) py.PyTuple_SetItem(list, (Py_ssize_t)k, py.PyLong_FromLong((long)vr[k]));
    slot = &c->cache[c->next];
    c->next = (c->next + 1) % CACHE;
    if (slot->list) py.Py_DecRef(slot->list);
    free(slot->vr);
    slot->vr = malloc(n * sizeof vr[0] + 1);
    if (slot->vr != NULL) {
        memcpy(slot->vr, vr, n * sizeof vr[0]);
        slot->n = n;
        slot->list = list;
        py.Py_IncRef(list);
    } else {
        slot->list = NULL;
        slot->n = 0;
    }
    return list;
}

typedef enum { REAL, INTEGER, BOOLEAN } Kind;

static fmi2Status get_values(Component *c, PyObject *fn, const char *what, const fmi2ValueReference vr[], size_t n,
                             void *values, Kind kind) {
    PyGILState_STATE gil;
    PyObject *args, *result, *item;
    size_t k;
    fmi2Status status = fmi2OK;
    if (!may_access(c, what, READABLE, vr, n, values)) return fmi2Error;
    if (n == 0) return fmi2OK;
    gil = py.PyGILState_Ensure();
    args = py.PyTuple_New(1);
    py.PyTuple_SetItem(args, 0, vr_list(c, vr, n));
    result = call(c, what, fn, args);
    if (result == NULL) {
        py.PyGILState_Release(gil);
        return fmi2Error;
    }
    if (py.PySequence_Size(result) != (Py_ssize_t)n) {
        py.PyErr_Clear();
        logf_(c, fmi2Error, "%s returned %ld values for %lu value references", what, (long)py.PySequence_Size(result),
              (unsigned long)n);
        py.Py_DecRef(result);
        py.PyGILState_Release(gil);
        return fmi2Error;
    }
    for (k = 0; k < n; k++) {
        item = py.PySequence_GetItem(result, (Py_ssize_t)k);
        if (kind == REAL) {
            ((fmi2Real *)values)[k] = py.PyFloat_AsDouble(item);
        } else if (kind == INTEGER) {
            ((fmi2Integer *)values)[k] = (fmi2Integer)py.PyLong_AsLong(item);
        } else {
            ((fmi2Boolean *)values)[k] = py.PyObject_IsTrue(item) > 0 ? fmi2True : fmi2False;
        }
        if (item) py.Py_DecRef(item);
    }
    if (py.PyErr_Occurred()) {
        char why[4096];
        exception_text(why, sizeof why);
        logf_(c, fmi2Error, "%s: a value is not a number: %s", what, why);
        status = fmi2Error;
    }
    py.Py_DecRef(result);
    py.PyGILState_Release(gil);
    return status;
}

static fmi2Status set_values(Component *c, PyObject *fn, const char *what, const fmi2ValueReference vr[], size_t n,
                             const void *values, Kind kind) {
    PyGILState_STATE gil;
    PyObject *args, *list, *result;
    size_t k;
    if (!may_access(c, what, WRITABLE, vr, n, values)) return fmi2Error;
    if (n == 0) return fmi2OK;
    gil = py.PyGILState_Ensure();
    list = py.PyList_New((Py_ssize_t)n);
    for (k = 0; k < n; k++) {
        PyObject *v = kind == REAL      ? py.PyFloat_FromDouble(((const fmi2Real *)values)[k])
                      : kind == INTEGER ? py.PyLong_FromLong((long)((const fmi2Integer *)values)[k])
                                        : py.PyBool_FromLong(((const fmi2Boolean *)values)[k] != fmi2False);
        py.PyList_SetItem(list, (Py_ssize_t)k, v);
    }
    args = py.PyTuple_New(2);
    py.PyTuple_SetItem(args, 0, vr_list(c, vr, n));
    py.PyTuple_SetItem(args, 1, list);
    result = call(c, what, fn, args);
    if (result) py.Py_DecRef(result);
    py.PyGILState_Release(gil);
    return result ? fmi2OK : fmi2Error;
}

fmi2Status fmi2GetReal(fmi2Component component, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    Component *c = (Component *)component;
    if (kernel_has(c, vr, n) && (c->phase & READABLE) && value != NULL) {
        size_t k;
        c->kernel.refresh(c->kernel.model);
        for (k = 0; k < n; k++) value[k] = *c->kernel.address[vr[k]];
        return fmi2OK;
    }
    return get_values(c, c ? c->get_real : NULL, "fmi2GetReal", vr, n, value, REAL);
}

fmi2Status fmi2GetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    Component *c = (Component *)component;
    return get_values(c, c ? c->get_integer : NULL, "fmi2GetInteger", vr, n, value, INTEGER);
}

fmi2Status fmi2GetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    Component *c = (Component *)component;
    return get_values(c, c ? c->get_boolean : NULL, "fmi2GetBoolean", vr, n, value, BOOLEAN);
}

fmi2Status fmi2SetReal(fmi2Component component, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    Component *c = (Component *)component;
    if (kernel_has(c, vr, n) && (c->phase & WRITABLE) && value != NULL) {
        size_t k;
        for (k = 0; k < n; k++) *c->kernel.address[vr[k]] = value[k];
        return fmi2OK;
    }
    return set_values(c, c ? c->set_real : NULL, "fmi2SetReal", vr, n, value, REAL);
}

fmi2Status fmi2SetInteger(fmi2Component component, const fmi2ValueReference vr[], size_t n,
                          const fmi2Integer value[]) {
    Component *c = (Component *)component;
    return set_values(c, c ? c->set_integer : NULL, "fmi2SetInteger", vr, n, value, INTEGER);
}

fmi2Status fmi2SetBoolean(fmi2Component component, const fmi2ValueReference vr[], size_t n,
                          const fmi2Boolean value[]) {
    Component *c = (Component *)component;
    return set_values(c, c ? c->set_boolean : NULL, "fmi2SetBoolean", vr, n, value, BOOLEAN);
}

fmi2Status fmi2GetString(fmi2Component component, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *args, *result;
    size_t k;
    fmi2Status status = fmi2OK;
    if (!may_access(c, "fmi2GetString", READABLE, vr, n, value)) return fmi2Error;
    if (n == 0) return fmi2OK;
    gil = py.PyGILState_Ensure();
    args = py.PyTuple_New(1);
    py.PyTuple_SetItem(args, 0, vr_list(c, vr, n));
    result = call(c, "fmi2GetString", c->get_string, args);
    if (result == NULL) {
        py.PyGILState_Release(gil);
        return fmi2Error;
    }
    for (k = 0; k < c->nstrings; k++) free(c->strings[k]); /* valid until the next call, as FMI allows */
    free(c->strings);
    c->strings = calloc(n, sizeof(char *));
    c->nstrings = c->strings ? n : 0;
    for (k = 0; k < c->nstrings; k++) {
        PyObject *item = py.PySequence_GetItem(result, (Py_ssize_t)k);
        PyObject *utf8 = item ? py.PyUnicode_AsUTF8String(item) : NULL;
        char *s = NULL;
        Py_ssize_t len;
        if (utf8 && py.PyBytes_AsStringAndSize(utf8, &s, &len) == 0) c->strings[k] = copy(s);
        value[k] = c->strings[k] ? c->strings[k] : "";
        if (c->strings[k] == NULL) status = fmi2Error;
        if (utf8) py.Py_DecRef(utf8);
        if (item) py.Py_DecRef(item);
    }
    py.PyErr_Clear();
    py.Py_DecRef(result);
    py.PyGILState_Release(gil);
    return status;
}

fmi2Status fmi2SetString(fmi2Component component, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *args, *list, *result;
    size_t k;
    if (!may_access(c, "fmi2SetString", WRITABLE, vr, n, value)) return fmi2Error;
    if (n == 0) return fmi2OK;
    gil = py.PyGILState_Ensure();
    list = py.PyList_New((Py_ssize_t)n);
    for (k = 0; k < n; k++) py.PyList_SetItem(list, (Py_ssize_t)k, py.PyUnicode_FromString(value[k] ? value[k] : ""));
    args = py.PyTuple_New(2);
    py.PyTuple_SetItem(args, 0, vr_list(c, vr, n));
    py.PyTuple_SetItem(args, 1, list);
    result = call(c, "fmi2SetString", c->set_string, args);
    if (result) py.Py_DecRef(result);
    py.PyGILState_Release(gil);
    return result ? fmi2OK : fmi2Error;
}

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *args, *result;
    int accepted;
    int code = 0;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (c != NULL && c->kernel.owner != NULL && c->phase == STEP_COMPLETE) {
        code = c->kernel.step(c->kernel.model, currentCommunicationPoint, communicationStepSize);
        if (code == 0) {
            c->last_time = currentCommunicationPoint + communicationStepSize;
            return fmi2OK;
        }
    } else if (!in_phase(c, "fmi2DoStep", STEP_COMPLETE) || c->slave == NULL) {
        return fmi2Error;
    }
    gil = py.PyGILState_Ensure();
    args = py.PyTuple_New(code ? 3 : 2);
    if (code) py.PyTuple_SetItem(args, 0, py.PyLong_FromLong(code));
    py.PyTuple_SetItem(args, code ? 1 : 0, py.PyFloat_FromDouble(currentCommunicationPoint));
    py.PyTuple_SetItem(args, code ? 2 : 1, py.PyFloat_FromDouble(communicationStepSize));
    if (code) {
        PyObject *after = method(c, "_after_kernel_step");
        result = call(c, "fmi2DoStep", after, args);
        if (after) py.Py_DecRef(after);
    } else {
        result = call(c, "fmi2DoStep", c->do_step, args);
    }
    if (result == NULL) {
        py.PyGILState_Release(gil);
        return moved(c, fmi2Error, 0);
    }
    accepted = py.PyObject_IsTrue(result);
    py.Py_DecRef(result);
    py.PyGILState_Release(gil);
    if (accepted > 0) {
        c->last_time = currentCommunicationPoint + communicationStepSize;
        return fmi2OK;
    }
    c->wants_to_stop = 1; /* a refused step is final: the slave said why; the master should terminate */
    c->phase = STEP_FAILED;
    return fmi2Discard;
}

fmi2Status fmi2CancelStep(fmi2Component c) {
    logf_((Component *)c, fmi2Error, "fmi2CancelStep: steps are never asynchronous here");
    return fmi2Error;
}

/* The fmi2Get*Status functions (FMI 2.0.4, section 4.2.3): after a step (taken or refused) or
 * fmi2Terminate, fmi2LastSuccessfulTime is the end of the last step taken and fmi2Terminated
 * whether a step was refused (then the master should terminate: the slave logged why). Steps are
 * never asynchronous, so fmi2DoStepStatus and fmi2PendingStatus have no answer: fmi2Discard. */
static int status_call(Component *c, const char *what, const void *value) {
    if (!in_phase(c, what, STATUS_READABLE)) return 0;
    if (value == NULL) {
        logf_(c, fmi2Error, "%s: no value to write to (NULL)", what);
        return 0;
    }
    return 1;
}

static fmi2Status no_status(Component *c, const char *what, fmi2StatusKind s) {
    static const char *kinds[] = {"fmi2DoStepStatus", "fmi2PendingStatus", "fmi2LastSuccessfulTime",
                                  "fmi2Terminated"};
    const char *kind = (int)s >= 0 && (int)s < 4 ? kinds[s] : "an unknown status kind";
    logf_(c, fmi2Discard, "%s(%s): no such status here (steps are never asynchronous; fmi2GetRealStatus gives "
          "fmi2LastSuccessfulTime, fmi2GetBooleanStatus fmi2Terminated)", what, kind);
    return fmi2Discard;
}

fmi2Status fmi2GetRealStatus(fmi2Component component, const fmi2StatusKind s, fmi2Real *value) {
    Component *c = (Component *)component;
    if (!status_call(c, "fmi2GetRealStatus", value)) return fmi2Error;
    if (s != fmi2LastSuccessfulTime) return no_status(c, "fmi2GetRealStatus", s);
    *value = c->last_time;
    return fmi2OK;
}

fmi2Status fmi2GetBooleanStatus(fmi2Component component, const fmi2StatusKind s, fmi2Boolean *value) {
    Component *c = (Component *)component;
    if (!status_call(c, "fmi2GetBooleanStatus", value)) return fmi2Error;
    if (s != fmi2Terminated) return no_status(c, "fmi2GetBooleanStatus", s);
    *value = c->wants_to_stop ? fmi2True : fmi2False;
    return fmi2OK;
}

/* The three that have nothing to give here differ only in the type of the value they would return. */
#define NO_STATUS_FUNCTION(name, type)                                                 \
    fmi2Status name(fmi2Component component, const fmi2StatusKind s, type *value) {    \
        Component *c = (Component *)component;                                          \
        if (!status_call(c, #name, value)) return fmi2Error;                            \
        return no_status(c, #name, s);                                                  \
    }
NO_STATUS_FUNCTION(fmi2GetStatus, fmi2Status)
NO_STATUS_FUNCTION(fmi2GetIntegerStatus, fmi2Integer)
NO_STATUS_FUNCTION(fmi2GetStringStatus, fmi2String)
#undef NO_STATUS_FUNCTION

fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr;
    (void)n;
    (void)order;
    (void)value;
    logf_((Component *)c, fmi2Error, "fmi2SetRealInputDerivatives: not supported (canInterpolateInputs is false)");
    return fmi2Error;
}

fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr;
    (void)n;
    (void)order;
    (void)value;
    logf_((Component *)c, fmi2Error, "fmi2GetRealOutputDerivatives: not supported (maxOutputDerivativeOrder is 0)");
    return fmi2Error;
}

fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference vUnknown[], size_t nUnknown,
                                        const fmi2ValueReference vKnown[], size_t nKnown, const fmi2Real dvKnown[],
                                        fmi2Real dvUnknown[]) {
    (void)vUnknown;
    (void)nUnknown;
    (void)vKnown;
    (void)nKnown;
    (void)dvKnown;
    (void)dvUnknown;
    logf_((Component *)c, fmi2Error, "fmi2GetDirectionalDerivative: not supported");
    return fmi2Error;
}

/* FMU state: the slave's own (a bytes object here), held as a Python reference. */
fmi2Status fmi2GetFMUstate(fmi2Component component, fmi2FMUstate *state) {
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *fn, *result;
    if (!in_phase(c, "fmi2GetFMUstate", ANY_PHASE) || c->slave == NULL || state == NULL) return fmi2Error;
    gil = py.PyGILState_Ensure();
    fn = method(c, "_get_fmu_state");
    result = call(c, "fmi2GetFMUstate", fn, NULL);
    if (fn) py.Py_DecRef(fn);
    if (result != NULL) {
        if (*state != NULL) py.Py_DecRef((PyObject *)*state); /* overwritten, as FMI says */
        *state = result;
    }
    py.PyGILState_Release(gil);
    return result ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SetFMUstate(fmi2Component component, fmi2FMUstate state) {
    Component *c = (Component *)component;
    PyObject *args, *fn, *started;
    PyGILState_STATE gil;
    fmi2Status status;
    if (!in_phase(c, "fmi2SetFMUstate", ANY_PHASE) || c->slave == NULL || state == NULL) return fmi2Error;
    gil = py.PyGILState_Ensure();
    args = py.PyTuple_New(1);
    py.Py_IncRef((PyObject *)state);
    py.PyTuple_SetItem(args, 0, (PyObject *)state);
    py.PyGILState_Release(gil);
    status = with_kernel(c, call_method(c, "_set_fmu_state", args));
    if (status != fmi2OK) return status;
    /* the state says whether initialisation had ended: then a step may follow; else the instance
     * is before it (in initialisation mode if it was there) */
    gil = py.PyGILState_Ensure();
    fn = method(c, "_fmu_state_started");
    started = fn ? py.PyObject_CallObject(fn, NULL) : NULL;
    if (started == NULL || py.PyObject_IsTrue(started) > 0) {
        c->phase = STEP_COMPLETE;
    } else if (c->phase != INITIALIZATION_MODE) {
        c->phase = INSTANTIATED;
    }
    if (fn) py.Py_DecRef(fn);
    if (started) py.Py_DecRef(started);
    py.PyErr_Clear();
    py.PyGILState_Release(gil);
    c->wants_to_stop = 0;
    return status;
}

fmi2Status fmi2FreeFMUstate(fmi2Component component, fmi2FMUstate *state) {
    PyGILState_STATE gil;
    if (!in_phase((Component *)component, "fmi2FreeFMUstate", ANY_PHASE)) return fmi2Error;
    if (state == NULL || *state == NULL) return fmi2OK;
    gil = py.PyGILState_Ensure();
    py.Py_DecRef((PyObject *)*state);
    py.PyGILState_Release(gil);
    *state = NULL;
    return fmi2OK;
}

/* The state as bytes, by the class's _fmu_state_to_bytes; a new reference or NULL. */
static PyObject *state_bytes(Component *c, fmi2FMUstate state) {
    PyObject *fn = py.PyObject_GetAttrString(c->cls, "_fmu_state_to_bytes"), *args = py.PyTuple_New(1);
    py.Py_IncRef((PyObject *)state);
    py.PyTuple_SetItem(args, 0, (PyObject *)state);
    return call(c, "fmi2SerializeFMUstate", fn, args);
}

fmi2Status fmi2SerializedFMUstateSize(fmi2Component component, fmi2FMUstate state, size_t *size) {
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *bytes;
    char *data;
    Py_ssize_t n = 0;
    if (!in_phase(c, "fmi2SerializedFMUstateSize", ANY_PHASE) || state == NULL || size == NULL) return fmi2Error;
    gil = py.PyGILState_Ensure();
    bytes = state_bytes(c, state);
    if (bytes != NULL && py.PyBytes_AsStringAndSize(bytes, &data, &n) == 0) *size = (size_t)n;
    if (bytes) py.Py_DecRef(bytes);
    py.PyErr_Clear();
    py.PyGILState_Release(gil);
    return bytes ? fmi2OK : fmi2Error;
}

fmi2Status fmi2SerializeFMUstate(fmi2Component component, fmi2FMUstate state, fmi2Byte serialized[], size_t size) {
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *bytes;
    char *data;
    Py_ssize_t n = 0;
    fmi2Status status = fmi2Error;
    if (!in_phase(c, "fmi2SerializeFMUstate", ANY_PHASE) || state == NULL || serialized == NULL) return fmi2Error;
    gil = py.PyGILState_Ensure();
    bytes = state_bytes(c, state);
    if (bytes != NULL && py.PyBytes_AsStringAndSize(bytes, &data, &n) == 0) {
        if ((size_t)n <= size) {
            memcpy(serialized, data, (size_t)n);
            status = fmi2OK;
        } else {
            logf_(c, fmi2Error, "fmi2SerializeFMUstate: the state has %ld bytes, the buffer %lu", (long)n,
                  (unsigned long)size);
        }
    }
    if (bytes) py.Py_DecRef(bytes);
    py.PyErr_Clear();
    py.PyGILState_Release(gil);
    return status;
}

fmi2Status fmi2DeSerializeFMUstate(fmi2Component component, const fmi2Byte serialized[], size_t size,
                                   fmi2FMUstate *state) {
    Component *c = (Component *)component;
    PyGILState_STATE gil;
    PyObject *fn, *args, *result;
    if (!in_phase(c, "fmi2DeSerializeFMUstate", ANY_PHASE) || serialized == NULL || state == NULL) return fmi2Error;
    gil = py.PyGILState_Ensure();
    fn = py.PyObject_GetAttrString(c->cls, "_fmu_state_from_bytes");
    args = py.PyTuple_New(1);
    py.PyTuple_SetItem(args, 0, py.PyBytes_FromStringAndSize(serialized, (Py_ssize_t)size));
    result = call(c, "fmi2DeSerializeFMUstate", fn, args);
    if (fn) py.Py_DecRef(fn);
    if (result != NULL) {
        if (*state != NULL) py.Py_DecRef((PyObject *)*state);
        *state = result;
    }
    py.PyGILState_Release(gil);
    return result ? fmi2OK : fmi2Error;
}
