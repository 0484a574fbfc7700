/*
 * log.h: one-line diagnostics on stderr ("<time> gimbal: <message>"). stdout is kept
 * for what programs read: the "listening on" line of serve and the bytes of run.
 * Thread-safe (one fprintf per line, which stdio locks).
 */
#ifndef GB_LOG_H
#define GB_LOG_H

void gb_log(const char *fmt, ...) __attribute__((format(printf, 1, 2)));

#endif
