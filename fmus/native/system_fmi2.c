/*
 * servo-line's system FMU: a scenario's whole system as one FMI 2.0 co-simulation FMU, whose
 * component FMUs it holds and runs (orchestrate export-fmu, orchestrator/exports/system_fmu.py).
 *
 * Layout. The export writes the system's own modelDescription.xml, this binary as
 * binaries/linux64/<modelIdentifier>.so, each component FMU it uses unpacked once under
 * resources/<folder>/ (modelDescription.xml, binaries/, resources/), and the configuration this
 * binary reads, resources/servo-line-system.txt: one item a line, words separated by spaces, each
 * word percent-escaped (a space is %20, a % is %25; the export escapes every byte outside the
 * printable ASCII range), a line starting with '#' a comment:
 *
 *     servo-line-system 1                                     the format (the first line)
 *     guid GUID                                               the system FMU's GUID
 *     step H                                                  the fixed internal step [s]
 *     component NAME IDENTIFIER GUID FOLDER                   a nested FMU instance, in stepping order
 *     variable VR TYPE CAUSALITY COMPONENT NESTED_VR NAME [=START]
 *     connection TYPE FROM FROM_VR TO TO_VR                   in the order they are carried over
 *
 * A variable is one of the system FMU's own (value references 1, 2, ... in order; 0 is `time`),
 * mapped onto the nested variable NESTED_VR of COMPONENT; TYPE is its FMI 2.0 type (Real,
 * Integer, Enumeration, Boolean, String: TYPES below says which get and set functions serve it,
 * an Enumeration the Integer ones), CAUSALITY `parameter` or `output`, START (after '=') the start
 * value set on the nested instance when it is instantiated and reset. Every problem of the file
 * is an error naming it and the line.
 *
 * Instantiation dlopen()s each component's binaries/linux64/<IDENTIFIER>.so (one instance of an
 * FMU type's library serves all its instances), resolves its FMI functions and instantiates it
 * with the resource location of its own folder and the host's callbacks: its messages reach the
 * host's logger under the system's instance name, prefixed "[component] ". A missing library, a
 * dlopen error, a missing function or a nested fmi2Instantiate that returns NULL is logged
 * (fmi2Error, naming the component and the cause) and fmi2Instantiate returns NULL after freeing
 * what it made: never an abort, an exit or a crash of the host.
 *
 * Stepping (the Jacobi exchange of orchestrator/core/master.py, as FMPy's container FMU 0.3.32
 * does it, so that results are the same bit for bit). At the end of initialisation the
 * connections are carried over once, in the configuration's order (the master's initialisation
 * order), then every nested instance leaves initialisation mode. fmi2DoStep(t, H) takes H as a
 * whole number n of fixed steps h (within MULTIPLE of n); each internal step steps every nested
 * instance from t_k = t0 + k h (the start time plus whole steps, never a sum) over h, from the
 * values set at the previous communication point, and then carries every connection over. A step
 * no longer than REMAINDER of h is a host's rounding remainder at the end of its run: fmi2OK and
 * nothing done, the system's time stays t0 + k h, which is what fmi2GetReal(time) then gives and
 * what the next fmi2DoStep's currentCommunicationPoint is checked against (within POINT of h, so
 * that a host that adds its steps up, t += H, still matches). Any other step is fmi2Error, with
 * both numbers. A nested fmi2Discard, fmi2Error or fmi2Fatal is logged with the component's name
 * and returned; a discarded step is final (fmi2Terminated).
 *
 * Calling sequence: every function checks the instance's state against the states FMI 2.0.4
 * (section 4.2.4) allows it in; a call out of order changes nothing and returns fmi2Error, saying
 * where it may be called; a NULL instance is fmi2Error. FMU states are not supported
 * (canGetAndSetFMUstate is false): those functions return fmi2Error with a message.
 *
 * C99, libc and libdl only; only the FMI functions are exported (-fvisibility=hidden).
 */
#define _POSIX_C_SOURCE 200809L
#include <dlfcn.h>
#include <stdarg.h>
#include <stddef.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "fmi2Functions.h"

/* libdl's functions bound to their oldest version, so that the binary loads with glibc before
 * 2.34 too (where dlopen moved into libc), as the component FMUs' binary does. */
#if defined(__x86_64__) && defined(__GLIBC__)
#define OLDEST_GLIBC(symbol) __asm__(".symver " #symbol "," #symbol "@GLIBC_2.2.5");
OLDEST_GLIBC(dlopen)
OLDEST_GLIBC(dlsym)
OLDEST_GLIBC(dlerror)
OLDEST_GLIBC(dlclose)
#endif

#define CONFIGURATION "servo-line-system.txt"
#define FORMAT "servo-line-system"
#define FORMAT_VERSION "1"
#define TIME_VR 0
#define REMAINDER 1e-9 /* a step at most this fraction of h is a rounding remainder: a no-op */
#define MULTIPLE 1e-9  /* a step within this fraction of n whole steps is n steps */
#define POINT 1e-3     /* the host's time may differ from t0 + k h by this fraction of h */
#define MOST_STEPS 1e15 /* the longest step, in fixed steps, that is counted */
#define WORDS 10

/* ---- values by FMI type ----------------------------------------------------------------------- */

typedef enum { REAL, INTEGER, BOOLEAN, STRING, KINDS } Kind;

/* A variable's FMI 2.0 type -> the get and set functions that serve it. */
static const struct {
    const char *type;
    Kind kind;
} TYPES[] = {{"Real", REAL}, {"Integer", INTEGER}, {"Enumeration", INTEGER}, {"Boolean", BOOLEAN}, {"String", STRING}};

static const char *const KIND_NAMES[KINDS] = {"Real", "Integer", "Boolean", "String"};
static const size_t KIND_SIZES[KINDS] = {sizeof(fmi2Real), sizeof(fmi2Integer), sizeof(fmi2Boolean),
                                         sizeof(fmi2String)};

typedef union {
    fmi2Real real;
    fmi2Integer integer;
    fmi2Boolean boolean;
    fmi2String string;
} Value;

/* ---- what the system is made of ------------------------------------------------------------- */

/* The nested FMU functions this binary calls, each resolved by its FMI name. */
#define NESTED_CALLS(X)                                                                               \
    X(Instantiate) X(FreeInstance) X(SetDebugLogging) X(SetupExperiment) X(EnterInitializationMode)  \
    X(ExitInitializationMode) X(Terminate) X(Reset) X(GetReal) X(GetInteger) X(GetBoolean)            \
    X(GetString) X(SetReal) X(SetInteger) X(SetBoolean) X(SetString) X(DoStep)

typedef struct {
#define SLOT(call) fmi2##call##TYPE *call;
    NESTED_CALLS(SLOT)
#undef SLOT
} Calls;

static const struct {
    const char *name;
    size_t offset;
} CALL_SLOTS[] = {
#define ENTRY(call) {"fmi2" #call, offsetof(Calls, call)},
    NESTED_CALLS(ENTRY)
#undef ENTRY
};

typedef struct Container Container;

typedef struct {
    Container *owner;
    char *name, *identifier, *guid, *folder;
    void *library;
    Calls fmi;
    fmi2CallbackFunctions callbacks; /* its own: the logger says which component speaks */
    fmi2Component instance;
} Nested;

typedef struct {
    char *name;
    Kind kind;
    int parameter; /* a parameter (set until initialisation ends); else an output (read only) */
    size_t nested;
    fmi2ValueReference vr;
    int has_start;
    Value start; /* its string, if any, is owned */
} Variable;

typedef struct {
    Kind kind;
    size_t from, to;
    fmi2ValueReference from_vr, to_vr;
} Connection;

enum { INSTANTIATED, INITIALIZATION_MODE, STEP_COMPLETE, STEP_FAILED, TERMINATED, ERROR_STATE, FATAL_STATE,
       STATES };
static const char *const STATE_NAMES[STATES] = {"instantiated", "initialization mode", "step complete",
                                                "step failed", "terminated", "error", "fatal"};
#define IN(state) (1u << (state))
#define EVERY_STATE (IN(INSTANTIATED) | IN(INITIALIZATION_MODE) | IN(STEP_COMPLETE) | IN(STEP_FAILED) | \
                     IN(TERMINATED) | IN(ERROR_STATE))
#define GETTABLE (EVERY_STATE & ~IN(INSTANTIATED))
#define SETTABLE (IN(INSTANTIATED) | IN(INITIALIZATION_MODE) | IN(STEP_COMPLETE))
#define AFTER_A_STEP (IN(STEP_COMPLETE) | IN(STEP_FAILED) | IN(TERMINATED))

struct Container {
    char *name, *resources, *guid;
    fmi2CallbackFunctions host;
    int logging_on, visible;
    int state;
    double step, start_time;
    unsigned long steps; /* internal steps taken since the start: the time is start_time + steps * step */
    int refused;         /* a nested instance refused a step (fmi2Terminated) */
    Nested *nested;
    size_t n_nested;
    Variable *variables; /* variables[k] has the value reference k + 1 */
    size_t n_variables;
    Connection *connections;
    size_t n_connections;
    char **strings; /* what fmi2GetString gave last, valid until its next call */
    size_t n_strings;
};

/* ---- messages --------------------------------------------------------------------------------- */

#define HERE "servo-line system FMU"

static const char *category_of(fmi2Status status) {
    switch (status) {
    case fmi2OK: return "logAll";
    case fmi2Warning: return "logStatusWarning";
    case fmi2Discard: return "logStatusDiscard";
    case fmi2Error: return "logStatusError";
    default: return "logStatusFatal";
    }
}

/* The text through the host's logger (on stderr without one); messages that are neither warnings
 * nor failures only with logging on. */
static void pass_on(const Container *c, fmi2Status status, const char *category, const char *text) {
    if (status == fmi2OK && !c->logging_on) return;
    if (c->host.logger != NULL) {
        c->host.logger(c->host.componentEnvironment, c->name, status, category, "%s", text);
    } else {
        fprintf(stderr, "%s %s: %s\n", HERE, c->name, text);
    }
}

static void tell(const Container *c, fmi2Status status, const char *format, ...) {
    char text[8192];
    va_list args;
    va_start(args, format);
    vsnprintf(text, sizeof text, format, args);
    va_end(args);
    pass_on(c, status, category_of(status), text);
}

/* The logger each nested instance is given: its messages, as the host's, "[component] message". */
static void nested_logger(fmi2ComponentEnvironment environment, fmi2String instance, fmi2Status status,
                          fmi2String category, fmi2String message, ...) {
    const Nested *part = environment;
    char text[8192], prefixed[8400];
    va_list args;
    (void)instance;
    va_start(args, message);
    vsnprintf(text, sizeof text, message != NULL ? message : "", args);
    va_end(args);
    snprintf(prefixed, sizeof prefixed, "[%s] %s", part->name, text);
    if (part->owner->host.logger != NULL) {
        part->owner->host.logger(part->owner->host.componentEnvironment, part->owner->name, status,
                                 category != NULL ? category : category_of(status), "%s", prefixed);
    } else {
        fprintf(stderr, "%s %s: %s\n", HERE, part->owner->name, prefixed);
    }
}

static fmi2Status no_instance(const char *function) {
    fprintf(stderr, "%s: %s called with no instance (NULL)\n", HERE, function);
    return fmi2Error;
}

/* Whether c may take `function` now (its state one of `states`); if not, said (fmi2Error). */
static int may(Container *c, const char *function, unsigned states) {
    char allowed[200] = "";
    int s;
    if (c == NULL) return no_instance(function), 0;
    if (states & IN(c->state)) return 1;
    for (s = 0; s < STATES; s++) {
        if (!(states & IN(s))) continue;
        if (allowed[0] != '\0') strcat(allowed, ", ");
        strcat(allowed, STATE_NAMES[s]);
    }
    tell(c, fmi2Error, "%s may not be called in the state '%s' (FMI 2.0 allows it in: %s)", function,
         STATE_NAMES[c->state], allowed[0] ? allowed : "no state of this FMU");
    return 0;
}

static fmi2Status worse(fmi2Status a, fmi2Status b) { return a > b ? a : b; }

/* The state after a call that ended with `status`: `next` if it went well, else error or fatal. */
static fmi2Status settle(Container *c, fmi2Status status, int next) {
    if (status <= fmi2Warning) c->state = next;
    if (status == fmi2Error) c->state = ERROR_STATE;
    if (status == fmi2Fatal) c->state = FATAL_STATE;
    return status;
}

static const char *status_name(fmi2Status status) {
    static const char *const NAMES[] = {"fmi2OK", "fmi2Warning", "fmi2Discard", "fmi2Error", "fmi2Fatal",
                                        "fmi2Pending"};
    return (int)status >= 0 && (int)status < 6 ? NAMES[status] : "an unknown status";
}

/* ---- text --------------------------------------------------------------------------------------- */

static char *duplicate(const char *text) {
    size_t n = strlen(text) + 1;
    char *copy = malloc(n);
    if (copy != NULL) memcpy(copy, text, n);
    return copy;
}

static const char HEX[] = "0123456789ABCDEF";

/* The value of a hexadecimal digit (either case); -1 for any other character. */
static int hex_value(int ch) {
    const char *at = ch != '\0' ? strchr(HEX, ch >= 'a' && ch <= 'f' ? ch - 'a' + 'A' : ch) : NULL;
    return at != NULL ? (int)(at - HEX) : -1;
}

/* Percent-escapes (%XX) decoded in place. */
static void unescape(char *text) {
    char *out = text;
    while (*text != '\0') {
        if (text[0] == '%' && hex_value(text[1]) >= 0 && hex_value(text[2]) >= 0) {
            *out++ = (char)(hex_value(text[1]) * 16 + hex_value(text[2]));
            text += 3;
        } else {
            *out++ = *text++;
        }
    }
    *out = '\0';
}

/* The folder a file URI names (file:///a/b, file://localhost/a/b, file:/a/b), decoded; NULL for
 * another scheme or no memory. */
static char *folder_of(const char *uri) {
    char *path;
    size_t n;
    if (strncmp(uri, "file://", 7) == 0) {
        uri += 7;
        if (strncmp(uri, "localhost/", 10) == 0) uri += 9;
        if (*uri != '/') return NULL;
    } else if (strncmp(uri, "file:/", 6) == 0) {
        uri += 5;
    } else {
        return NULL;
    }
    path = duplicate(uri);
    if (path == NULL) return NULL;
    unescape(path);
    n = strlen(path);
    while (n > 1 && path[n - 1] == '/') path[--n] = '\0';
    return path;
}

/* A file URI of the folder `path` (every byte but letters, digits, "-._~/" escaped); owned. */
static char *uri_of(const char *path) {
    static const char KEEP[] = "-._~/";
    char *uri = malloc(7 + 3 * strlen(path) + 1), *out;
    if (uri == NULL) return NULL;
    memcpy(uri, "file://", 7);
    out = uri + 7;
    for (; *path != '\0'; path++) {
        unsigned char ch = (unsigned char)*path;
        if ((ch >= 'a' && ch <= 'z') || (ch >= 'A' && ch <= 'Z') || (ch >= '0' && ch <= '9') || strchr(KEEP, ch)) {
            *out++ = (char)ch;
        } else {
            *out++ = '%';
            *out++ = HEX[ch >> 4];
            *out++ = HEX[ch & 15];
        }
    }
    *out = '\0';
    return uri;
}

/* "<a><b><c>" in new memory. */
static char *joined(const char *a, const char *b, const char *c) {
    size_t n = strlen(a) + strlen(b) + strlen(c) + 1;
    char *text = malloc(n);
    if (text != NULL) snprintf(text, n, "%s%s%s", a, b, c);
    return text;
}

/* ---- the configuration -------------------------------------------------------------------------- */

/* The next line of f, without its line end, in *buffer (grown as needed); NULL at the end. */
static char *next_line(FILE *f, char **buffer, size_t *size) {
    size_t used = 0;
    int read = 0;
    for (;;) {
        if (used + 2 > *size) {
            size_t bigger = *size ? 2 * *size : 256;
            char *grown = realloc(*buffer, bigger);
            if (grown == NULL) return NULL;
            *buffer = grown;
            *size = bigger;
        }
        if (fgets(*buffer + used, (int)(*size - used), f) == NULL) break;
        read = 1;
        used += strlen(*buffer + used);
        if (used > 0 && (*buffer)[used - 1] == '\n') break;
    }
    if (!read) return NULL; /* the end, or a read error */
    while (used > 0 && ((*buffer)[used - 1] == '\n' || (*buffer)[used - 1] == '\r')) (*buffer)[--used] = '\0';
    return *buffer;
}

/* The words of a line (split at spaces and tabs, each decoded in place); how many, at most `most`
 * (one more if there are more). */
static int split(char *line, char *words[], int most) {
    int n = 0;
    char *rest = NULL, *word = strtok_r(line, " \t", &rest);
    while (word != NULL && n <= most) {
        if (n < most) words[n] = word;
        unescape(word);
        n++;
        word = strtok_r(NULL, " \t", &rest);
    }
    return n;
}

static int whole_number(const char *text, unsigned long limit, unsigned long *value) {
    char *end;
    if (text[0] < '0' || text[0] > '9') return 0;
    *value = strtoul(text, &end, 10);
    return *end == '\0' && *value <= limit;
}

static int real_number(const char *text, double *value) {
    char *end;
    *value = strtod(text, &end);
    return end != text && *end == '\0' && *value == *value && *value - *value == 0.0;
}

static int kind_of(const char *type, Kind *kind) {
    size_t i;
    for (i = 0; i < sizeof TYPES / sizeof TYPES[0]; i++) {
        if (strcmp(TYPES[i].type, type) == 0) return *kind = TYPES[i].kind, 1;
    }
    return 0;
}

static int component_named(const Container *c, const char *name, size_t *index) {
    size_t i;
    for (i = 0; i < c->n_nested; i++) {
        if (strcmp(c->nested[i].name, name) == 0) return *index = i, 1;
    }
    return 0;
}

/* Room for one more item in *array (of *count items of `size` bytes), zeroed; NULL without memory. */
static void *one_more(void *array, size_t *count, size_t size, void **item) {
    char *grown = realloc(array, (*count + 1) * size);
    if (grown == NULL) return NULL;
    *item = grown + *count * size;
    memset(*item, 0, size);
    (*count)++;
    return grown;
}

/* A start value given as text, as its kind's value (a string copied). */
static int start_value(Kind kind, const char *text, Value *value) {
    char *end;
    long whole;
    switch (kind) {
    case REAL: return real_number(text, &value->real);
    case INTEGER:
        whole = strtol(text, &end, 10);
        if (end == text || *end != '\0' || whole < -2147483647L - 1 || whole > 2147483647L) return 0;
        value->integer = (fmi2Integer)whole;
        return 1;
    case BOOLEAN:
        if (strcmp(text, "true") == 0 || strcmp(text, "1") == 0) return value->boolean = fmi2True, 1;
        if (strcmp(text, "false") == 0 || strcmp(text, "0") == 0) return value->boolean = fmi2False, 1;
        return 0;
    default: return (value->string = duplicate(text)) != NULL;
    }
}

static const char *add_component(Container *c, char **w, int n) {
    Nested *part;
    void *grown;
    size_t ignored;
    if (n != 5) return "a component is: component NAME IDENTIFIER GUID FOLDER";
    if (component_named(c, w[1], &ignored)) return "a second component of that name";
    if ((grown = one_more(c->nested, &c->n_nested, sizeof *part, (void **)&part)) == NULL) return "no memory";
    c->nested = grown;
    part->name = duplicate(w[1]);
    part->identifier = duplicate(w[2]);
    part->guid = duplicate(w[3]);
    part->folder = duplicate(w[4]);
    if (!part->name || !part->identifier || !part->guid || !part->folder) return "no memory";
    return NULL;
}

static const char *add_variable(Container *c, char **w, int n) {
    Variable *v;
    void *grown;
    unsigned long vr, nested_vr;
    if (n != 7 && n != 8) return "a variable is: variable VR TYPE CAUSALITY COMPONENT NESTED_VR NAME [=START]";
    if (!whole_number(w[1], 0xFFFFFFFFUL, &vr) || vr != c->n_variables + 1)
        return "the value references of the variables go 1, 2, 3, ... in order";
    if ((grown = one_more(c->variables, &c->n_variables, sizeof *v, (void **)&v)) == NULL) return "no memory";
    c->variables = grown;
    if (!kind_of(w[2], &v->kind)) return "its type is none of Real, Integer, Enumeration, Boolean, String";
    if (strcmp(w[3], "parameter") != 0 && strcmp(w[3], "output") != 0) return "its causality is not parameter or output";
    v->parameter = strcmp(w[3], "parameter") == 0;
    if (!component_named(c, w[4], &v->nested)) return "no component of that name (before it)";
    if (!whole_number(w[5], 0xFFFFFFFFUL, &nested_vr)) return "its nested value reference is not a number";
    v->vr = (fmi2ValueReference)nested_vr;
    if ((v->name = duplicate(w[6])) == NULL) return "no memory";
    if (n == 8 && w[7][0] != '=') return "its start value is written =VALUE";
    if (n == 8 && !start_value(v->kind, w[7] + 1, &v->start)) return "its start value is not one of its type";
    v->has_start = n == 8;
    return NULL;
}

static const char *add_connection(Container *c, char **w, int n) {
    Connection *link;
    void *grown;
    unsigned long from_vr, to_vr;
    if (n != 6) return "a connection is: connection TYPE FROM FROM_VR TO TO_VR";
    if ((grown = one_more(c->connections, &c->n_connections, sizeof *link, (void **)&link)) == NULL) return "no memory";
    c->connections = grown;
    if (!kind_of(w[1], &link->kind)) return "its type is none of Real, Integer, Enumeration, Boolean, String";
    if (!component_named(c, w[2], &link->from) || !component_named(c, w[4], &link->to))
        return "no component of that name (before it)";
    if (!whole_number(w[3], 0xFFFFFFFFUL, &from_vr) || !whole_number(w[5], 0xFFFFFFFFUL, &to_vr))
        return "a value reference is not a number";
    link->from_vr = (fmi2ValueReference)from_vr;
    link->to_vr = (fmi2ValueReference)to_vr;
    return NULL;
}

/* One line's words into c; NULL, or what is wrong with them. */
static const char *configure(Container *c, char **w, int n, int first) {
    if (first) {
        return n == 2 && strcmp(w[0], FORMAT) == 0 && strcmp(w[1], FORMAT_VERSION) == 0
                   ? NULL
                   : "the first line is not '" FORMAT " " FORMAT_VERSION "' (written by another version?)";
    }
    if (strcmp(w[0], "guid") == 0) {
        if (n != 2 || c->guid != NULL) return "one guid, once: guid GUID";
        return (c->guid = duplicate(w[1])) != NULL ? NULL : "no memory";
    }
    if (strcmp(w[0], "step") == 0) {
        return n == 2 && real_number(w[1], &c->step) && c->step > 0.0 ? NULL : "the step is: step H, H > 0 [s]";
    }
    if (strcmp(w[0], "component") == 0) return add_component(c, w, n);
    if (strcmp(w[0], "variable") == 0) return add_variable(c, w, n);
    if (strcmp(w[0], "connection") == 0) return add_connection(c, w, n);
    return "not one of: guid, step, component, variable, connection";
}

/* The configuration read into c; 0 if it cannot be (said). */
static int read_configuration(Container *c) {
    char *path = joined(c->resources, "/", CONFIGURATION), *buffer = NULL, *line, *words[WORDS];
    size_t size = 0, number = 0, lines = 0;
    const char *wrong = NULL;
    FILE *f = path != NULL ? fopen(path, "r") : NULL;
    if (f == NULL) {
        tell(c, fmi2Error, "cannot read the system's configuration %s (is the resource location the FMU's "
             "resources folder?)", path != NULL ? path : CONFIGURATION);
        free(path);
        return 0;
    }
    while (wrong == NULL && (line = next_line(f, &buffer, &size)) != NULL) {
        int n;
        number++;
        if (line[0] == '#' || (n = split(line, words, WORDS)) == 0) continue;
        wrong = n > WORDS ? "too many words" : configure(c, words, n, lines++ == 0);
    }
    if (wrong != NULL) {
        tell(c, fmi2Error, "%s:%lu: %s", path, (unsigned long)number, wrong);
    } else if (c->guid == NULL || c->step <= 0.0 || c->n_nested == 0) {
        tell(c, fmi2Error, "%s: it names no guid, no step or no component", path);
        wrong = "incomplete";
    }
    fclose(f);
    free(buffer);
    free(path);
    return wrong == NULL;
}

/* ---- the nested instances ------------------------------------------------------------------------ */

/* "<resources>/<its folder><a><b>" in new memory. */
static char *in_folder(const Container *c, const Nested *part, const char *a, const char *b) {
    size_t n = strlen(c->resources) + strlen(part->folder) + strlen(a) + strlen(b) + 2;
    char *path = malloc(n);
    if (path != NULL) snprintf(path, n, "%s/%s%s%s", c->resources, part->folder, a, b);
    return path;
}

/* The nested FMU's library loaded and its functions resolved; 0 if not (said). */
static int load_library(Container *c, Nested *part) {
    char *library = in_folder(c, part, "/binaries/linux64/", part->identifier);
    char *path = library != NULL ? joined(library, ".so", "") : NULL;
    size_t i;
    free(library);
    if (path == NULL) return tell(c, fmi2Error, "%s: no memory", part->name), 0;
    part->library = dlopen(path, RTLD_NOW | RTLD_LOCAL);
    if (part->library == NULL) {
        const char *why = dlerror();
        tell(c, fmi2Error, "%s (%s): cannot load its binary %s: %s", part->name, part->identifier, path,
             why != NULL ? why : "dlopen failed");
    }
    for (i = 0; part->library != NULL && i < sizeof CALL_SLOTS / sizeof CALL_SLOTS[0]; i++) {
        void *function = dlsym(part->library, CALL_SLOTS[i].name);
        if (function == NULL) {
            tell(c, fmi2Error, "%s (%s): its binary %s has no %s", part->name, part->identifier, path,
                 CALL_SLOTS[i].name);
            dlclose(part->library);
            part->library = NULL;
        } else {
            memcpy((char *)&part->fmi + CALL_SLOTS[i].offset, &function, sizeof function);
        }
    }
    free(path);
    return part->library != NULL;
}

static void *zeroed(size_t count, size_t size) { return calloc(count, size); }

/* The nested instance made, with its own folder's resources and a logger that names it; 0 if not (said). */
static int instantiate_nested(Container *c, Nested *part) {
    char *resources = in_folder(c, part, "/resources", "");
    char *uri = resources != NULL ? uri_of(resources) : NULL;
    free(resources);
    if (uri == NULL) return tell(c, fmi2Error, "%s: no memory", part->name), 0;
    part->owner = c;
    part->callbacks.logger = nested_logger;
    part->callbacks.allocateMemory = c->host.allocateMemory != NULL ? c->host.allocateMemory : zeroed;
    part->callbacks.freeMemory = c->host.freeMemory != NULL ? c->host.freeMemory : free;
    part->callbacks.stepFinished = NULL;
    part->callbacks.componentEnvironment = part;
    part->instance = part->fmi.Instantiate(part->name, fmi2CoSimulation, part->guid, uri, &part->callbacks,
                                           c->visible, c->logging_on);
    if (part->instance == NULL) {
        tell(c, fmi2Error, "%s (%s): its fmi2Instantiate returned NULL (resource location %s; its own messages, "
             "if any, say why)", part->name, part->identifier, uri);
    }
    free(uri);
    return part->instance != NULL;
}

/* A nested status as this FMU passes it on: fmi2Pending (an asynchronous step) is an error here. */
static fmi2Status passed(fmi2Status status) { return status > fmi2Fatal ? fmi2Error : status; }

/* Get one value of `kind` from a nested instance into *value (a fmi2Real, fmi2Integer,
 * fmi2Boolean or fmi2String of that kind), or set it from *value. */
static fmi2Status get_one(Nested *part, Kind kind, fmi2ValueReference vr, void *value) {
    switch (kind) {
    case REAL: return passed(part->fmi.GetReal(part->instance, &vr, 1, value));
    case INTEGER: return passed(part->fmi.GetInteger(part->instance, &vr, 1, value));
    case BOOLEAN: return passed(part->fmi.GetBoolean(part->instance, &vr, 1, value));
    default: return passed(part->fmi.GetString(part->instance, &vr, 1, value));
    }
}

static fmi2Status set_one(Nested *part, Kind kind, fmi2ValueReference vr, const void *value) {
    switch (kind) {
    case REAL: return passed(part->fmi.SetReal(part->instance, &vr, 1, value));
    case INTEGER: return passed(part->fmi.SetInteger(part->instance, &vr, 1, value));
    case BOOLEAN: return passed(part->fmi.SetBoolean(part->instance, &vr, 1, value));
    default: return passed(part->fmi.SetString(part->instance, &vr, 1, value));
    }
}

/* Every variable's start value set on its nested instance, in value-reference order. */
static fmi2Status set_start_values(Container *c) {
    size_t k;
    for (k = 0; k < c->n_variables; k++) {
        const Variable *v = &c->variables[k];
        fmi2Status status;
        if (!v->has_start) continue;
        status = set_one(&c->nested[v->nested], v->kind, v->vr, &v->start);
        if (status > fmi2Warning) {
            tell(c, status, "%s: its start value could not be set (%s)", v->name, status_name(status));
            return status;
        }
    }
    return fmi2OK;
}

/* Every connection carried over, in order: the value got from one instance set on the other. */
static fmi2Status carry_over(Container *c) {
    size_t k;
    for (k = 0; k < c->n_connections; k++) {
        const Connection *link = &c->connections[k];
        Nested *from = &c->nested[link->from], *to = &c->nested[link->to];
        Value value;
        fmi2Status status = get_one(from, link->kind, link->from_vr, &value);
        if (status <= fmi2Warning) status = set_one(to, link->kind, link->to_vr, &value);
        if (status > fmi2Warning) {
            tell(c, status, "the connection %s (value reference %lu) -> %s (%lu) failed (%s)", from->name,
                 (unsigned long)link->from_vr, to->name, (unsigned long)link->to_vr, status_name(status));
            return status;
        }
    }
    return fmi2OK;
}

static void release(Container *c) {
    size_t k;
    if (c == NULL) return;
    for (k = 0; k < c->n_nested; k++) {
        Nested *part = &c->nested[k];
        if (part->instance != NULL) part->fmi.FreeInstance(part->instance);
        if (part->library != NULL) dlclose(part->library);
        free(part->name);
        free(part->identifier);
        free(part->guid);
        free(part->folder);
    }
    for (k = 0; k < c->n_variables; k++) {
        free(c->variables[k].name);
        if (c->variables[k].kind == STRING && c->variables[k].has_start) free((char *)c->variables[k].start.string);
    }
    for (k = 0; k < c->n_strings; k++) free(c->strings[k]);
    {
        void *owned[] = {c->strings, c->nested, c->variables, c->connections, c->name, c->resources, c->guid, c};
        for (k = 0; k < sizeof owned / sizeof owned[0]; k++) free(owned[k]);
    }
}

/* ---- the FMI 2.0 functions ------------------------------------------------------------------- */

/* The container made, configured and its nested instances made; 0 if not (said). */
static int build(Container *c, const char *guid, const char *location) {
    size_t k;
    if ((c->resources = folder_of(location)) == NULL) {
        tell(c, fmi2Error, "fmi2Instantiate: the resource location '%s' is not a file URI (file:///...)", location);
        return 0;
    }
    if (!read_configuration(c)) return 0;
    if (strcmp(guid, c->guid) != 0) {
        tell(c, fmi2Error, "fmi2Instantiate: the GUID %s is not this FMU's (%s): is the model description the one "
             "of %s?", guid, c->guid, c->resources);
        return 0;
    }
    for (k = 0; k < c->n_nested; k++) {
        if (!load_library(c, &c->nested[k]) || !instantiate_nested(c, &c->nested[k])) return 0;
    }
    return set_start_values(c) <= fmi2Warning;
}

fmi2Component fmi2Instantiate(fmi2String instanceName, fmi2Type fmuType, fmi2String fmuGUID,
                              fmi2String fmuResourceLocation, const fmi2CallbackFunctions *functions,
                              fmi2Boolean visible, fmi2Boolean loggingOn) {
    Container *c = calloc(1, sizeof *c);
    if (c == NULL || (c->name = duplicate(instanceName != NULL ? instanceName : "")) == NULL) {
        fprintf(stderr, "%s: fmi2Instantiate: no memory\n", HERE);
        free(c);
        return NULL;
    }
    if (functions != NULL) c->host = *functions;
    c->logging_on = loggingOn != fmi2False;
    c->visible = visible;
    if (fmuType != fmi2CoSimulation) {
        tell(c, fmi2Error, "fmi2Instantiate: this FMU supports co-simulation only");
    } else if (fmuGUID == NULL || fmuResourceLocation == NULL) {
        tell(c, fmi2Error, "fmi2Instantiate needs the GUID and the resource location (NULL given)");
    } else if (build(c, fmuGUID, fmuResourceLocation)) {
        c->state = INSTANTIATED;
        return c;
    }
    release(c);
    return NULL;
}

void fmi2FreeInstance(fmi2Component component) { release(component); }

const char *fmi2GetTypesPlatform(void) { return fmi2TypesPlatform; }
const char *fmi2GetVersion(void) { return fmi2Version; }

fmi2Status fmi2SetDebugLogging(fmi2Component component, fmi2Boolean loggingOn, size_t n,
                               const fmi2String categories[]) {
    Container *c = component;
    fmi2Status status = fmi2OK;
    size_t k;
    if (!may(c, "fmi2SetDebugLogging", EVERY_STATE)) return fmi2Error;
    c->logging_on = loggingOn != fmi2False;
    for (k = 0; k < c->n_nested; k++) {
        status = worse(status, passed(c->nested[k].fmi.SetDebugLogging(c->nested[k].instance, loggingOn, n,
                                                                     categories)));
    }
    return status;
}

/* The calls forwarded to every nested instance as they come (the experiment's for the first). */
typedef enum { SETUP_EXPERIMENT, ENTER_INITIALIZATION, EXIT_INITIALIZATION, TERMINATE, RESET } Forwarded;

typedef struct {
    fmi2Boolean tolerance_defined, stop_defined;
    fmi2Real tolerance, start, stop;
} Experiment;

static fmi2Status forward(Nested *part, Forwarded call, const Experiment *e) {
    switch (call) {
    case SETUP_EXPERIMENT:
        return part->fmi.SetupExperiment(part->instance, e->tolerance_defined, e->tolerance, e->start,
                                         e->stop_defined, e->stop);
    case ENTER_INITIALIZATION: return part->fmi.EnterInitializationMode(part->instance);
    case EXIT_INITIALIZATION: return part->fmi.ExitInitializationMode(part->instance);
    case TERMINATE: return part->fmi.Terminate(part->instance);
    default: return part->fmi.Reset(part->instance);
    }
}

/* `call` (FMI's `function`) on every nested instance, in order, stopped by the first that fails (said). */
static fmi2Status on_every(Container *c, const char *function, Forwarded call, const Experiment *e) {
    fmi2Status status = fmi2OK;
    size_t k;
    for (k = 0; k < c->n_nested && status <= fmi2Warning; k++) {
        fmi2Status s = passed(forward(&c->nested[k], call, e));
        if (s > fmi2Warning) {
            tell(c, s, "%s (%s): %s returned %s (its message says why)", c->nested[k].name, c->nested[k].identifier,
                 function, status_name(s));
        }
        status = worse(status, s);
    }
    return status;
}

fmi2Status fmi2SetupExperiment(fmi2Component component, fmi2Boolean toleranceDefined, fmi2Real tolerance,
                               fmi2Real startTime, fmi2Boolean stopTimeDefined, fmi2Real stopTime) {
    Container *c = component;
    Experiment e;
    fmi2Status status;
    if (!may(c, "fmi2SetupExperiment", IN(INSTANTIATED))) return fmi2Error;
    e.tolerance_defined = toleranceDefined;
    e.tolerance = tolerance;
    e.start = startTime;
    e.stop_defined = stopTimeDefined;
    e.stop = stopTime;
    status = on_every(c, "fmi2SetupExperiment", SETUP_EXPERIMENT, &e);
    if (status <= fmi2Warning) {
        c->start_time = startTime;
        c->steps = 0;
    }
    return settle(c, status, INSTANTIATED);
}

fmi2Status fmi2EnterInitializationMode(fmi2Component component) {
    Container *c = component;
    if (!may(c, "fmi2EnterInitializationMode", IN(INSTANTIATED))) return fmi2Error;
    return settle(c, on_every(c, "fmi2EnterInitializationMode", ENTER_INITIALIZATION, NULL), INITIALIZATION_MODE);
}

fmi2Status fmi2ExitInitializationMode(fmi2Component component) {
    Container *c = component;
    fmi2Status status;
    if (!may(c, "fmi2ExitInitializationMode", IN(INITIALIZATION_MODE))) return fmi2Error;
    status = carry_over(c); /* once, in the master's initialisation order, before any instance leaves */
    if (status <= fmi2Warning) status = worse(status, on_every(c, "fmi2ExitInitializationMode", EXIT_INITIALIZATION, NULL));
    return settle(c, status, STEP_COMPLETE);
}

fmi2Status fmi2Terminate(fmi2Component component) {
    Container *c = component;
    if (!may(c, "fmi2Terminate", IN(STEP_COMPLETE) | IN(STEP_FAILED))) return fmi2Error;
    return settle(c, on_every(c, "fmi2Terminate", TERMINATE, NULL), TERMINATED);
}

fmi2Status fmi2Reset(fmi2Component component) {
    Container *c = component;
    fmi2Status status;
    if (!may(c, "fmi2Reset", EVERY_STATE)) return fmi2Error;
    status = on_every(c, "fmi2Reset", RESET, NULL);
    if (status <= fmi2Warning) status = worse(status, set_start_values(c));
    c->start_time = 0.0;
    c->steps = 0;
    c->refused = 0;
    return settle(c, status, INSTANTIATED);
}

/* ---- getting and setting, table-driven by kind ------------------------------------------------- */

static double now(const Container *c) { return c->start_time + (double)c->steps * c->step; }

/* The variable of value reference vr if it may be got (or set) as `kind`; NULL if not (said). */
static const Variable *variable_for(Container *c, const char *function, fmi2ValueReference vr, Kind kind,
                                    int setting) {
    const Variable *v;
    if (vr == TIME_VR || vr > c->n_variables) {
        tell(c, fmi2Error, "%s: value reference %lu is %s", function, (unsigned long)vr,
             vr == TIME_VR ? "time, the independent variable, which cannot be set" : "no variable of this FMU");
        return NULL;
    }
    v = &c->variables[vr - 1];
    if (v->kind != kind) {
        tell(c, fmi2Error, "%s: value reference %lu is %s, of type %s", function, (unsigned long)vr, v->name,
             KIND_NAMES[v->kind]);
        return NULL;
    }
    if (setting && !v->parameter) {
        tell(c, fmi2Error, "%s: %s (value reference %lu) is an output: only parameters can be set", function,
             v->name, (unsigned long)vr);
        return NULL;
    }
    if (setting && c->state == STEP_COMPLETE) {
        tell(c, fmi2Error, "%s: %s is a fixed parameter: it can be set only until initialisation ends", function,
             v->name);
        return NULL;
    }
    return v;
}

/* A fresh array for n strings fmi2GetString gives (the last call's freed); 0 without memory. */
static int room_for_strings(Container *c, size_t n) {
    size_t k;
    for (k = 0; k < c->n_strings; k++) free(c->strings[k]);
    free(c->strings);
    c->strings = calloc(n ? n : 1, sizeof *c->strings);
    c->n_strings = c->strings != NULL ? n : 0;
    return c->strings != NULL;
}

/* A string a nested instance gave, copied (valid until the next fmi2GetString, whatever the
 * nested instances do meanwhile) into *value, the k-th of this call's; 0 without memory. */
static int keep_string(Container *c, size_t k, fmi2String *value) {
    c->strings[k] = duplicate(*value != NULL ? *value : "");
    *value = c->strings[k];
    return c->strings[k] != NULL;
}

static fmi2Status access_values(fmi2Component component, const char *function, Kind kind, int setting,
                                const fmi2ValueReference vr[], size_t n, void *values) {
    Container *c = component;
    fmi2Status status = fmi2OK;
    size_t k;
    if (!may(c, function, setting ? SETTABLE : GETTABLE)) return fmi2Error;
    if (n > 0 && (vr == NULL || values == NULL)) {
        tell(c, fmi2Error, "%s: %lu values but no value references or values (NULL)", function, (unsigned long)n);
        return fmi2Error;
    }
    if (kind == STRING && !setting && !room_for_strings(c, n)) return tell(c, fmi2Error, "%s: no memory", function), fmi2Error;
    for (k = 0; k < n && status <= fmi2Warning; k++) {
        void *value = (char *)values + k * KIND_SIZES[kind];
        const Variable *v;
        if (vr[k] == TIME_VR && kind == REAL && !setting) {
            *(fmi2Real *)value = now(c);
            continue;
        }
        if ((v = variable_for(c, function, vr[k], kind, setting)) == NULL) return fmi2Error;
        status = worse(status, setting ? set_one(&c->nested[v->nested], kind, v->vr, value)
                                       : get_one(&c->nested[v->nested], kind, v->vr, value));
        if (status > fmi2Warning) {
            tell(c, status, "%s of %s failed (%s)", function, v->name, status_name(status));
        } else if (kind == STRING && !setting && !keep_string(c, k, value)) {
            return tell(c, fmi2Error, "%s: no memory", function), fmi2Error;
        }
    }
    return status;
}

fmi2Status fmi2GetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Real value[]) {
    return access_values(c, "fmi2GetReal", REAL, 0, vr, n, value);
}
fmi2Status fmi2GetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Integer value[]) {
    return access_values(c, "fmi2GetInteger", INTEGER, 0, vr, n, value);
}
fmi2Status fmi2GetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2Boolean value[]) {
    return access_values(c, "fmi2GetBoolean", BOOLEAN, 0, vr, n, value);
}
fmi2Status fmi2GetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, fmi2String value[]) {
    return access_values(c, "fmi2GetString", STRING, 0, vr, n, value);
}
fmi2Status fmi2SetReal(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Real value[]) {
    return access_values(c, "fmi2SetReal", REAL, 1, vr, n, (void *)value);
}
fmi2Status fmi2SetInteger(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Integer value[]) {
    return access_values(c, "fmi2SetInteger", INTEGER, 1, vr, n, (void *)value);
}
fmi2Status fmi2SetBoolean(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2Boolean value[]) {
    return access_values(c, "fmi2SetBoolean", BOOLEAN, 1, vr, n, (void *)value);
}
fmi2Status fmi2SetString(fmi2Component c, const fmi2ValueReference vr[], size_t n, const fmi2String value[]) {
    return access_values(c, "fmi2SetString", STRING, 1, vr, n, (void *)value);
}

/* ---- stepping ------------------------------------------------------------------------------------ */

static double magnitude(double x) { return x < 0.0 ? -x : x; }

/* How many internal steps the host's step (t, h) is, into *n; 0 if it is not acceptable (said). */
static int steps_of(Container *c, fmi2Real t, fmi2Real h, unsigned long *n) {
    double ratio = h / c->step;
    if (!(magnitude(t - now(c)) <= POINT * c->step)) {
        tell(c, fmi2Error, "fmi2DoStep: currentCommunicationPoint = %.17g s, but the system is at %.17g s "
             "(%lu steps of %.17g s from %.17g s)", t, now(c), c->steps, c->step, c->start_time);
        return 0;
    }
    if (!(h >= 0.0)) {
        tell(c, fmi2Error, "fmi2DoStep: communicationStepSize = %.17g s: a step cannot be negative", h);
        return 0;
    }
    if (h <= REMAINDER * c->step) return *n = 0, 1; /* a host's rounding remainder: nothing to do */
    *n = ratio < MOST_STEPS ? (unsigned long)(ratio + 0.5) : 0;
    if (*n == 0 || magnitude(ratio - (double)*n) > MULTIPLE * (double)*n) {
        tell(c, fmi2Error, "fmi2DoStep: communicationStepSize = %.17g s is not a whole number of the fixed step "
             "%.17g s (it is %.10g steps): step at a multiple of it (canHandleVariableCommunicationStepSize is "
             "false)", h, c->step, ratio);
        return 0;
    }
    return 1;
}

/* One internal step: every nested instance from t_k over h, then every connection carried over. */
static fmi2Status internal_step(Container *c) {
    double t = now(c);
    fmi2Status status = fmi2OK;
    size_t k;
    for (k = 0; k < c->n_nested && status <= fmi2Warning; k++) {
        Nested *part = &c->nested[k];
        fmi2Status s = passed(part->fmi.DoStep(part->instance, t, c->step, fmi2True));
        if (s > fmi2Warning) {
            tell(c, s, "%s (%s): fmi2DoStep(%.17g, %.17g) returned %s%s", part->name, part->identifier, t, c->step,
                 status_name(s), s == fmi2Discard ? ": the system stops there (its message says why)" : "");
        }
        status = worse(status, s);
    }
    if (status <= fmi2Warning) status = worse(status, carry_over(c));
    if (status <= fmi2Warning) c->steps++;
    return status;
}

fmi2Status fmi2DoStep(fmi2Component component, fmi2Real currentCommunicationPoint, fmi2Real communicationStepSize,
                      fmi2Boolean noSetFMUStatePriorToCurrentPoint) {
    Container *c = component;
    fmi2Status status = fmi2OK;
    unsigned long n, k;
    (void)noSetFMUStatePriorToCurrentPoint;
    if (!may(c, "fmi2DoStep", IN(STEP_COMPLETE))) return fmi2Error;
    if (!steps_of(c, currentCommunicationPoint, communicationStepSize, &n)) return fmi2Error;
    for (k = 0; k < n && status <= fmi2Warning; k++) status = worse(status, internal_step(c));
    if (status == fmi2Discard) {
        c->refused = 1;
        c->state = STEP_FAILED;
        return fmi2Discard;
    }
    return settle(c, status, STEP_COMPLETE);
}

fmi2Status fmi2CancelStep(fmi2Component component) {
    Container *c = component;
    if (c == NULL) return no_instance("fmi2CancelStep");
    tell(c, fmi2Error, "fmi2CancelStep: steps are never asynchronous here");
    return fmi2Error;
}

/* ---- status ------------------------------------------------------------------------------------- */

/* fmi2LastSuccessfulTime is the end of the last internal step taken; fmi2Terminated whether a
 * nested instance refused a step. No step is asynchronous, so the other kinds have no answer.
 * `answered` is the kind the function gives (-1: none). */
static fmi2Status status_of(fmi2Component component, const char *function, fmi2StatusKind kind, int answered,
                            void *value) {
    Container *c = component;
    static const char *const KINDS_ASKED[] = {"fmi2DoStepStatus", "fmi2PendingStatus", "fmi2LastSuccessfulTime",
                                              "fmi2Terminated"};
    if (!may(c, function, AFTER_A_STEP)) return fmi2Error;
    if (value == NULL) {
        tell(c, fmi2Error, "%s: no value to write to (NULL)", function);
        return fmi2Error;
    }
    if ((int)kind == answered && kind == fmi2LastSuccessfulTime) {
        *(fmi2Real *)value = now(c);
        return fmi2OK;
    }
    if ((int)kind == answered && kind == fmi2Terminated) {
        *(fmi2Boolean *)value = c->refused ? fmi2True : fmi2False;
        return fmi2OK;
    }
    tell(c, fmi2Discard, "%s(%s): no such status here (steps are never asynchronous; fmi2GetRealStatus gives "
         "fmi2LastSuccessfulTime, fmi2GetBooleanStatus fmi2Terminated)", function,
         (int)kind >= 0 && (int)kind < 4 ? KINDS_ASKED[kind] : "an unknown kind");
    return fmi2Discard;
}

fmi2Status fmi2GetStatus(fmi2Component c, const fmi2StatusKind s, fmi2Status *value) {
    return status_of(c, "fmi2GetStatus", s, -1, value);
}
fmi2Status fmi2GetRealStatus(fmi2Component c, const fmi2StatusKind s, fmi2Real *value) {
    return status_of(c, "fmi2GetRealStatus", s, fmi2LastSuccessfulTime, value);
}
fmi2Status fmi2GetIntegerStatus(fmi2Component c, const fmi2StatusKind s, fmi2Integer *value) {
    return status_of(c, "fmi2GetIntegerStatus", s, -1, value);
}
fmi2Status fmi2GetBooleanStatus(fmi2Component c, const fmi2StatusKind s, fmi2Boolean *value) {
    return status_of(c, "fmi2GetBooleanStatus", s, fmi2Terminated, value);
}
fmi2Status fmi2GetStringStatus(fmi2Component c, const fmi2StatusKind s, fmi2String *value) {
    return status_of(c, "fmi2GetStringStatus", s, -1, value);
}

/* ---- what this FMU does not do --------------------------------------------------------------- */

static fmi2Status unsupported(fmi2Component component, const char *function, const char *why) {
    Container *c = component;
    if (c == NULL) return no_instance(function);
    tell(c, fmi2Error, "%s: not supported (%s)", function, why);
    return fmi2Error;
}

#define NO_STATE "the system FMU cannot save its state: canGetAndSetFMUstate is false"

fmi2Status fmi2GetFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    return unsupported(c, "fmi2GetFMUstate", NO_STATE);
}
fmi2Status fmi2SetFMUstate(fmi2Component c, fmi2FMUstate state) {
    (void)state;
    return unsupported(c, "fmi2SetFMUstate", NO_STATE);
}
fmi2Status fmi2FreeFMUstate(fmi2Component c, fmi2FMUstate *state) {
    (void)state;
    return unsupported(c, "fmi2FreeFMUstate", NO_STATE);
}
fmi2Status fmi2SerializedFMUstateSize(fmi2Component c, fmi2FMUstate state, size_t *size) {
    (void)state;
    (void)size;
    return unsupported(c, "fmi2SerializedFMUstateSize", NO_STATE);
}
fmi2Status fmi2SerializeFMUstate(fmi2Component c, fmi2FMUstate state, fmi2Byte serialized[], size_t size) {
    (void)state;
    (void)serialized;
    (void)size;
    return unsupported(c, "fmi2SerializeFMUstate", NO_STATE);
}
fmi2Status fmi2DeSerializeFMUstate(fmi2Component c, const fmi2Byte serialized[], size_t size, fmi2FMUstate *state) {
    (void)serialized;
    (void)size;
    (void)state;
    return unsupported(c, "fmi2DeSerializeFMUstate", NO_STATE);
}
fmi2Status fmi2GetDirectionalDerivative(fmi2Component c, const fmi2ValueReference unknowns[], size_t n_unknowns,
                                        const fmi2ValueReference knowns[], size_t n_knowns, const fmi2Real seed[],
                                        fmi2Real sensitivity[]) {
    (void)unknowns, (void)n_unknowns, (void)knowns, (void)n_knowns, (void)seed, (void)sensitivity;
    return unsupported(c, "fmi2GetDirectionalDerivative", "providesDirectionalDerivative is false");
}
fmi2Status fmi2SetRealInputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                       const fmi2Integer order[], const fmi2Real value[]) {
    (void)vr, (void)n, (void)order, (void)value;
    return unsupported(c, "fmi2SetRealInputDerivatives", "the system FMU has no inputs");
}
fmi2Status fmi2GetRealOutputDerivatives(fmi2Component c, const fmi2ValueReference vr[], size_t n,
                                        const fmi2Integer order[], fmi2Real value[]) {
    (void)vr, (void)n, (void)order, (void)value;
    return unsupported(c, "fmi2GetRealOutputDerivatives", "maxOutputDerivativeOrder is 0");
}
