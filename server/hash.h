/*
 * hash.h: job ids. The id of a job is the lowercase hex SHA-256 of gb_job_id_input(job)
 * (its canonical spec and the core version), computed by GnuTLS: two specs that mean the
 * same computation on the same core share one id, and so one row of the store.
 */
#ifndef GB_HASH_H
#define GB_HASH_H

#include <stddef.h>

#include "api/api.h"

#define GB_ID_LEN 64  /* hex digits of an id; buffers are GB_ID_LEN + 1 */

/* Write the id of job into out (NUL-terminated). 0 on success, -1 on ENOMEM or a
 * GnuTLS failure (out is then ""). */
int gb_job_id_get(const gb_job *job, char out[GB_ID_LEN + 1]);
/* The lowercase hex SHA-256 of n bytes into out (a task output's hash in the store).
 * 0, or -1 (out "") on a GnuTLS failure. */
int gb_hash_bytes(const void *bytes, size_t n, char out[GB_ID_LEN + 1]);
/* 1 when s is exactly 64 lowercase hex digits, else 0. */
int gb_id_valid(const char *s);

#endif
