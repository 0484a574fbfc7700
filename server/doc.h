/*
 * doc.h: the JSON documents the server writes about jobs: the status document of
 * API.md, and problems with server-side members.
 */
#ifndef GB_DOC_H
#define GB_DOC_H

#include "api/api.h"
#include "server/buf.h"
#include "server/store.h"
#include "server/tasks.h"

/*
 * Append the status document of r to b: id, kind, status, progress, cached, the three
 * times (null where not reached), the canonical spec (when with_spec; the stored text
 * verbatim, so numbers read exactly as the canonical form writes them) and error (the
 * stored problem, or null). 0, or -1 on ENOMEM.
 */
int gb_doc_status(gb_buf *b, const gb_row *r, double progress, int cached, int with_spec);

/* Append the members of a job's stage (a leading comma each): "stage" (null before the
 * job's tasks reported one) and, when it has one, "parameter" and "value" (the swept
 * parameter); "period", the forcing periods reached in the integration in progress (to
 * 0.01; null where the stage integrates none). 0, or -1 on ENOMEM. */
int gb_doc_note(gb_buf *b, const gb_tasks_note *n);

/* The problem as JSON text (malloc'd; caller frees), with instance when not NULL and
 * one more string member key: value when key is not NULL ("job_status" for a job in
 * the wrong state, "parameter" for a bad query parameter). NULL on ENOMEM. */
char *gb_doc_problem(const gb_problem *p, const char *instance, const char *key,
		     const char *value);

#endif
