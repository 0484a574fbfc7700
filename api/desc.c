#include "api/internal.h"

int gb_openapi_spec_schemas(json_t *schemas, gb_problem *p)
{
	(void)schemas;
	(void)p;
	return 0;
}
