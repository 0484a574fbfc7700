/*
 * desc.c: validation, canonical text and OpenAPI schema of a spec from its table of
 * field descriptions (desc.h).
 *
 * Validation order, so that the first error reported is deterministic: at each level
 * the unknown keys first (in document order), then the rows in table order, each row's
 * check right after it. Messages name the field by its JSON pointer and say the bound
 * ("t_end = -1 must be in (0, 1e+07]"), and, for a default made by a rule, which rule
 * made the value that failed.
 */
#include "api/desc.h"

#include <math.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "core/model.h"

#define GB_DESC_MAX_ROWS 48   /* rows of one table */

/* ---- reading ------------------------------------------------------------------- */

static size_t gb_desc_nnames(const gb_fdesc *f)
{
	size_t n = 0;

	if (f->nnames)
		return f->nnames;
	while (f->names[n] != NULL)
		n++;
	return n;
}

double gb_desc_default(const gb_fdesc *f, const gb_fctx *c)
{
	return f->dflt_rule ? f->dflt_rule(f, c) : f->dflt;
}

/* The bound of f in words: "in [lo, hi]", "> lo", "<= hi". */
static void gb_desc_bounds(const gb_fdesc *f, char *buf, size_t size)
{
	unsigned fl = f->flags;

	if ((fl & GB_FD_MIN) && (fl & GB_FD_MAX))
		snprintf(buf, size, "in %c%.17g, %.17g%c", fl & GB_FD_MIN_OPEN ? '(' : '[',
			 f->lo, f->hi, fl & GB_FD_MAX_OPEN ? ')' : ']');
	else if (fl & GB_FD_MIN)
		snprintf(buf, size, "%s %.17g", fl & GB_FD_MIN_OPEN ? ">" : ">=", f->lo);
	else if (fl & GB_FD_MAX)
		snprintf(buf, size, "%s %.17g", fl & GB_FD_MAX_OPEN ? "<" : "<=", f->hi);
	else
		buf[0] = '\0';
}

static int gb_desc_in_bounds(const gb_fdesc *f, double d)
{
	unsigned fl = f->flags;

	if ((fl & GB_FD_MIN) && !((fl & GB_FD_MIN_OPEN) ? d > f->lo : d >= f->lo))
		return 0;
	if ((fl & GB_FD_MAX) && !((fl & GB_FD_MAX_OPEN) ? d < f->hi : d <= f->hi))
		return 0;
	return 1;
}

int gb_desc_check_bounds(const gb_fdesc *f, double d, const char *ptr, gb_problem *p)
{
	char bounds[96];

	if (gb_desc_in_bounds(f, d))
		return 0;
	gb_desc_bounds(f, bounds, sizeof bounds);
	return gb_problem_set(p, 422, "out-of-range", NULL, ptr, "%s = %.17g must be %s "
			      "(the bounds of %s)", ptr, d, bounds, f->name);
}

static void gb_desc_store_integer(const gb_fdesc *f, void *spec, double d)
{
	if (f->flags & GB_FD_AS_INT)
		*GB_FD_AT(spec, f->off, int) = (int)d;
	else if (f->flags & GB_FD_AS_SIZE)
		*GB_FD_AT(spec, f->off, size_t) = (size_t)d;
	else
		*GB_FD_AT(spec, f->off, long) = (long)d;
}

static double gb_desc_load_integer(const gb_fdesc *f, const void *spec)
{
	if (f->flags & GB_FD_AS_INT)
		return (double)*GB_FD_AT(spec, f->off, const int);
	if (f->flags & GB_FD_AS_SIZE)
		return (double)*GB_FD_AT(spec, f->off, const size_t);
	return (double)*GB_FD_AT(spec, f->off, const long);
}

/*
 * A time given as {"periods": n} (GB_FD_TIME) at ptr: *d = n T, n finite and >= 0, as
 * the double n * 2 * pi / eta (rounded in that order, as README's 300 T =
 * 15707.963267948966 and the dashboard's "300 T" are), so the tau a user computes that
 * way is the same spec.
 */
static int gb_desc_periods(const json_t *v, const char *ptr, const gb_fctx *c, double *d,
			   gb_problem *p)
{
	static const char *const known[] = { "periods", NULL };
	double eta = c->model != NULL ? c->model->eta : 0, n;
	char sub[272];

	if (gb_field_check_keys(v, ptr, known, p))
		return -1;
	gb_pointer_join(sub, sizeof sub, ptr, "periods");
	if (json_object_get(v, "periods") == NULL)
		return gb_problem_set(p, 422, "missing-field", NULL, sub, "a time in forcing "
				      "periods is {\"periods\": n}; or give the time in tau as a "
				      "number");
	if (gb_field_number(json_object_get(v, "periods"), sub, &n, p))
		return -1;
	if (!(n >= 0) || !(eta > 0))
		return gb_problem_set(p, 422, "out-of-range", NULL, sub, "periods = %.17g must "
				      "be >= 0", n);
	*d = n * 2 * M_PI / eta;
	return 0;
}

int gb_desc_read(const gb_fdesc *f, const json_t *obj, const char *base, gb_fctx *c,
		 int *given, gb_problem *p)
{
	const json_t *v = json_object_get(obj, f->name);
	char ptr[256], bounds[96];
	double d;

	gb_pointer_join(ptr, sizeof ptr, base, f->name);
	*given = v != NULL;
	if (v == NULL) {
		if (f->flags & GB_FD_OPTIONAL)
			return 0;
		d = gb_desc_default(f, c);
	} else if ((f->flags & GB_FD_TIME) && json_is_object(v)) {
		if (gb_desc_periods(v, ptr, c, &d, p))
			return -1;
	} else if (gb_field_number(v, ptr, &d, p)) {
		return -1;
	}
	if (f->type == GB_F_INTEGER && d != floor(d))
		return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
				      "%s = %.17g must be an integer", f->name, d);
	if (!(f->flags & GB_FD_CORE_BOUNDS) && !gb_desc_in_bounds(f, d)) {
		gb_desc_bounds(f, bounds, sizeof bounds);
		if (v == NULL && f->dflt_doc != NULL)
			return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
					      "the default %s: %s = %.17g must be %s",
					      f->dflt_doc, f->name, d, bounds);
		return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
				      "%s = %.17g must be %s", f->name, d, bounds);
	}
	if (f->type == GB_F_INTEGER)
		gb_desc_store_integer(f, c->spec, d);
	else
		*GB_FD_AT(c->spec, f->off, double) = d;
	return 0;
}

static int gb_desc_enum(const gb_fdesc *f, const json_t *v, const char *ptr, void *spec,
			gb_problem *p)
{
	size_t i, n = gb_desc_nnames(f), len = 0;
	char list[320] = "";

	*GB_FD_AT(spec, f->off, int) = (int)f->dflt;
	if (v == NULL)
		return 0;
	if (json_is_string(v))
		for (i = 0; i < n; i++)
			if (strcmp(json_string_value(v), f->names[i]) == 0) {
				*GB_FD_AT(spec, f->off, int) = (int)i;
				return 0;
			}
	for (i = 0; i < n && len < sizeof list; i++)
		len += (size_t)snprintf(list + len, sizeof list - len, "%s\"%s\"", i ? ", " : "",
					f->names[i]);
	if (!json_is_string(v))
		return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
				      "%s must be one of %s, not %s", ptr, list,
				      gb_json_type_name(v));
	return gb_problem_set(p, 422, "out-of-range", NULL, ptr,
			      "%s must be one of %s, not \"%.60s\"", ptr, list,
			      json_string_value(v));
}

static int gb_desc_state(const gb_fdesc *f, const json_t *v, const char *ptr, gb_fctx *c,
			 gb_problem *p)
{
	double *x = GB_FD_AT(c->spec, f->off, double);
	gb_error err = { 0 };
	char ip[sizeof err.field + 1];
	size_t i;

	memcpy(x, f->dflt_state, 3 * sizeof *x);
	if (v != NULL) {
		if (!json_is_array(v))
			return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
					      "%s must be an array of 3 numbers, not %s", ptr,
					      gb_json_type_name(v));
		if (json_array_size(v) != 3)
			return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
					      "%s must hold exactly 3 numbers (alpha_dot, beta, "
					      "beta_dot), not %zu", ptr, json_array_size(v));
		for (i = 0; i < 3; i++) {
			gb_pointer_index(ip, sizeof ip, ptr, i);
			if (gb_field_number(json_array_get(v, i), ip, &x[i], p))
				return -1;
		}
	}
	/* Bounded, with a finite right-hand side: refused now rather than failing later. */
	if (gb_model_check_state(c->model, x, ptr + 1, &err) == GB_OK)
		return 0;
	snprintf(ip, sizeof ip, "/%s", err.field);
	return gb_problem_set(p, 422, "out-of-range", NULL, ip, "%s", err.msg);
}

static int gb_desc_row(const gb_fdesc *f, const json_t *obj, const char *base, gb_fctx *c,
		       gb_problem *p)
{
	const json_t *v = json_object_get(obj, f->name);
	char ptr[256];
	int given = v != NULL, rc = 0;

	gb_pointer_join(ptr, sizeof ptr, base, f->name);
	if (v == NULL && (f->flags & GB_FD_REQUIRED))
		return gb_problem_set(p, 422, "missing-field", NULL, ptr, "%s is required", ptr);
	switch (f->type) {
	case GB_F_NUMBER:
	case GB_F_INTEGER:
		rc = gb_desc_read(f, obj, base, c, &given, p);
		break;
	case GB_F_BOOL:
		*GB_FD_AT(c->spec, f->off, int) = f->dflt != 0;
		if (v != NULL && !json_is_boolean(v))
			rc = gb_problem_set(p, 422, "invalid-type", NULL, ptr,
					    "%s must be true or false, not %s", ptr,
					    gb_json_type_name(v));
		else if (v != NULL)
			*GB_FD_AT(c->spec, f->off, int) = json_is_true(v);
		break;
	case GB_F_ENUM:
		rc = gb_desc_enum(f, v, ptr, c->spec, p);
		break;
	case GB_F_STATE:
		rc = gb_desc_state(f, v, ptr, c, p);
		break;
	case GB_F_OBJECT:
		if (v != NULL && !json_is_object(v))
			return gb_problem_set(p, 422, "invalid-type", NULL, ptr,
					      "%s must be an object, not %s", ptr,
					      gb_json_type_name(v));
		if (v == NULL && !(f->flags & GB_FD_ABSENT_EMPTY))
			break;
		if (v == NULL) {
			json_t *empty = json_object();

			if (empty == NULL)
				return gb_problem_set(p, 500, "out-of-memory", NULL, "",
						      "out of memory");
			rc = gb_desc_parse(f->sub, empty, ptr, c, p);
			json_decref(empty);
		} else {
			rc = gb_desc_parse(f->sub, v, ptr, c, p);
		}
		break;
	case GB_F_KIND:
		break;
	case GB_F_CUSTOM:
		rc = f->custom->parse(obj, base, f, c, p);
		break;
	}
	if (rc != 0)
		return -1;
	if (f->given_off)
		*GB_FD_AT(c->spec, f->given_off, int) = given;
	return f->check ? f->check(c, f, ptr, p) : 0;
}

int gb_desc_parse(const gb_fdesc *f, const json_t *obj, const char *base, gb_fctx *c,
		  gb_problem *p)
{
	const char *known[GB_DESC_MAX_ROWS + 1];
	size_t n;

	for (n = 0; f[n].name != NULL && n < GB_DESC_MAX_ROWS; n++)
		known[n] = f[n].name;
	known[n] = NULL;
	if (gb_field_check_keys(obj, base, known, p))
		return -1;
	for (; f->name != NULL; f++)
		if (gb_desc_row(f, obj, base, c, p))
			return -1;
	return 0;
}

/* ---- canonical text -------------------------------------------------------------- */

static int gb_desc_cmp(const void *a, const void *b)
{
	return strcmp((*(const gb_fdesc *const *)a)->name, (*(const gb_fdesc *const *)b)->name);
}

/* Whether row f is written; the value of a number or integer in *d. */
static int gb_desc_written(const gb_fdesc *f, const void *spec)
{
	double d = 0;

	if (f->flags & GB_FD_NO_CANON)
		return 0;
	if (f->type == GB_F_OBJECT && !(f->flags & GB_FD_ABSENT_EMPTY))
		return f->given_off && *GB_FD_AT(spec, f->given_off, const int);
	if (f->type == GB_F_NUMBER)
		d = *GB_FD_AT(spec, f->off, const double);
	else if (f->type == GB_F_INTEGER)
		d = gb_desc_load_integer(f, spec);
	else if (f->type == GB_F_ENUM || f->type == GB_F_BOOL)
		d = *GB_FD_AT(spec, f->off, const int);
	if (f->flags & GB_FD_OPTIONAL)
		return f->given_off ? *GB_FD_AT(spec, f->given_off, const int) : d != 0;
	if (f->flags & GB_FD_OMIT_DEFAULT)
		return d != f->dflt;
	return 1;
}

static void gb_desc_value(const gb_fdesc *f, const char *kind, const void *spec,
			  gb_strbuf *b)
{
	const double *x;
	char num[32];

	switch (f->type) {
	case GB_F_NUMBER:
		gb_strbuf_add_double(b, *GB_FD_AT(spec, f->off, const double));
		break;
	case GB_F_INTEGER:
		snprintf(num, sizeof num, "%.0f", gb_desc_load_integer(f, spec));
		gb_strbuf_add(b, num);
		break;
	case GB_F_BOOL:
		gb_strbuf_add(b, *GB_FD_AT(spec, f->off, const int) ? "true" : "false");
		break;
	case GB_F_ENUM:
		gb_strbuf_add(b, "\"");
		gb_strbuf_add(b, f->names[*GB_FD_AT(spec, f->off, const int)]);
		gb_strbuf_add(b, "\"");
		break;
	case GB_F_STATE:
		x = GB_FD_AT(spec, f->off, const double);
		gb_strbuf_add(b, "[");
		gb_strbuf_add_double(b, x[0]);
		gb_strbuf_add(b, ",");
		gb_strbuf_add_double(b, x[1]);
		gb_strbuf_add(b, ",");
		gb_strbuf_add_double(b, x[2]);
		gb_strbuf_add(b, "]");
		break;
	case GB_F_OBJECT:
		gb_desc_canonical(f->sub, NULL, spec, b);
		break;
	case GB_F_KIND:
		gb_strbuf_add(b, "\"");
		gb_strbuf_add(b, kind);
		gb_strbuf_add(b, "\"");
		break;
	case GB_F_CUSTOM:
		break;
	}
}

void gb_desc_canonical(const gb_fdesc *f, const char *kind, const void *spec, gb_strbuf *b)
{
	const gb_fdesc *rows[GB_DESC_MAX_ROWS];
	size_t n = 0, i, out = 0;

	for (; f->name != NULL && n < GB_DESC_MAX_ROWS; f++)
		rows[n++] = f;
	qsort(rows, n, sizeof rows[0], gb_desc_cmp);
	gb_strbuf_add(b, "{");
	for (i = 0; i < n; i++) {
		gb_strbuf tmp;

		if (!gb_desc_written(rows[i], spec))
			continue;
		if (rows[i]->type == GB_F_CUSTOM) {
			/* the hook may decline: write into a side buffer first */
			gb_strbuf_init(&tmp);
			if (!rows[i]->custom->canonical(rows[i], spec, &tmp)) {
				gb_strbuf_clear(&tmp);
				continue;
			}
		}
		gb_strbuf_add(b, out++ ? ",\"" : "\"");
		gb_strbuf_add(b, rows[i]->name);
		gb_strbuf_add(b, "\":");
		if (rows[i]->type == GB_F_CUSTOM) {
			if (tmp.failed)
				b->failed = 1;
			else if (tmp.s != NULL)
				gb_strbuf_add(b, tmp.s);
			gb_strbuf_clear(&tmp);
		} else {
			gb_desc_value(rows[i], kind, spec, b);
		}
	}
	gb_strbuf_add(b, "}");
}

/* ---- OpenAPI schema ---------------------------------------------------------------- */

/* A real or an integer JSON value of d (integers stay integers in the document). */
static json_t *gb_desc_num(double d, int integer)
{
	return integer ? json_integer((json_int_t)d) : json_real(d);
}

/* The description of a row: its doc, and its default rule in words. */
static json_t *gb_desc_doc(const gb_fdesc *f)
{
	char text[768];

	if (f->dflt_doc != NULL)
		snprintf(text, sizeof text, "%s%sDefault: %s.", f->doc ? f->doc : "",
			 f->doc ? " " : "", f->dflt_doc);
	else
		snprintf(text, sizeof text, "%s", f->doc ? f->doc : "");
	return json_string(text);
}

json_t *gb_desc_field_schema(const gb_fdesc *f)
{
	json_t *s = NULL, *form = NULL, *arr;
	size_t i, n;
	int integer = f->type == GB_F_INTEGER;

	switch (f->type) {
	case GB_F_NUMBER:
	case GB_F_INTEGER:
		s = json_pack("{s:s}", "type", integer ? "integer" : "number");
		if (s == NULL)
			return NULL;
		if (f->flags & GB_FD_MIN) {
			json_object_set_new(s, "minimum", gb_desc_num(f->lo, integer));
			if (f->flags & GB_FD_MIN_OPEN)
				json_object_set_new(s, "exclusiveMinimum", json_true());
		}
		if (f->flags & GB_FD_MAX) {
			json_object_set_new(s, "maximum", gb_desc_num(f->hi, integer));
			if (f->flags & GB_FD_MAX_OPEN)
				json_object_set_new(s, "exclusiveMaximum", json_true());
		}
		if (!f->dflt_rule && !(f->flags & (GB_FD_OPTIONAL | GB_FD_REQUIRED)))
			json_object_set_new(s, "default", gb_desc_num(f->dflt, integer));
		if (f->flags & GB_FD_TIME)   /* tau, or {"periods": n} (the shared Periods) */
			s = json_pack("{s:[o,{s:s}]}", "oneOf", s, "$ref",
				      "#/components/schemas/Periods");
		break;
	case GB_F_BOOL:
		s = json_pack("{s:s,s:b}", "type", "boolean", "default", f->dflt != 0);
		break;
	case GB_F_ENUM:
		arr = json_array();
		n = gb_desc_nnames(f);
		for (i = 0; arr != NULL && i < n; i++)
			json_array_append_new(arr, json_string(f->names[i]));
		s = json_pack("{s:s,s:o,s:s}", "type", "string", "enum", arr, "default",
			      f->names[(size_t)f->dflt]);
		break;
	case GB_F_STATE:
		s = json_pack("{s:[{s:s}],s:[f,f,f]}", "allOf", "$ref",
			      "#/components/schemas/State", "default", f->dflt_state[0],
			      f->dflt_state[1], f->dflt_state[2]);
		break;
	case GB_F_OBJECT:
		if (f->schema_ref != NULL) {
			char ref[128];

			snprintf(ref, sizeof ref, "#/components/schemas/%s", f->schema_ref);
			s = json_pack("{s:[{s:s}]}", "allOf", "$ref", ref);
		} else {
			s = gb_desc_schema(f->sub, NULL, NULL);
		}
		break;
	case GB_F_KIND:
		return NULL;    /* made by gb_desc_schema, which knows the kind */
	case GB_F_CUSTOM:
		s = f->custom->schema(f);
		break;
	}
	if (s == NULL)
		return NULL;
	if ((f->doc != NULL || f->dflt_doc != NULL) && json_object_get(s, "description") == NULL)
		json_object_set_new(s, "description", gb_desc_doc(f));
	if (f->form != NULL) {
		form = json_loads(f->form, JSON_REJECT_DUPLICATES, NULL);
		if (form == NULL) {     /* a broken hint is a build-time failure */
			json_decref(s);
			return NULL;
		}
		json_object_set_new(s, "x-gimbal-form", form);
	}
	return s;
}

json_t *gb_desc_schema(const gb_fdesc *f, const char *kind, const char *doc)
{
	json_t *s = json_pack("{s:s,s:b,s:{}}", "type", "object", "additionalProperties", 0,
			      "properties");
	json_t *props = json_object_get(s, "properties"), *req = json_array(), *fs;

	if (s == NULL || req == NULL)
		goto fail;
	if (doc != NULL)
		json_object_set_new(s, "description", json_string(doc));
	for (; f->name != NULL; f++) {
		if (f->type == GB_F_KIND) {
			fs = json_pack("{s:s,s:[s]}", "type", "string", "enum", kind);
			json_array_append_new(req, json_string(f->name));
		} else {
			fs = gb_desc_field_schema(f);
		}
		if (fs == NULL || json_object_set_new(props, f->name, fs) != 0)
			goto fail;
		if (f->flags & GB_FD_REQUIRED)
			json_array_append_new(req, json_string(f->name));
	}
	if (json_array_size(req) > 0)
		json_object_set(s, "required", req);
	json_decref(req);
	return s;
fail:
	json_decref(req);
	json_decref(s);
	return NULL;
}
