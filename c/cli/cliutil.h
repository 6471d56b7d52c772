/*
 * cliutil.h - small helpers shared by the command-line tools: strict number
 * parsing, loading an animation with optional separate connectivity, and
 * the checks and messages every tool makes the same way (usage errors,
 * --version, where the output goes).
 */
#ifndef DMC_CLIUTIL_H
#define DMC_CLIUTIL_H

#include "dmc.h"

#include <stdio.h>

#if defined(__GNUC__)
#define CLI_PRINTF(a, b) __attribute__((format(printf, a, b)))
#else
#define CLI_PRINTF(a, b)
#endif

/* Exit codes shared by every tool. */
enum { EXIT_OK = 0, EXIT_BAD_DATA = 1, EXIT_USAGE = 2 };

/* Parse the whole string or fail (returns 0). */
int cli_parse_u32(const char *s, uint32_t min, uint32_t max, uint32_t *out);
int cli_parse_double(const char *s, double *out);

/* Reads `path` (format guessed) and, if mesh_path is not NULL, takes its
 * triangles. Prints "tool: message" to stderr on failure. */
dmc_status cli_load(const char *tool, const char *path, const char *mesh_path,
                    dmc_animation **out);

/* Prints "tool: MESSAGE" and "Try 'tool --help'." on stderr (the help
 * itself would bury the one line that matters); returns EXIT_USAGE. */
int cli_usage_error(const char *tool, const char *fmt, ...) CLI_PRINTF(2, 3);

/* Prints "tool 0.1.0 (dmc format 1.0)" on stdout; returns EXIT_OK. */
int cli_version(const char *tool);

/* Does path end with `ext` (".dmc"), ignoring case? */
int cli_has_extension(const char *path, const char *ext);

/* Refuses (usage error, naming both) an output `out`, given with `option`
 * ("-o"), that is the file `other` (`what`: "input", "mesh"): the same
 * path or, when both exist, the same device and inode (links, ./x and x).
 * Returns EXIT_OK when they differ; "-" (a standard stream) and NULL
 * never collide. */
int cli_refuse_same_file(const char *tool, const char *option, const char *out, const char *what,
                         const char *other);

/* Checks, before any work, that the directory which will hold `path`
 * (given with `option`) exists and is writable; prints "tool: OPTION PATH:
 * ..." naming the directory and returns EXIT_BAD_DATA if not (as for a
 * missing input), else EXIT_OK. */
int cli_check_output_dir(const char *tool, const char *option, const char *path);

#endif
