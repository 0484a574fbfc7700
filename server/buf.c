/*
 * buf.c: the growable buffer of buf.h. Growth doubles the allocation so appends are
 * amortised O(1); the cap is checked before any allocation.
 */
#include "server/buf.h"

#include <math.h>
#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api/api.h"

void gb_buf_init(gb_buf *b, size_t cap)
{
	b->data = NULL;
	b->len = 0;
	b->size = 0;
	b->cap = cap;
	b->failed = 0;
}

void gb_buf_clear(gb_buf *b)
{
	free(b->data);
	gb_buf_init(b, b->cap);
}

char *gb_buf_steal(gb_buf *b, size_t *len)
{
	char *p = b->data;

	if (p == NULL)
		p = calloc(1, 1);
	if (len != NULL)
		*len = p ? b->len : 0;
	gb_buf_init(b, b->cap);
	return p;
}

/* Make room for n more bytes and the NUL. 0 or -1. */
static int gb_buf_reserve(gb_buf *b, size_t n)
{
	size_t need, size;
	char *p;

	if (n > (size_t)-1 / 2 - b->len || (b->cap != 0 && b->len + n > b->cap)) {
		b->failed = 1;
		return -1;
	}
	need = b->len + n + 1;
	if (need <= b->size)
		return 0;
	size = b->size ? b->size : 256;
	while (size < need)
		size *= 2;
	p = realloc(b->data, size);
	if (p == NULL) {
		b->failed = 1;
		return -1;
	}
	b->data = p;
	b->size = size;
	return 0;
}

int gb_buf_add(gb_buf *b, const void *p, size_t n)
{
	if (gb_buf_reserve(b, n) != 0)
		return -1;
	if (n > 0)
		memcpy(b->data + b->len, p, n);
	b->len += n;
	b->data[b->len] = '\0';
	return 0;
}

int gb_buf_puts(gb_buf *b, const char *s)
{
	return gb_buf_add(b, s, strlen(s));
}

int gb_buf_printf(gb_buf *b, const char *fmt, ...)
{
	va_list ap;
	int n;

	va_start(ap, fmt);
	n = vsnprintf(NULL, 0, fmt, ap);
	va_end(ap);
	if (n < 0 || gb_buf_reserve(b, (size_t)n) != 0) {
		b->failed = 1;
		return -1;
	}
	va_start(ap, fmt);
	vsnprintf(b->data + b->len, (size_t)n + 1, fmt, ap);
	va_end(ap);
	b->len += (size_t)n;
	return 0;
}

int gb_buf_json_str(gb_buf *b, const char *s)
{
	static const char hex[] = "0123456789abcdef";
	const unsigned char *u = (const unsigned char *)s;
	char esc[7];
	int rc = gb_buf_add(b, "\"", 1);

	for (; rc == 0 && *u != '\0'; u++) {
		if (*u == '"' || *u == '\\') {
			esc[0] = '\\';
			esc[1] = (char)*u;
			rc = gb_buf_add(b, esc, 2);
		} else if (*u < 0x20) {
			memcpy(esc, "\\u00", 4);
			esc[4] = hex[*u >> 4];
			esc[5] = hex[*u & 15];
			rc = gb_buf_add(b, esc, 6);
		} else {
			rc = gb_buf_add(b, u, 1);
		}
	}
	if (rc == 0)
		rc = gb_buf_add(b, "\"", 1);
	return rc;
}

int gb_buf_double(gb_buf *b, double d)
{
	char tmp[40];
	int n;

	if (!isfinite(d))
		d = 0;
	n = gb_canon_double(tmp, sizeof tmp, d);
	if (n <= 0 || (size_t)n >= sizeof tmp) {
		b->failed = 1;
		return -1;
	}
	return gb_buf_add(b, tmp, (size_t)n);
}
