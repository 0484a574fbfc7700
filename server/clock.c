/* clock.c: wall and monotonic time (see clock.h). Thread-safe (gmtime_r). */
#include "server/clock.h"

#include <stdio.h>
#include <time.h>

char *gb_clock_rfc3339(char out[GB_TIME_LEN])
{
	struct timespec ts;
	struct tm tm;

	clock_gettime(CLOCK_REALTIME, &ts);
	gmtime_r(&ts.tv_sec, &tm);
	/* The moduli only bound the widths for the compiler; real values are in range. */
	snprintf(out, GB_TIME_LEN, "%04u-%02u-%02uT%02u:%02u:%02u.%03uZ",
		 (unsigned)(tm.tm_year + 1900) % 10000u, (unsigned)(tm.tm_mon + 1) % 100u,
		 (unsigned)tm.tm_mday % 100u, (unsigned)tm.tm_hour % 100u,
		 (unsigned)tm.tm_min % 100u, (unsigned)tm.tm_sec % 100u,
		 (unsigned)(ts.tv_nsec / 1000000) % 1000u);
	return out;
}

int64_t gb_clock_wall_ms(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_REALTIME, &ts);
	return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

/* Days from 1970-01-01 to y-m-d (proleptic Gregorian; Howard Hinnant's days_from_civil),
 * so that no timegm (a GNU extension) is needed. */
static int64_t gb_clock_days(int64_t y, unsigned m, unsigned d)
{
	int64_t era;
	unsigned yoe, doy, doe;

	y -= m <= 2;
	era = (y >= 0 ? y : y - 399) / 400;
	yoe = (unsigned)(y - era * 400);
	doy = (153 * (m + (m > 2 ? -3 : 9)) + 2) / 5 + d - 1;
	doe = yoe * 365 + yoe / 4 - yoe / 100 + doy;
	return era * 146097 + (int64_t)doe - 719468;
}

int64_t gb_clock_parse_ms(const char *text)
{
	unsigned Y, M, D, h, m, s, ms;
	char z;

	if (text == NULL || sscanf(text, "%4u-%2u-%2uT%2u:%2u:%2u.%3u%c", &Y, &M, &D, &h, &m, &s,
				   &ms, &z) != 8 || z != 'Z' || M < 1 || M > 12 || D < 1 || D > 31)
		return -1;
	return ((gb_clock_days(Y, M, D) * 24 + h) * 60 + m) * 60000 + (int64_t)s * 1000 + ms;
}

int64_t gb_clock_ms(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (int64_t)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

double gb_clock_s(void)
{
	struct timespec ts;

	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + (double)ts.tv_nsec * 1e-9;
}
