/*
 * version.h: the version of the numerical core. It enters every job id, so bump it
 * whenever a change can alter any number that a job returns: cached results computed
 * by an older core are then not served for the new one.
 */
#ifndef GB_VERSION_H
#define GB_VERSION_H

#define GB_CORE_VERSION "0.11.0"

/* The same string, for callers that link the library rather than include the header. */
const char *gb_core_version(void);

#endif
