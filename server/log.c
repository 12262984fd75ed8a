/* server/log.c: the structured log (one key=value line per event, to stderr) and the
 * clocks the service layer uses. */
#include "srv.h"

#include <pthread.h>
#include <stdarg.h>
#include <stdio.h>
#include <time.h>

long long srv_now_ms(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_REALTIME, &ts);
	return (long long)ts.tv_sec * 1000 + ts.tv_nsec / 1000000;
}

double srv_mono(void)
{
	struct timespec ts;
	clock_gettime(CLOCK_MONOTONIC, &ts);
	return (double)ts.tv_sec + 1e-9 * (double)ts.tv_nsec;
}

void srv_iso8601(long long ms, char *buf, size_t cap)
{
	time_t t = (time_t)(ms / 1000);
	struct tm tm;
	gmtime_r(&t, &tm);
	snprintf(buf, cap, "%04d-%02d-%02dT%02d:%02d:%02d.%03dZ", tm.tm_year + 1900, tm.tm_mon + 1,
		 tm.tm_mday, tm.tm_hour, tm.tm_min, tm.tm_sec, (int)(ms % 1000));
}

void srv_log(const char *event, const char *fmt, ...)
{
	char ts[40];
	char line[2048];
	va_list ap;
	srv_iso8601(srv_now_ms(), ts, sizeof ts);
	va_start(ap, fmt);
	vsnprintf(line, sizeof line, fmt, ap);
	va_end(ap);
	/* one fprintf per line: stdio locks the stream, so lines from threads never mix */
	fprintf(stderr, "ts=%s event=%s %s\n", ts, event, line);
}
