/*
 * buf.h: a growable byte buffer with a size cap, for the text the server writes (status
 * documents, event streams, metrics) and the request bodies it reads.
 *
 * Invariant: data is NUL-terminated after len bytes whenever data != NULL, so a buffer
 * of text can be handed to C string functions; len never exceeds cap. A failed append
 * (allocation failure or cap reached) leaves the buffer unchanged and sets failed, so a
 * writer may append freely and check once at the end.
 */
#ifndef GB_BUF_H
#define GB_BUF_H

#include <stddef.h>

typedef struct gb_buf {
	char *data;     /* the bytes, NUL-terminated; NULL until the first append */
	size_t len;     /* bytes in use */
	size_t size;    /* bytes allocated */
	size_t cap;     /* largest len allowed; 0 means no cap */
	int failed;     /* set by the first append that could not be done */
} gb_buf;

/* Empty buffer that never holds more than cap bytes (0: no cap). Caller owns storage. */
void gb_buf_init(gb_buf *b, size_t cap);
/* Free the bytes; the buffer is empty and usable again. */
void gb_buf_clear(gb_buf *b);
/* Take the bytes (malloc'd, NUL-terminated; caller frees) and leave b empty. */
char *gb_buf_steal(gb_buf *b, size_t *len);

/* Append; 0 on success, -1 (and b->failed) when out of memory or past the cap. */
int gb_buf_add(gb_buf *b, const void *p, size_t n);
int gb_buf_puts(gb_buf *b, const char *s);
int gb_buf_printf(gb_buf *b, const char *fmt, ...) __attribute__((format(printf, 2, 3)));
/* Append s as a JSON string literal, quotes included, escaping what JSON requires. */
int gb_buf_json_str(gb_buf *b, const char *s);
/* Append a finite double in the api's canonical form (non-finite values become 0). */
int gb_buf_double(gb_buf *b, double d);

#endif
