/*
 * static.h: the dashboard's files (server/dashboard/), embedded in the program at build
 * time by tools/embed_files.c, and their answers.
 *
 * Embedded rather than read from the source tree, so that `gimbal serve` started from any
 * directory, or an installed copy of the program, serves the page it was built with, and
 * a request never touches the disk. Each file is served at /NAME (index.html also at /);
 * the page refers to its parts by relative names, so the same folder also works when
 * another web server hosts it (the page then talks to the service named by ?api=).
 *
 * Everything here is read-only data: safe from any thread.
 */
#ifndef GB_STATIC_H
#define GB_STATIC_H

#include <microhttpd.h>

#include "server/server.h"

/* One embedded file. The generated table ends with an entry whose name is NULL. */
typedef struct gb_static_file {
	const char *name;              /* file name in server/dashboard/, e.g. "app.js" */
	const char *ctype;             /* Content-Type, from the file's extension */
	const unsigned char *data;     /* its bytes */
	unsigned long len;             /* how many */
	const char *etag;              /* strong ETag (quoted): a prefix of the SHA-256 */
} gb_static_file;

/* The embedded files (generated). */
extern const gb_static_file gb_static_files[];

/* The file that url names ("/" is index.html), or NULL when none does. */
const gb_static_file *gb_static_find(const char *url);

/* Answer a GET or HEAD of f: 200 with the bytes, or 304 when If-None-Match holds its
 * ETag. Responses say Cache-Control: no-cache, so a rebuilt program's page is seen at
 * once (revalidation costs one 304). */
enum MHD_Result gb_static_send(gb_server *srv, struct MHD_Connection *c,
			       const gb_static_file *f);

#endif
