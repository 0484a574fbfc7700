/*
 * read_file.h: the build-time tools' one way to read a whole file (header-only: each tool
 * is a program of one source file).
 */
#ifndef GB_TOOLS_READ_FILE_H
#define GB_TOOLS_READ_FILE_H

#include <stdio.h>
#include <stdlib.h>

/* All of path into a malloc'd buffer (*len bytes; at least one byte allocated when the
 * file is not empty). NULL on failure. */
static unsigned char *gb_tool_read(const char *path, size_t *len)
{
	FILE *f = fopen(path, "rb");
	unsigned char *data = NULL, *p;
	size_t size = 0, n;

	*len = 0;
	if (f == NULL)
		return NULL;
	for (;;) {
		if (*len == size) {
			size = size ? size * 2 : 65536;
			p = realloc(data, size);
			if (p == NULL) {
				free(data);
				data = NULL;
				break;
			}
			data = p;
		}
		n = fread(data + *len, 1, size - *len, f);
		*len += n;
		if (n == 0)
			break;
	}
	if (ferror(f)) {
		free(data);
		data = NULL;
	}
	fclose(f);
	return data;
}

#endif
