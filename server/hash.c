/* hash.c: job ids by SHA-256 through gnutls_hash_fast (see hash.h). Thread-safe. */
#include "server/hash.h"

#include <stdlib.h>
#include <string.h>

#include <gnutls/crypto.h>

int gb_job_id_get(const gb_job *job, char out[GB_ID_LEN + 1])
{
	static const char hex[] = "0123456789abcdef";
	unsigned char digest[32];
	char *input = gb_job_id_input(job);
	int rc = -1;
	size_t i;

	out[0] = '\0';
	if (input == NULL)
		goto done;
	if (gnutls_hash_fast(GNUTLS_DIG_SHA256, input, strlen(input), digest) != 0)
		goto done;
	for (i = 0; i < sizeof digest; i++) {
		out[2 * i] = hex[digest[i] >> 4];
		out[2 * i + 1] = hex[digest[i] & 15];
	}
	out[GB_ID_LEN] = '\0';
	rc = 0;
done:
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
