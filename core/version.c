/* version.c: the core's version string (see version.h). */
#include "core/version.h"

const char *gb_core_version(void)
{
	return GB_CORE_VERSION;
}
