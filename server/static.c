/*
 * static.c: the dashboard's embedded files (see static.h).
 *
 * A lookup is a linear scan of a handful of names; the bytes are never copied (MHD sends
 * them from the program's read-only data).
 */
#include "server/static.h"

#include <string.h>

#include "server/http.h"

const gb_static_file *gb_static_find(const char *url)
{
	const gb_static_file *f;

	if (url[0] != '/')
		return NULL;
	url = url[1] == '\0' ? "index.html" : url + 1;
	for (f = gb_static_files; f->name != NULL; f++)
		if (strcmp(f->name, url) == 0)
			return f;
	return NULL;
}

enum MHD_Result gb_static_send(gb_server *srv, struct MHD_Connection *c,
			       const gb_static_file *f)
{
	int fresh = gb_http_etag_matches(c, f->etag);
	struct MHD_Response *r;

	/* PERSISTENT: the bytes are static data, neither copied nor freed. */
	r = MHD_create_response_from_buffer(fresh ? 0 : f->len, fresh ? (void *)"" : (void *)f->data,
					    MHD_RESPMEM_PERSISTENT);
	if (r != NULL) {
		if (!fresh)
			MHD_add_response_header(r, MHD_HTTP_HEADER_CONTENT_TYPE, f->ctype);
		MHD_add_response_header(r, MHD_HTTP_HEADER_ETAG, f->etag);
		MHD_add_response_header(r, MHD_HTTP_HEADER_CACHE_CONTROL, "no-cache");
		MHD_add_response_header(r, "X-Content-Type-Options", "nosniff");
	}
	return gb_http_queue(srv, c, fresh ? 304 : 200, r);
}
