/* clk: the monotonic clock (clk.h). */
#include "clk.h"

#include <time.h>

double clk_now(void)
{
    struct timespec t;
    clock_gettime(CLOCK_MONOTONIC, &t);
    return t.tv_sec + 1e-9 * t.tv_nsec;
}
