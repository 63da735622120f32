/* report.c: log lines and the progress bar on stderr. */
#include "report.h"

#include "clock.h"

#include <stdarg.h>
#include <stdio.h>
#include <string.h>
#include <unistd.h>

static bool quiet;
static int drawn;
static double t_start, t_last;
static char cur_stage[32];

void report_quiet(bool q) { quiet = q; }

bool report_is_quiet(void) { return quiet; }

void report_log(const char *fmt, ...)
{
    if (quiet)
        return;
    report_clear();
    va_list ap;
    va_start(ap, fmt);
    fputs("rupert: ", stderr);
    vfprintf(stderr, fmt, ap);
    fputc('\n', stderr);
    va_end(ap);
}

void report_clear(void)
{
    if (drawn) {
        fputs("\r\033[K", stderr);
        drawn = 0;
    }
}

void report_progress(const char *stage, int64_t done, int64_t total, const char *extra)
{
    if (quiet)
        return;
    double t = clock_seconds();
    if (strcmp(stage, cur_stage) != 0) {
        snprintf(cur_stage, sizeof cur_stage, "%s", stage);
        t_start = t;
        t_last = 0;
    }
    double frac = total > 0 ? (double)done / (double)total : 0.0;
    double el = t - t_start;
    char eta[32] = "--";
    if (frac > 0.01 && frac < 1.0)
        snprintf(eta, sizeof eta, "%.0fs", el * (1.0 - frac) / frac);
    else if (frac >= 1.0)
        snprintf(eta, sizeof eta, "done in %.1fs", el);
    if (isatty(2)) {
        char bar[31];
        int w = (int)(frac * 30.0 + 0.5);
        for (int i = 0; i < 30; i++)
            bar[i] = i < w ? '#' : '.';
        bar[30] = '\0';
        fprintf(stderr, "\r\033[K%-8s [%s] %3.0f%% %s ETA %s", stage, bar, 100.0 * frac,
                extra ? extra : "", eta);
        drawn = 1;
        if (frac >= 1.0)
            report_clear(), fprintf(stderr, "%s: %s %s\n", stage, extra ? extra : "", eta);
    } else if (t - t_last >= 5.0 || frac >= 1.0) {
        fprintf(stderr, "rupert: %s %3.0f%% %s ETA %s\n", stage, 100.0 * frac, extra ? extra : "", eta);
        t_last = t;
    }
    fflush(stderr);
}
