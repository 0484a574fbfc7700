/*
 * routes.h: the HTTP contract of API.md, one handler per route, and the dispatch from
 * method and path to them (with CORS preflight, bearer auth, 404 and 405).
 */
#ifndef GB_ROUTES_H
#define GB_ROUTES_H

#include <microhttpd.h>

#include "server/http.h"

/* Answer the complete request req for method and url (runs on MHD's polling thread). */
enum MHD_Result gb_routes_dispatch(gb_server *srv, struct MHD_Connection *c, const char *url,
				   const char *method, gb_req *req);

/* The OpenAPI document, embedded at build time from server/openapi.json. */
extern const char gb_openapi_json[];
extern const unsigned long gb_openapi_json_len;

#endif
