/*
 * embed_files.c: build-time tool. Writes the files of server/dashboard/ as a C source
 * defining the table gb_static_files of server/static.h: each file's name, its
 * Content-Type (from the extension), its bytes and a strong ETag (the first 32 hex
 * digits of its SHA-256, by GnuTLS). A file whose name has characters other than
 * [a-z0-9._-], or an extension without a known type, fails the build, so nothing is
 * served with a guessed type.
 *
 * usage: gimbal_embed_files OUTPUT.c FILE...
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <gnutls/crypto.h>
#include <gnutls/gnutls.h>

#include "server/tools/read_file.h"

/* Extension -> Content-Type. */
static const char *const gb_types[][2] = {
	{".html", "text/html; charset=utf-8"},
	{".css", "text/css; charset=utf-8"},
	{".js", "text/javascript; charset=utf-8"},
	{".json", "application/json"},
	{".svg", "image/svg+xml"},
	{".png", "image/png"},
	{".txt", "text/plain; charset=utf-8"},
};


/* The Content-Type of name, or NULL when its name is not allowed. */
static const char *gb_embed_type(const char *name)
{
	const char *dot = strrchr(name, '.'), *p;
	size_t i;

	if (name[0] == '\0' || name[0] == '.' || dot == NULL)
		return NULL;
	for (p = name; *p != '\0'; p++)
		if (!((*p >= 'a' && *p <= 'z') || (*p >= '0' && *p <= '9') || *p == '.' ||
		      *p == '_' || *p == '-'))
			return NULL;
	for (i = 0; i < sizeof gb_types / sizeof gb_types[0]; i++)
		if (strcmp(dot, gb_types[i][0]) == 0)
			return gb_types[i][1];
	return NULL;
}

/* Write one file as the array gb_static_data_K; its ETag into etag (33 bytes). */
static int gb_embed_one(FILE *out, const char *path, size_t k, char etag[33])
{
	unsigned char *data, digest[32];
	size_t len = 0, i;

	data = gb_tool_read(path, &len);
	if (data == NULL) {
		fprintf(stderr, "%s: cannot read\n", path);
		return -1;
	}
	if (gnutls_hash_fast(GNUTLS_DIG_SHA256, data, len, digest) != 0) {
		fprintf(stderr, "%s: SHA-256 failed\n", path);
		free(data);
		return -1;
	}
	for (i = 0; i < 16; i++)
		snprintf(etag + 2 * i, 3, "%02x", digest[i]);
	fprintf(out, "static const unsigned char gb_static_data_%zu[] = {", k);
	for (i = 0; i < len; i++)
		fprintf(out, "%s%d,", i % 16 ? "" : "\n\t", data[i]);
	fprintf(out, "\n\t0\n};\n");
	free(data);
	return 0;
}

int main(int argc, char **argv)
{
	char (*etags)[33] = NULL;
	FILE *out = NULL;
	int rc = 1, i;

	if (argc < 3) {
		fprintf(stderr, "usage: %s OUTPUT.c FILE...\n", argv[0]);
		return 2;
	}
	etags = calloc((size_t)argc, sizeof *etags);
	out = fopen(argv[1], "w");
	if (etags == NULL || out == NULL) {
		fprintf(stderr, "%s: cannot write\n", argv[1]);
		goto done;
	}
	fprintf(out, "/* Generated from server/dashboard/ by gimbal_embed_files; do not edit. */\n"
		"#include \"server/static.h\"\n\n");
	for (i = 2; i < argc; i++) {
		const char *slash = strrchr(argv[i], '/');
		const char *name = slash ? slash + 1 : argv[i];

		if (gb_embed_type(name) == NULL) {
			fprintf(stderr, "%s: the name must be [a-z0-9._-] with one of the extensions "
				"html css js json svg png txt\n", argv[i]);
			goto done;
		}
		if (gb_embed_one(out, argv[i], (size_t)i, etags[i]) != 0)
			goto done;
	}
	fprintf(out, "\nconst gb_static_file gb_static_files[] = {\n");
	for (i = 2; i < argc; i++) {
		const char *slash = strrchr(argv[i], '/');
		const char *name = slash ? slash + 1 : argv[i];

		fprintf(out, "\t{\"%s\", \"%s\", gb_static_data_%d, sizeof gb_static_data_%d - 1, "
			"\"\\\"%s\\\"\"},\n", name, gb_embed_type(name), i, i, etags[i]);
	}
	fprintf(out, "\t{NULL, NULL, NULL, 0, NULL}\n};\n");
	rc = fclose(out) == 0 ? 0 : 1;
	out = NULL;
done:
	if (out != NULL)
		fclose(out);
	if (rc != 0)
		remove(argv[1]);
	free(etags);
	return rc;
}
