/*
 * hot.h: the answers of recent cache hits of POST /v1/jobs, by the bytes of the body.
 *
 * A POST of a spec already computed answers 200 with the job's status document. That
 * document never changes once the job is done (a done row is final: no later write
 * touches it), and the same body bytes always parse to the same canonical spec (the
 * core version is fixed in a process; a from_job reference names a done, immutable
 * result), so the answer can be kept by the SHA-256 of the body: the next identical
 * POST skips the parse, the canonical form, the id, the store's read and the document
 * (~45 us of CPU on this machine's cores; see gimbal bench http).
 *
 * GB_HOT_SLOTS slots, direct-mapped by the digest (a newer entry replaces the one in
 * its slot); documents over GB_HOT_DOC_MAX bytes are not kept, so the cache holds at
 * most GB_HOT_SLOTS * GB_HOT_DOC_MAX bytes. Only done jobs go in. It lives as long as
 * the daemon: a store file replaced under a running daemon is not seen by it.
 *
 * Thread-safety: every function may be called from any thread (one mutex).
 */
#ifndef GB_HOT_H
#define GB_HOT_H

#include <stddef.h>

#include "server/hash.h"

#define GB_HOT_SLOTS 256
#define GB_HOT_DOC_MAX 16384

typedef struct gb_hot gb_hot;

/* A new, empty cache; NULL when out of memory. */
gb_hot *gb_hot_new(void);
/* Free h and every document in it; NULL does nothing. */
void gb_hot_free(gb_hot *h);

/* The answer kept for body: 1 with *doc (malloc'd copy, NUL-terminated; the caller
 * frees), *doc_len and id filled; 0 (nothing set) when not kept, h NULL, or out of
 * memory. */
int gb_hot_get(gb_hot *h, const void *body, size_t len, char id[GB_ID_LEN + 1],
	       char **doc, size_t *doc_len);
/* Keep doc (copied) as the answer for body, of the done job id; a document over
 * GB_HOT_DOC_MAX, h NULL or no memory: nothing kept. */
void gb_hot_put(gb_hot *h, const void *body, size_t len, const char *id, const char *doc,
		size_t doc_len);

#endif
