/*
 * clock.h: the two clocks the server reads. Wall time, for the timestamps stored with
 * every job (RFC 3339, UTC, milliseconds: "2025-01-31T12:34:56.789Z", 24 characters),
 * and a monotonic clock, for rate limits and durations that must not jump.
 */
#ifndef GB_CLOCK_H
#define GB_CLOCK_H

#include <stdint.h>

#define GB_TIME_LEN 32  /* buffer size for gb_clock_rfc3339 */

/* Now as RFC 3339 UTC with milliseconds into out (GB_TIME_LEN bytes). Returns out. */
char *gb_clock_rfc3339(char out[GB_TIME_LEN]);
/* Wall milliseconds since the Unix epoch. */
int64_t gb_clock_wall_ms(void);
/* The wall milliseconds of a timestamp as gb_clock_rfc3339 writes it, or -1 when text
 * is not one. */
int64_t gb_clock_parse_ms(const char *text);
/* Monotonic milliseconds since an arbitrary origin. */
int64_t gb_clock_ms(void);
/* Monotonic seconds, as a double, since an arbitrary origin. */
double gb_clock_s(void);

#endif
