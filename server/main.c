/*
 * main.c: the gimbal program: dispatch to a subcommand (serve, run, bench, version, help).
 * Exit status: 0 success, 1 failure, 2 bad usage.
 */
#include <stdio.h>
#include <string.h>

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
	"  version                                print the versions\n"
	"  help                                   print this text\n";

int main(int argc, char **argv)
{
	const char *cmd = argc > 1 ? argv[1] : NULL;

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
