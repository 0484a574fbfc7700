/* hot.c: the answers of recent cached POSTs (see hot.h). */
#include "server/hot.h"

#include <pthread.h>
#include <stdlib.h>
#include <string.h>

#include <gnutls/crypto.h>

typedef struct gb_hot_slot {
	unsigned char key[32];       /* SHA-256 of the body */
	size_t body_len;             /* its length (a second check on the key) */
	char id[GB_ID_LEN + 1];      /* the done job's id */
	char *doc;                   /* its status document, NULL: the slot is empty */
	size_t doc_len;              /* bytes of doc */
} gb_hot_slot;

struct gb_hot {
	pthread_mutex_t mu;          /* guards slot */
	gb_hot_slot slot[GB_HOT_SLOTS];
};

gb_hot *gb_hot_new(void)
{
	gb_hot *h = calloc(1, sizeof *h);

	if (h != NULL && pthread_mutex_init(&h->mu, NULL) != 0) {
		free(h);
		h = NULL;
	}
	return h;
}

void gb_hot_free(gb_hot *h)
{
	size_t i;

	if (h == NULL)
		return;
	for (i = 0; i < GB_HOT_SLOTS; i++)
		free(h->slot[i].doc);
	pthread_mutex_destroy(&h->mu);
	free(h);
}

/* The digest of body and its slot; -1 when it cannot be computed. */
static long gb_hot_key(const void *body, size_t len, unsigned char key[32])
{
	if (gnutls_hash_fast(GNUTLS_DIG_SHA256, len ? body : "", len, key) != 0)
		return -1;
	return (long)(((unsigned)key[0] | (unsigned)key[1] << 8) % GB_HOT_SLOTS);
}

int gb_hot_get(gb_hot *h, const void *body, size_t len, char id[GB_ID_LEN + 1],
	       char **doc, size_t *doc_len)
{
	unsigned char key[32];
	long k = h != NULL ? gb_hot_key(body, len, key) : -1;
	const gb_hot_slot *s;
	int found = 0;

	if (k < 0)
		return 0;
	pthread_mutex_lock(&h->mu);
	s = &h->slot[k];
	if (s->doc != NULL && s->body_len == len && memcmp(s->key, key, sizeof key) == 0) {
		char *copy = malloc(s->doc_len + 1);

		if (copy != NULL) {
			memcpy(copy, s->doc, s->doc_len + 1);
			memcpy(id, s->id, GB_ID_LEN + 1);
			*doc = copy;
			*doc_len = s->doc_len;
			found = 1;
		}
	}
	pthread_mutex_unlock(&h->mu);
	return found;
}

void gb_hot_put(gb_hot *h, const void *body, size_t len, const char *id, const char *doc,
		size_t doc_len)
{
	unsigned char key[32];
	long k = h != NULL && doc_len <= GB_HOT_DOC_MAX ? gb_hot_key(body, len, key) : -1;
	char *copy = k >= 0 ? malloc(doc_len + 1) : NULL;
	gb_hot_slot *s;

	if (copy == NULL)
		return;
	memcpy(copy, doc, doc_len);
	copy[doc_len] = '\0';
	pthread_mutex_lock(&h->mu);
	s = &h->slot[k];
	free(s->doc);
	memcpy(s->key, key, sizeof key);
	s->body_len = len;
	strncpy(s->id, id, GB_ID_LEN);
	s->id[GB_ID_LEN] = '\0';
	s->doc = copy;
	s->doc_len = doc_len;
	pthread_mutex_unlock(&h->mu);
}
