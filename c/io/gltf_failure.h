/*
 * gltf_failure.h - how the glTF reader and writers (C++) report an input's
 * fault: fail() throws a failure, a dmc_status and a message, which each
 * extern "C" entry point catches and turns into a dmc_error.
 */
#ifndef DMC_GLTF_FAILURE_H
#define DMC_GLTF_FAILURE_H

#include <stdarg.h>
#include <stdio.h>

#include <string>

/* after internal.h, which C++ files include in an extern "C" block (dmc_status, DMC_PRINTF) */

namespace dmc_gltf_io {

struct failure {
    dmc_status status;
    std::string message;
};

[[noreturn]] inline void fail(dmc_status st, const char *fmt, ...) DMC_PRINTF(2, 3);
inline void fail(dmc_status st, const char *fmt, ...)
{
    char buf[400];
    va_list ap;
    va_start(ap, fmt);
    vsnprintf(buf, sizeof buf, fmt, ap);
    va_end(ap);
    throw failure{st, buf};
}

} // namespace dmc_gltf_io

#endif
