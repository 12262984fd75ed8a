/* server/config.c: the command line (DESIGN 4.1) and the "key = value" config file.
 * Every option is documented in deploy/drilldyn.conf.example. */
#include "srv.h"

#include <arpa/inet.h>
#include <ctype.h>
#include <errno.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

static int cfg_int(const char *s, long long lo, long long hi, long long *out);

void srv_config_defaults(srv_config *c)
{
	memset(c, 0, sizeof *c);
	snprintf(c->listen_host, sizeof c->listen_host, "%s", "127.0.0.1");
	c->listen_port = 8080;
	snprintf(c->data_dir, sizeof c->data_dir, "%s", "./var");
	long n = sysconf(_SC_NPROCESSORS_ONLN);
	c->workers = n < 1 ? 1 : n > SRV_MAX_WORKERS ? SRV_MAX_WORKERS : (int)n;
	c->connection_limit = SRV_DEF_CONNECTION_LIMIT;
	c->per_ip_limit = SRV_DEF_PER_IP_LIMIT;
	c->connection_timeout_s = SRV_DEF_CONNECTION_TIMEOUT;
	c->queue_max = SRV_DEF_QUEUE_MAX;
	c->job_time_limit_s = SRV_DEF_JOB_TIME_LIMIT;
	c->upload_max = SRV_DEF_UPLOAD_MAX;
	c->job_memory_max = SRV_DEF_JOB_MEMORY_MAX;
	c->drain_s = SRV_DEF_DRAIN_S;
	c->worker_max_jobs = SRV_DEF_WORKER_MAX_JOBS;
	c->worker_max_rss = SRV_DEF_WORKER_MAX_RSS;
	c->batch_queue_max = SRV_DEF_BATCH_QUEUE_MAX;
	c->job_cost_max = SRV_DEF_JOB_COST_MAX;
	c->auth = SRV_AUTH_AUTO;
	c->key_rate_per_min = SRV_DEF_KEY_RATE;
	c->key_max_active = SRV_DEF_KEY_MAX_ACTIVE;
	c->key_cost_budget = SRV_DEF_KEY_COST_BUDGET;
	c->key_batch_cases_max = SRV_DEF_KEY_BATCH_CASES;
	c->retain_days = SRV_DEF_RETAIN_DAYS;
	c->header_timeout_s = SRV_DEF_HEADER_TIMEOUT;
	c->body_timeout_s = SRV_DEF_BODY_TIMEOUT;
	c->body_min_rate = SRV_DEF_BODY_MIN_RATE;
	c->wait_limit = SRV_DEF_WAIT_LIMIT;
	c->wait_per_ip_limit = SRV_DEF_WAIT_PER_IP_LIMIT;
}

/* trusted_proxies: addresses or CIDR blocks separated by commas or spaces
 * ("127.0.0.1, 10.0.0.0/8, ::1"). */
static int cfg_proxies(srv_config *c, const char *v, char *err, size_t errlen)
{
	c->nproxies = 0;
	while (*v) {
		v += strspn(v, ", \t");
		size_t n = strcspn(v, ", \t");
		if (n == 0)
			break;
		char one[64];
		long long bits = -1;
		int ok = c->nproxies < SRV_MAX_PROXIES && n < sizeof one;
		if (ok) {
			memcpy(one, v, n);
			one[n] = '\0';
			char *slash = strchr(one, '/');
			if (slash) {
				*slash = '\0';
				ok = cfg_int(slash + 1, 0, 128, &bits) == 0;
			}
		}
		int fam = ok && strchr(one, ':') ? AF_INET6 : AF_INET;
		ok = ok && inet_pton(fam, one, c->trusted_proxies[c->nproxies].addr) == 1 &&
		     bits <= (fam == AF_INET ? 32 : 128);
		if (!ok) {
			snprintf(err, errlen, "trusted_proxies: at most %d addresses or CIDR blocks "
				 "such as 127.0.0.1, 10.0.0.0/8, ::1", SRV_MAX_PROXIES);
			return -1;
		}
		c->trusted_proxies[c->nproxies].family = fam;
		c->trusted_proxies[c->nproxies].bits = bits < 0 ? (fam == AF_INET ? 32 : 128) : (int)bits;
		c->nproxies++;
		v += n;
	}
	return 0;
}

/* cors_origins: origins separated by commas or spaces ("https://a.example, https://b"). */
static int cfg_cors(srv_config *c, const char *v, char *err, size_t errlen)
{
	c->ncors = 0;
	while (*v) {
		size_t skip = strspn(v, ", \t");
		v += skip;
		size_t n = strcspn(v, ", \t");
		if (n == 0)
			break;
		if (c->ncors >= SRV_MAX_CORS || n >= SRV_MAX_ORIGIN ||
		    !(strncmp(v, "http://", 7) == 0 || strncmp(v, "https://", 8) == 0)) {
			snprintf(err, errlen, "cors_origins: at most %d origins such as "
				 "https://dashboard.example", SRV_MAX_CORS);
			return -1;
		}
		memcpy(c->cors_origins[c->ncors], v, n);
		c->cors_origins[c->ncors][n] = '\0';
		c->ncors++;
		v += n;
	}
	return 0;
}

/* A whole decimal integer in [lo, hi]. */
static int cfg_int(const char *s, long long lo, long long hi, long long *out)
{
	char *end = NULL;
	errno = 0;
	long long v = strtoll(s, &end, 10);
	if (errno || end == s || *end != '\0' || v < lo || v > hi)
		return -1;
	*out = v;
	return 0;
}

/* A byte size: an integer with an optional K, M or G suffix (powers of 1024). */
static int cfg_size(const char *s, unsigned long long hi, unsigned long long *out)
{
	char *end = NULL;
	errno = 0;
	unsigned long long v = strtoull(s, &end, 10);
	if (errno || end == s || s[0] == '-')
		return -1;
	unsigned long long mul = 1;
	if (*end == 'K' || *end == 'k')
		mul = 1ull << 10;
	else if (*end == 'M' || *end == 'm')
		mul = 1ull << 20;
	else if (*end == 'G' || *end == 'g')
		mul = 1ull << 30;
	if (mul != 1)
		end++;
	if (*end != '\0' || v == 0 || v > hi / mul)
		return -1;
	*out = v * mul;
	return 0;
}

/* HOST:PORT, HOST may be [v6]. */
static int cfg_listen(srv_config *c, const char *s, char *err, size_t errlen)
{
	const char *colon = strrchr(s, ':');
	long long port;
	if (!colon || colon == s || cfg_int(colon + 1, 0, 65535, &port) != 0) {
		snprintf(err, errlen, "listen: expected HOST:PORT, got \"%s\"", s);
		return -1;
	}
	const char *h = s;
	size_t hl = (size_t)(colon - s);
	if (h[0] == '[' && hl >= 2 && h[hl - 1] == ']') {
		h++;
		hl -= 2;
	}
	if (hl == 0 || hl >= sizeof c->listen_host) {
		snprintf(err, errlen, "listen: bad host in \"%s\"", s);
		return -1;
	}
	memcpy(c->listen_host, h, hl);
	c->listen_host[hl] = '\0';
	c->listen_port = (int)port;
	return 0;
}

static int cfg_path(char *dst, size_t cap, const char *key, const char *v, char *err,
		    size_t errlen)
{
	if (v[0] == '\0' || strlen(v) >= cap) {
		snprintf(err, errlen, "%s: path empty or too long", key);
		return -1;
	}
	snprintf(dst, cap, "%s", v);
	return 0;
}

/* One option by name (the same names on the command line, without "--", and in the file;
 * '-' and '_' are the same). */
static int cfg_set(srv_config *c, const char *key_in, const char *v, char *err, size_t errlen)
{
	char key[64];
	long long n;
	unsigned long long z;
	size_t i;
	for (i = 0; key_in[i] && i + 1 < sizeof key; i++)
		key[i] = key_in[i] == '-' ? '_' : key_in[i];
	key[i] = '\0';

#define INT_OPT(name, field, lo, hi)                                                         \
	if (strcmp(key, name) == 0) {                                                        \
		if (cfg_int(v, lo, hi, &n) != 0) {                                           \
			snprintf(err, errlen, "%s: expected an integer in [%lld, %lld], got \"%s\"", \
				 name, (long long)(lo), (long long)(hi), v);                 \
			return -1;                                                           \
		}                                                                            \
		c->field = (int)n;                                                           \
		return 0;                                                                    \
	}
#define SIZE_OPT(name, field, hi)                                                            \
	if (strcmp(key, name) == 0) {                                                        \
		if (cfg_size(v, hi, &z) != 0) {                                              \
			snprintf(err, errlen, "%s: expected a size such as 256M (at most %llu bytes), got \"%s\"", \
				 name, (unsigned long long)(hi), v);                         \
			return -1;                                                           \
		}                                                                            \
		c->field = z;                                                                \
		return 0;                                                                    \
	}
	if (strcmp(key, "listen") == 0)
		return cfg_listen(c, v, err, errlen);
	if (strcmp(key, "data") == 0)
		return cfg_path(c->data_dir, sizeof c->data_dir, key, v, err, errlen);
	if (strcmp(key, "store") == 0) {
		if (strcmp(v, "sqlite") != 0 && strncmp(v, "postgresql://", 13) != 0 &&
		    strncmp(v, "postgres://", 11) != 0) {
			snprintf(err, errlen, "store: expected sqlite or a postgresql:// URI, got \"%.64s\"", v);
			return -1;
		}
		return cfg_path(c->store_url, sizeof c->store_url, key, v, err, errlen);
	}
	if (strcmp(key, "static") == 0)
		return cfg_path(c->static_dir, sizeof c->static_dir, key, v, err, errlen);
	INT_OPT("workers", workers, 1, SRV_MAX_WORKERS)
	INT_OPT("connection_limit", connection_limit, 1, 100000)
	INT_OPT("per_ip_limit", per_ip_limit, 1, 100000)
	INT_OPT("connection_timeout", connection_timeout_s, 1, 3600)
	INT_OPT("queue_max", queue_max, 1, 10000000)
	INT_OPT("job_time_limit", job_time_limit_s, 1, 7 * 86400)
	INT_OPT("drain", drain_s, 0, 3600)
	INT_OPT("worker_max_jobs", worker_max_jobs, 1, SRV_MAX_WORKER_JOBS)
	if (strcmp(key, "auth") == 0) {
		if (strcmp(v, "auto") == 0)
			c->auth = SRV_AUTH_AUTO;
		else if (strcmp(v, "on") == 0)
			c->auth = SRV_AUTH_ON;
		else if (strcmp(v, "off") == 0)
			c->auth = SRV_AUTH_OFF;
		else {
			snprintf(err, errlen, "auth: expected auto, on or off, got \"%s\"", v);
			return -1;
		}
		return 0;
	}
	if (strcmp(key, "cors_origins") == 0)
		return cfg_cors(c, v, err, errlen);
	if (strcmp(key, "trusted_proxies") == 0)
		return cfg_proxies(c, v, err, errlen);
	INT_OPT("header_timeout", header_timeout_s, 1, 3600)
	INT_OPT("body_timeout", body_timeout_s, 1, 86400)
	INT_OPT("body_min_rate", body_min_rate, 0, 1 << 30)
	INT_OPT("wait_limit", wait_limit, 0, 100000)
	INT_OPT("wait_per_ip_limit", wait_per_ip_limit, 0, 100000)
	INT_OPT("key_rate_per_min", key_rate_per_min, 0, 1000000)
	INT_OPT("key_max_active", key_max_active, 0, 10000000)
	INT_OPT("retain_days", retain_days, 0, SRV_MAX_RETAIN_DAYS)
	SIZE_OPT("retain_max_bytes", retain_max_bytes, 1ull << 50)
	if (strcmp(key, "key_cost_budget") == 0 || strcmp(key, "key_batch_cases_max") == 0) {
		int cost = strcmp(key, "key_cost_budget") == 0;
		long long hi = cost ? SRV_MAX_KEY_COST_BUDGET : SRV_MAX_KEY_BATCH_CASES;
		if (cfg_int(v, 0, hi, &n) != 0) {
			snprintf(err, errlen, "%s: expected an integer in [0, %lld] (0: no budget), got "
				 "\"%s\"", key, hi, v);
			return -1;
		}
		*(cost ? &c->key_cost_budget : &c->key_batch_cases_max) = n;
		return 0;
	}
	if (strcmp(key, "batch_queue_max") == 0) {
		if (cfg_int(v, 1, 100000000, &n) != 0) {
			snprintf(err, errlen, "batch_queue_max: expected an integer in [1, 100000000], got \"%s\"", v);
			return -1;
		}
		c->batch_queue_max = n;
		return 0;
	}
	if (strcmp(key, "job_cost_max") == 0) {
		char *end = NULL;
		errno = 0;
		double d = strtod(v, &end);
		if (errno || end == v || *end != '\0' || !(d > 0) || d > 1e9) {
			snprintf(err, errlen, "job_cost_max: expected seconds > 0, got \"%s\"", v);
			return -1;
		}
		c->job_cost_max = d;
		return 0;
	}
	SIZE_OPT("upload_max", upload_max, SRV_MAX_UPLOAD_MAX)
	SIZE_OPT("job_memory_max", job_memory_max, 1ull << 40)
	SIZE_OPT("worker_max_rss", worker_max_rss, 1ull << 40)
#undef INT_OPT
#undef SIZE_OPT
	snprintf(err, errlen, "unknown option \"%s\"", key_in);
	return -1;
}

int srv_config_set(srv_config *c, const char *key, const char *v, char *err, size_t errlen)
{
	return cfg_set(c, key, v, err, errlen);
}

static char *cfg_trim(char *s)
{
	while (isspace((unsigned char)*s))
		s++;
	size_t n = strlen(s);
	while (n > 0 && isspace((unsigned char)s[n - 1]))
		s[--n] = '\0';
	return s;
}

int srv_config_load(srv_config *c, const char *path, char *err, size_t errlen)
{
	int result = -1;
	char line[SRV_MAX_CONFIG_LINE + 2];
	char sub[256];
	int lineno = 0;
	FILE *f = fopen(path, "r");
	if (!f) {
		snprintf(err, errlen, "cannot open config %s: %s", path, strerror(errno));
		return -1;
	}
	while (fgets(line, sizeof line, f)) {
		if (++lineno > SRV_MAX_CONFIG_LINES) {
			snprintf(err, errlen, "%s: more than %d lines", path, SRV_MAX_CONFIG_LINES);
			goto out;
		}
		if (!strchr(line, '\n') && !feof(f)) {
			snprintf(err, errlen, "%s:%d: line longer than %d bytes", path, lineno,
				 SRV_MAX_CONFIG_LINE);
			goto out;
		}
		char *hash = strchr(line, '#');
		if (hash)
			*hash = '\0';
		char *s = cfg_trim(line);
		if (*s == '\0')
			continue;
		char *eq = strchr(s, '=');
		if (!eq) {
			snprintf(err, errlen, "%s:%d: expected key = value", path, lineno);
			goto out;
		}
		*eq = '\0';
		char *key = cfg_trim(s), *val = cfg_trim(eq + 1);
		if (strcmp(key, "config") == 0 || cfg_set(c, key, val, sub, sizeof sub) != 0) {
			snprintf(err, errlen, "%s:%d: %s", path, lineno,
				 strcmp(key, "config") == 0 ? "config cannot include another file" : sub);
			goto out;
		}
	}
	if (ferror(f)) {
		snprintf(err, errlen, "cannot read %s", path);
		goto out;
	}
	result = 0;
out:
	fclose(f);
	return result;
}

static void cfg_usage(FILE *to, const char *argv0)
{
	fprintf(to,
		"usage: %s [--listen HOST:PORT] [--data DIR] [--workers N] [--config FILE] [--store URL]\n"
		"  --listen HOST:PORT  address to serve (default 127.0.0.1:8080; port 0: any free)\n"
		"  --data DIR          database, uploads and lock file (default ./var)\n"
		"  --workers N         jobs run at once (default: one per core)\n"
		"  --config FILE       key = value options, see deploy/drilldyn.conf.example\n"
		"  --store URL         sqlite (default: the database in --data) or a shared\n"
		"                      PostgreSQL store, postgresql://user@host/db (--data then\n"
		"                      holds only local scratch)\n",
		argv0);
}

int srv_config_from_args(srv_config *c, int argc, char **argv, char *err, size_t errlen)
{
	static const char *const opts[] = {"--listen", "--data", "--workers", "--config", "--store"};
	const char *config = NULL;
	/* pass 1: find --config and check the syntax; pass 2: file, then the other options */
	for (int pass = 0; pass < 2; pass++) {
		if (pass == 1 && config && srv_config_load(c, config, err, errlen) != 0)
			return -1;
		for (int i = 1; i < argc; i++) {
			const char *a = argv[i];
			if (strcmp(a, "--help") == 0 || strcmp(a, "-h") == 0) {
				cfg_usage(stdout, argv[0]);
				return 1;
			}
			const char *val = NULL;
			size_t k;
			for (k = 0; k < sizeof opts / sizeof opts[0]; k++) {
				size_t ol = strlen(opts[k]);
				if (strcmp(a, opts[k]) == 0) {
					if (i + 1 >= argc) {
						snprintf(err, errlen, "%s needs a value", a);
						return -1;
					}
					val = argv[++i];
					break;
				}
				if (strncmp(a, opts[k], ol) == 0 && a[ol] == '=') {
					val = a + ol + 1;
					break;
				}
			}
			if (k == sizeof opts / sizeof opts[0]) {
				snprintf(err, errlen, "unknown argument \"%s\" (try --help)", a);
				return -1;
			}
			if (k == 3) {
				config = val;
				continue;
			}
			if (pass == 1 && cfg_set(c, opts[k] + 2, val, err, errlen) != 0)
				return -1;
		}
	}
	return 0;
}
