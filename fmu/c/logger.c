/* The packager's fmi2CallbackLogger: FMI 2.0 makes the logger a printf-style variadic C
 * function, which stable Rust cannot define, so this one is C. It formats the message and
 * prints it to stderr with the instance name, status and category. Only the packager (a
 * master) links it; the FMU binaries never do. */
#include <stdarg.h>
#include <stdio.h>

static const char *status_name(unsigned status) {
    static const char *names[] = {"ok", "warning", "discard", "error", "fatal", "pending"};
    return status < 6 ? names[status] : "unknown status";
}

void fmu_packager_logger(void *environment, const char *instance_name, unsigned status,
                         const char *category, const char *message, ...) {
    char text[8192];
    va_list args;
    (void)environment;
    va_start(args, message);
    vsnprintf(text, sizeof text, message, args);
    va_end(args);
    fprintf(stderr, "  [%s] %s %s: %s\n", category ? category : "?", status_name(status),
            instance_name ? instance_name : "?", text);
}
