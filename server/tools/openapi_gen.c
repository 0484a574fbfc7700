/*
 * openapi_gen.c: build-time tool. Puts the served OpenAPI document together
 * (gb_openapi_document: server/openapi.json, the spec schemas from api/'s field
 * descriptions, the examples of server/openapi_examples.json) and writes it as JSON.
 *
 * usage: gimbal_openapi_gen BASE.json EXAMPLES.json OUTPUT.json
 */
#include <stdio.h>
#include <stdlib.h>

#include "api/api.h"

#include "server/tools/read_file.h"


int main(int argc, char **argv)
{
	char *base = NULL, *ex = NULL, *doc = NULL;
	size_t nb = 0, ne = 0, nd = 0;
	gb_problem p = {0};
	FILE *out = NULL;
	int rc = 1;

	if (argc != 4) {
		fprintf(stderr, "usage: %s BASE.json EXAMPLES.json OUTPUT.json\n", argv[0]);
		return 2;
	}
	base = (char *)gb_tool_read(argv[1], &nb);
	ex = (char *)gb_tool_read(argv[2], &ne);
	if (base == NULL || ex == NULL) {
		fprintf(stderr, "%s: cannot read an input\n", argv[0]);
		goto done;
	}
	if (gb_openapi_document(base, nb, ex, ne, &doc, &nd, &p)) {
		fprintf(stderr, "%s: %s\n", argv[0], p.detail);
		goto done;
	}
	out = fopen(argv[3], "w");
	if (out == NULL || fwrite(doc, 1, nd, out) != nd) {
		fprintf(stderr, "%s: cannot write\n", argv[3]);
		goto done;
	}
	rc = fclose(out) == 0 ? 0 : 1;
	out = NULL;
done:
	if (out != NULL)
		fclose(out);
	if (rc != 0 && argc == 4)
		remove(argv[3]);
	free(base);
	free(ex);
	free(doc);
	return rc;
}
