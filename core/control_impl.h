/*
 * control_impl.h: what the scalar control run (control.c) and the batched scan rows
 * (control_batch.c) share, so that both judge a run by the same code. Internal to core/.
 */
#ifndef GB_CONTROL_IMPL_H
#define GB_CONTROL_IMPL_H

#include "core/control.h"

/*
 * The settle test (control.h) over res's section points from index i_on on (the first
 * at or after t_on): fills res->settled and res->settle_time. Pure.
 */
void gb_control_settle(const gb_control_spec *s, gb_control_result *res, long i_on);

#endif
