/*
 * cliutil.h - small helpers shared by the command-line tools: strict number
 * parsing and loading an animation with optional separate connectivity.
 */
#ifndef DMC_CLIUTIL_H
#define DMC_CLIUTIL_H

#include "dmc.h"

/* Exit codes shared by every tool. */
enum { EXIT_OK = 0, EXIT_BAD_DATA = 1, EXIT_USAGE = 2 };

/* Parse the whole string or fail (returns 0). */
int cli_parse_u32(const char *s, uint32_t min, uint32_t max, uint32_t *out);
int cli_parse_double(const char *s, double *out);

/* Reads `path` (format guessed) and, if mesh_path is not NULL, takes its
 * triangles. Prints "tool: message" to stderr on failure. */
dmc_status cli_load(const char *tool, const char *path, const char *mesh_path,
                    dmc_animation **out);

#endif
