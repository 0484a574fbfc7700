/*
 * embed.c: build-time tool. Checks that a JSON file parses (Jansson, duplicate keys
 * rejected, an object with an "openapi" member) and writes it as a C source that
 * defines `const char SYMBOL[]` (NUL-terminated) and `const unsigned long SYMBOL_len`.
 * A broken server/openapi.json therefore fails the build, not a client.
 *
 * usage: gimbal_embed INPUT.json OUTPUT.c SYMBOL
 */
#include <stdio.h>
#include <stdlib.h>

#include <jansson.h>

#include "server/tools/read_file.h"


int main(int argc, char **argv)
{
	unsigned char *data = NULL;
	json_error_t jerr;
	json_t *doc = NULL;
	FILE *out = NULL;
	size_t len = 0, i;
	int rc = 1;

	if (argc != 4) {
		fprintf(stderr, "usage: %s INPUT.json OUTPUT.c SYMBOL\n", argv[0]);
		return 2;
	}
	data = gb_tool_read(argv[1], &len);
	if (data == NULL) {
		fprintf(stderr, "%s: cannot read\n", argv[1]);
		goto done;
	}
	doc = json_loadb((const char *)data, len, JSON_REJECT_DUPLICATES, &jerr);
	if (doc == NULL) {
		fprintf(stderr, "%s:%d:%d: %s\n", argv[1], jerr.line, jerr.column, jerr.text);
		goto done;
	}
	if (!json_is_object(doc) || !json_is_string(json_object_get(doc, "openapi"))) {
		fprintf(stderr, "%s: not an OpenAPI document (no \"openapi\" member)\n", argv[1]);
		goto done;
	}
	out = fopen(argv[2], "w");
	if (out == NULL) {
		fprintf(stderr, "%s: cannot write\n", argv[2]);
		goto done;
	}
	fprintf(out, "/* Generated from %s by gimbal_embed; do not edit. */\n", argv[1]);
	fprintf(out, "extern const char %s[];\nextern const unsigned long %s_len;\n",
		argv[3], argv[3]);
	fprintf(out, "const char %s[] = {", argv[3]);
	for (i = 0; i < len; i++)
		fprintf(out, "%s%d,", i % 16 ? "" : "\n\t", data[i]);
	fprintf(out, "\n\t0\n};\nconst unsigned long %s_len = %zuUL;\n", argv[3], len);
	rc = fclose(out) == 0 ? 0 : 1;
	out = NULL;
done:
	if (out != NULL)
		fclose(out);
	if (rc != 0 && argc == 4)
		remove(argv[2]);
	json_decref(doc);
	free(data);
	return rc;
}
