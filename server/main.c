/*
 * main.c: the gimbal program: dispatch to a subcommand (serve, run, bench, version, help).
 * Exit status: 0 success, 1 failure, 2 bad usage.
 */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include <cblas.h>      /* OpenBLAS's: openblas_set_num_threads */

#include "api/api.h"
#include "core/version.h"
#include "server/cmd.h"
#include "tests/bench/bench.h"

#ifndef GB_VERSION
#define GB_VERSION "unknown"
#endif

static const char gb_usage[] =
	"usage: gimbal COMMAND [ARGS]\n"
	"  serve [flags]                          run the HTTP daemon (serve --help)\n"
	"  run SPEC.json|- [--db PATH] [--no-cache] [--workers N]\n"
	"                                         run one job, print its result JSON\n"
	"  bench integrators [--json] [--quick]   speed against error of every method\n"
	"  fields [KIND]                          the fields of a job kind (all: no KIND)\n"
	"  version                                print the versions\n"
	"  help                                   print this text\n";

/* gimbal fields [KIND]: the field tables, from the descriptions of api/. */
static int gb_fields_main(int argc, char **argv)
{
	size_t i;
	int rc = 0;

	for (i = 0; gb_job_kinds[i] != NULL; i++) {
		char *t;

		if (argc > 0 && strcmp(argv[0], gb_job_kinds[i]) != 0)
			continue;
		t = gb_fields_markdown(gb_job_kinds[i]);
		if (t == NULL)
			return 1;
		printf("%s%s", rc++ ? "\n" : "", t);
		free(t);
	}
	if (rc == 0)
		fprintf(stderr, "gimbal fields: unknown kind '%s'\n", argc > 0 ? argv[0] : "");
	return rc ? 0 : 2;
}

int main(int argc, char **argv)
{
	const char *cmd = argc > 1 ? argv[1] : NULL;

	/*
	 * One thread per LAPACK call: the workers already use every core (one task each),
	 * OpenBLAS's own threads would oversubscribe them, and its results depend on its
	 * thread count (measured: the truncation error of an ihb job differs in the 11th
	 * digit between 1 and 2 threads), so a result would depend on the machine's cores.
	 */
	openblas_set_num_threads(1);

	if (cmd == NULL) {
		fputs(gb_usage, stderr);
		return 2;
	}
	if (strcmp(cmd, "serve") == 0)
		return gb_serve_main(argc - 2, argv + 2);
	if (strcmp(cmd, "run") == 0)
		return gb_run_main(argc - 2, argv + 2);
	if (strcmp(cmd, "bench") == 0)
		return gb_bench_main(argc - 2, argv + 2);
	if (strcmp(cmd, "fields") == 0)
		return gb_fields_main(argc - 2, argv + 2);
	if (strcmp(cmd, "version") == 0 || strcmp(cmd, "--version") == 0) {
		printf("gimbal %s (core %s)\n", GB_VERSION, gb_core_version());
		return 0;
	}
	if (strcmp(cmd, "help") == 0 || strcmp(cmd, "--help") == 0 || strcmp(cmd, "-h") == 0) {
		fputs(gb_usage, stdout);
		return 0;
	}
	fprintf(stderr, "gimbal: unknown command '%s'\n%s", cmd, gb_usage);
	return 2;
}
