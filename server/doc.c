/*
 * doc.c: status documents and problems (see doc.h). The status document is written
 * here rather than through Jansson so that the embedded canonical spec keeps its exact
 * number forms (json_dumps would print 2.7 as 2.7000000000000002); stored JSON texts are
 * checked to parse before they are embedded, and a text that does not becomes null.
 */
#include "server/doc.h"

#include <stdint.h>
#include <stdlib.h>
#include <string.h>

#include <jansson.h>

/* Append text verbatim if it is a JSON object, else null. */
static void gb_doc_embed(gb_buf *b, const char *text)
{
	json_t *j = text ? json_loads(text, JSON_REJECT_DUPLICATES, NULL) : NULL;
	size_t n;

	if (!json_is_object(j)) {
		gb_buf_puts(b, "null");
		goto done;
	}
	n = strlen(text);
	while (n > 0 && (text[n - 1] == '\n' || text[n - 1] == ' ' || text[n - 1] == '\r'))
		n--;
	gb_buf_add(b, text, n);
done:
	json_decref(j);
}

static void gb_doc_time(gb_buf *b, const char *key, const char *t)
{
	gb_buf_printf(b, ",\"%s\":", key);
	if (t[0] == '\0')
		gb_buf_puts(b, "null");
	else
		gb_buf_json_str(b, t);
}

int gb_doc_status(gb_buf *b, const gb_row *r, double progress, int cached, int with_spec)
{
	gb_buf_puts(b, "{\"id\":");
	gb_buf_json_str(b, r->id);
	gb_buf_puts(b, ",\"kind\":");
	gb_buf_json_str(b, r->kind);
	gb_buf_puts(b, ",\"status\":");
	gb_buf_json_str(b, gb_state_str(r->state));
	gb_buf_puts(b, ",\"progress\":");
	gb_buf_double(b, progress < 0 ? 0 : progress > 1 ? 1 : progress);
	gb_buf_puts(b, cached ? ",\"cached\":true" : ",\"cached\":false");
	gb_doc_time(b, "created_at", r->created_at);
	gb_doc_time(b, "started_at", r->started_at);
	gb_doc_time(b, "finished_at", r->finished_at);
	if (r->owner[0] != '\0') {   /* run outside the daemon (store.h "Owned rows") */
		gb_buf_puts(b, ",\"owner\":");
		gb_buf_json_str(b, r->owner);
		gb_doc_time(b, "heartbeat_at", r->heartbeat_at);
	}
	if (with_spec) {
		gb_buf_puts(b, ",\"spec\":");
		gb_doc_embed(b, r->spec);
	}
	gb_buf_puts(b, ",\"error\":");
	gb_doc_embed(b, r->error);
	gb_buf_puts(b, "}");
	return b->failed ? -1 : 0;
}

int gb_doc_note(gb_buf *b, const gb_tasks_note *n)
{
	gb_buf_puts(b, ",\"stage\":");
	if (n->stage[0] == '\0') {
		gb_buf_puts(b, "null");
	} else {
		gb_buf_json_str(b, n->stage);
		if (n->param[0] != '\0') {
			gb_buf_puts(b, ",\"parameter\":");
			gb_buf_json_str(b, n->param);
			gb_buf_puts(b, ",\"value\":");
			gb_buf_double(b, n->value);
		}
	}
	/* hundredths of a period: enough to watch, and no 17-digit noise */
	gb_buf_puts(b, ",\"period\":");
	if (n->period >= 0)
		gb_buf_double(b, (double)(int64_t)(n->period * 100 + 0.5) / 100);
	else
		gb_buf_puts(b, "null");
	return b->failed ? -1 : 0;
}

char *gb_doc_problem(const gb_problem *p, const char *instance, const char *key,
		     const char *value)
{
	char *text = gb_problem_json(p, instance), *out = NULL;
	json_t *j = NULL;

	if (text == NULL || key == NULL || value == NULL)
		return text;
	j = json_loads(text, 0, NULL);
	if (j == NULL || json_object_set_new(j, key, json_string(value)) != 0)
		goto done;
	out = json_dumps(j, JSON_COMPACT);
done:
	json_decref(j);
	if (out == NULL)
		return text;
	free(text);
	return out;
}
