/* log.c: see log.h. */
#include "server/log.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>

#include "server/clock.h"

static int gb_log_is_json;

void gb_log_set_json(int on)
{
	gb_log_is_json = on != 0;
}

int gb_log_json(void)
{
	return gb_log_is_json;
}

/* s as the inside of a JSON string into out (size bytes, truncated whole characters). */
static void gb_log_escape(char *out, size_t size, const char *s)
{
	static const char hex[] = "0123456789abcdef";
	size_t n = 0;

	for (; *s != '\0' && n + 7 < size; s++) {
		unsigned char ch = (unsigned char)*s;

		if (ch == '"' || ch == '\\') {
			out[n++] = '\\';
			out[n++] = (char)ch;
		} else if (ch < 0x20) {
			out[n++] = '\\';
			out[n++] = 'u';
			out[n++] = '0';
			out[n++] = '0';
			out[n++] = hex[ch >> 4];
			out[n++] = hex[ch & 15];
		} else {
			out[n++] = (char)ch;
		}
	}
	out[n] = '\0';
}

/* One line of either format. */
static void gb_log_line(const char *job, const char *msg)
{
	char now[GB_TIME_LEN], esc[2200];

	gb_clock_rfc3339(now);
	if (!gb_log_is_json) {
		if (job != NULL)
			fprintf(stderr, "%s gimbal: job %.12s: %s\n", now, job, msg);
		else
			fprintf(stderr, "%s gimbal: %s\n", now, msg);
		return;
	}
	gb_log_escape(esc, sizeof esc, msg);
	if (job != NULL)
		fprintf(stderr, "{\"time\":\"%s\",\"level\":\"info\",\"msg\":\"%s\",\"job\":\"%.64s\"}\n",
			now, esc, job);
	else
		fprintf(stderr, "{\"time\":\"%s\",\"level\":\"info\",\"msg\":\"%s\"}\n", now, esc);
}

void gb_log(const char *fmt, ...)
{
	char line[1024];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(line, sizeof line, fmt, ap);
	va_end(ap);
	gb_log_line(NULL, line);
}

void gb_log_job(const char *id, const char *fmt, ...)
{
	char line[1024];
	va_list ap;

	va_start(ap, fmt);
	vsnprintf(line, sizeof line, fmt, ap);
	va_end(ap);
	gb_log_line(id, line);
}

void gb_log_request(const char *rid, const char *job, const char *method, const char *path,
		    unsigned status, double ms)
{
	char now[GB_TIME_LEN], m[64], p[600], j[96] = "";

	if (!gb_log_is_json)
		return;
	gb_clock_rfc3339(now);
	gb_log_escape(m, sizeof m, method ? method : "");
	gb_log_escape(p, sizeof p, path ? path : "");
	if (job != NULL && job[0] != '\0')
		snprintf(j, sizeof j, ",\"job\":\"%.64s\"", job);
	fprintf(stderr, "{\"time\":\"%s\",\"level\":\"info\",\"msg\":\"request\",\"request\":"
		"\"%.32s\",\"method\":\"%s\",\"path\":\"%s\",\"status\":%u,\"ms\":%.3f%s}\n", now,
		rid, m, p, status, ms, j);
}
