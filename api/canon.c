/*
 * canon.c: canonical numbers and the buffer the canonical spec is written into.
 *
 * The job id is a hash of the canonical text, so this text must depend only on the
 * meaning of a spec, never on how the client spelled it (2.7, 2.70, 27e-1) nor on the
 * formatting of a library version: numbers are written here, by a rule fixed in api.h,
 * and never by json_dumps.
 *
 * The C library's "%g" and strtod follow LC_NUMERIC; the program runs in the "C" numeric
 * locale (it never calls setlocale for LC_NUMERIC), where the decimal point is '.'.
 */
#include "api/internal.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

/* 2^53: every integer up to here is exact in a double and printed digit by digit. */
#define GB_CANON_INT_MAX 9007199254740992.0

int gb_canon_double(char *buf, size_t size, double d)
{
	int prec, n = -1;

	if (buf == NULL || size == 0)
		return -1;
	buf[0] = '\0';
	if (size < 32 || !isfinite(d))
		return -1;
	if (d == 0.0)  /* also -0.0, which compares equal: one meaning, one text */
		return snprintf(buf, size, "0");
	if (d == floor(d) && fabs(d) <= GB_CANON_INT_MAX)
		return snprintf(buf, size, "%.0f", d);
	/* The shortest precision that reads back; 17 significant digits always do. */
	for (prec = 1; prec <= 17; prec++) {
		n = snprintf(buf, size, "%.*g", prec, d);
		if (strtod(buf, NULL) == d)
			break;
	}
	return n;
}

void gb_strbuf_init(gb_strbuf *b)
{
	b->s = NULL;
	b->len = 0;
	b->cap = 0;
	b->failed = 0;
}

void gb_strbuf_clear(gb_strbuf *b)
{
	free(b->s);
	gb_strbuf_init(b);
}

void gb_strbuf_add(gb_strbuf *b, const char *s)
{
	size_t n = strlen(s), cap;
	char *grown;

	if (b->failed)
		return;
	if (n >= GB_STRBUF_CAP - b->len) {
		b->failed = 1;
		return;
	}
	if (b->len + n + 1 > b->cap) {
		cap = b->cap ? b->cap : 256;
		while (cap < b->len + n + 1)
			cap *= 2;
		grown = realloc(b->s, cap);
		if (grown == NULL) {
			b->failed = 1;
			return;
		}
		b->s = grown;
		b->cap = cap;
	}
	memcpy(b->s + b->len, s, n + 1);
	b->len += n;
}

void gb_strbuf_add_double(gb_strbuf *b, double d)
{
	char num[32];

	if (gb_canon_double(num, sizeof num, d) < 0) {
		/* Validation lets only finite numbers through; never write "inf" or "nan". */
		b->failed = 1;
		return;
	}
	gb_strbuf_add(b, num);
}

char *gb_strbuf_take(gb_strbuf *b, size_t *len)
{
	char *s = NULL;

	if (!b->failed && b->s != NULL) {
		s = b->s;
		if (len != NULL)
			*len = b->len;
		b->s = NULL;
	}
	gb_strbuf_clear(b);
	return s;
}
