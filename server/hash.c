/* hash.c: job ids by SHA-256 through gnutls_hash_fast (see hash.h). Thread-safe. */
#include "server/hash.h"

#include <stdlib.h>
#include <string.h>

#include <gnutls/crypto.h>

int gb_hash_bytes(const void *bytes, size_t n, char out[GB_ID_LEN + 1])
{
	static const char hex[] = "0123456789abcdef";
	unsigned char digest[32];
	size_t i;

	out[0] = '\0';
	if (gnutls_hash_fast(GNUTLS_DIG_SHA256, n ? bytes : "", n, digest) != 0)
		return -1;
	for (i = 0; i < sizeof digest; i++) {
		out[2 * i] = hex[digest[i] >> 4];
		out[2 * i + 1] = hex[digest[i] & 15];
	}
	out[GB_ID_LEN] = '\0';
	return 0;
}

int gb_job_id_get(const gb_job *job, char out[GB_ID_LEN + 1])
{
	char *input = gb_job_id_input(job);
	int rc = -1;

	out[0] = '\0';
	if (input != NULL)
		rc = gb_hash_bytes(input, strlen(input), out);
	free(input);
	return rc;
}

int gb_id_valid(const char *s)
{
	size_t i;

	for (i = 0; i < GB_ID_LEN; i++)
		if (!((s[i] >= '0' && s[i] <= '9') || (s[i] >= 'a' && s[i] <= 'f')))
			return 0;
	return s[GB_ID_LEN] == '\0';
}
