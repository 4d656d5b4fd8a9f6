/* clk: the one clock of the program: seconds on a monotonic clock
 * (CLOCK_MONOTONIC), for run times, rates, time budgets and progress; its
 * origin is arbitrary, so only differences mean anything.  Public because
 * the driver times its run with it too. */
#ifndef CLK_H
#define CLK_H

double clk_now(void);

#endif
