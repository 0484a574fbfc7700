/* log.c: see log.h. */
#include "server/log.h"

#include <stdarg.h>
#include <stdio.h>

#include "server/clock.h"

void gb_log(const char *fmt, ...)
{
	char now[GB_TIME_LEN], line[1024];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(line, sizeof line, fmt, ap);
	va_end(ap);
	fprintf(stderr, "%s gimbal: %s\n", gb_clock_rfc3339(now), line);
}
