/* Host side of platform.h: POSIX monotonic clock and stdio. */
#define _POSIX_C_SOURCE 199309L
#include <stdio.h>
#include <time.h>

#include "platform.h"

void annsym_calib_loop(uint32_t n)
{
    for (volatile uint32_t i = n; i > 0; i = i - 1u) {
    }
}

void platform_timer_start(void) {}

uint32_t platform_ticks(void)
{
    struct timespec now;
    clock_gettime(CLOCK_MONOTONIC, &now);
    return (uint32_t)((uint64_t)now.tv_sec * 1000000000u + (uint64_t)now.tv_nsec);
}

void platform_write(const char *text, size_t n)
{
    fwrite(text, 1, n, stdout);
}
