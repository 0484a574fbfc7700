/*
 * problem.c: RFC 9457 problems. Every error the api layer reports is a gb_problem with a
 * slug from a fixed set (the document's type is https://gimbal.invalid/problems/<slug>)
 * and, for spec errors, the JSON pointer of the field at fault.
 *
 * Invariant: every text field of a gb_problem that this file fills is valid UTF-8, so
 * gb_problem_json can always encode it (Jansson rejects invalid UTF-8).
 */
#include "api/internal.h"

#include <stdarg.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#define GB_PROBLEM_BASE "https://gimbal.invalid/problems/"

static const struct {
	const char *type;   /* slug */
	const char *title;  /* its fixed title */
} gb_problem_titles[] = {
	{"invalid-json", "Request body is not a valid JSON object"},
	{"unknown-field", "Unknown field"},
	{"invalid-type", "Wrong type"},
	{"out-of-range", "Value out of range"},
	{"invalid-physics", "Physically invalid model"},
	{"missing-field", "Missing field"},
	{"unknown-kind", "Unknown job kind"},
	{"invalid-combination", "Fields that do not go together"},
	{"out-of-memory", "Out of memory"},
	{"job-failed", "Job failed"},
	{"cancelled", "Job cancelled"},
	{"store-full", "No room in the store"},
};

const char *gb_problem_title(const char *type)
{
	size_t i;

	for (i = 0; i < sizeof gb_problem_titles / sizeof gb_problem_titles[0]; i++)
		if (strcmp(type, gb_problem_titles[i].type) == 0)
			return gb_problem_titles[i].title;
	return "Error";
}

/* Length of the valid UTF-8 sequence at s (1..4), or 0 when the bytes there are not. */
static size_t gb_utf8_seq_len(const unsigned char *s)
{
	unsigned c = s[0], cp;
	size_t n, i;

	if (c < 0x80)
		return 1;
	if (c >= 0xC2 && c <= 0xDF)
		n = 2, cp = c & 0x1F;
	else if (c >= 0xE0 && c <= 0xEF)
		n = 3, cp = c & 0x0F;
	else if (c >= 0xF0 && c <= 0xF4)
		n = 4, cp = c & 0x07;
	else
		return 0;
	for (i = 1; i < n; i++) {
		if ((s[i] & 0xC0) != 0x80)  /* also stops at the NUL */
			return 0;
		cp = (cp << 6) | (s[i] & 0x3F);
	}
	/* Overlong forms, surrogates and code points past U+10FFFF are not UTF-8. */
	if ((n == 3 && cp < 0x800) || (n == 4 && (cp < 0x10000 || cp > 0x10FFFF)) ||
	    (cp >= 0xD800 && cp <= 0xDFFF))
		return 0;
	return n;
}

void gb_utf8_repair(char *s)
{
	unsigned char *u = (unsigned char *)s;
	size_t i = 0, n;

	while (u[i] != '\0') {
		n = gb_utf8_seq_len(u + i);
		if (n > 0) {
			i += n;
			continue;
		}
		/* An incomplete sequence at the very end is what truncation leaves: drop it. */
		if (u[i] >= 0xC2 && u[i] <= 0xF4) {
			size_t j = i + 1;
			while (u[j] != '\0' && (u[j] & 0xC0) == 0x80)
				j++;
			if (u[j] == '\0') {
				u[i] = '\0';
				return;
			}
		}
		u[i++] = '?';
	}
}

int gb_problem_set(gb_problem *p, int status, const char *type, const char *title,
		   const char *pointer, const char *fmt, ...)
{
	va_list ap;

	if (p == NULL)
		return status;
	p->status = status;
	snprintf(p->type, sizeof p->type, "%s", type);
	snprintf(p->title, sizeof p->title, "%s", title ? title : gb_problem_title(type));
	snprintf(p->pointer, sizeof p->pointer, "%s", pointer ? pointer : "");
	va_start(ap, fmt);
	vsnprintf(p->detail, sizeof p->detail, fmt, ap);
	va_end(ap);
	gb_utf8_repair(p->type);
	gb_utf8_repair(p->title);
	gb_utf8_repair(p->pointer);
	gb_utf8_repair(p->detail);
	return status;
}

/* obj[key] = string s; 0 or -1. */
static int gb_problem_put(json_t *obj, const char *key, const char *s)
{
	return json_object_set_new(obj, key, json_string(s));
}

/* Terminate and repair a field of a problem that its caller may have filled by hand. */
static void gb_problem_fix(char *s, size_t size)
{
	s[size - 1] = '\0';
	gb_utf8_repair(s);
}

char *gb_problem_json(const gb_problem *in, const char *instance)
{
	gb_problem copy = *in, *p = &copy;
	char type[sizeof GB_PROBLEM_BASE + sizeof p->type];
	json_t *doc = json_object();
	char *text = NULL;
	int rc = 0;

	if (doc == NULL)
		goto cleanup;
	gb_problem_fix(p->type, sizeof p->type);
	gb_problem_fix(p->title, sizeof p->title);
	gb_problem_fix(p->detail, sizeof p->detail);
	gb_problem_fix(p->pointer, sizeof p->pointer);
	snprintf(type, sizeof type, "%s%.*s", GB_PROBLEM_BASE, (int)sizeof p->type - 1, p->type);
	rc |= gb_problem_put(doc, "type", type);
	rc |= gb_problem_put(doc, "title", p->title);
	rc |= json_object_set_new(doc, "status", json_integer(p->status));
	rc |= gb_problem_put(doc, "detail", p->detail);
	if (p->pointer[0] != '\0')
		rc |= gb_problem_put(doc, "pointer", p->pointer);
	if (instance != NULL)
		rc |= gb_problem_put(doc, "instance", instance);
	if (rc == 0)
		text = json_dumps(doc, JSON_COMPACT);
cleanup:
	json_decref(doc);
	return text;
}
