/* server/guard.c: connection hygiene that libmicrohttpd 0.9.75 does not give: per-address
 * counts of the connections still sending a request, deadlines for heads and bodies, a
 * minimum body rate, the total limit answered 503 (not reset), the wait cap, failed-key
 * throttling, and the client address behind a trusted proxy (X-Forwarded-For).
 *
 * How: MHD_OPTION_NOTIFY_CONNECTION gives each socket an http_conn (its socket context);
 * http.c moves it through HEAD (from accept or the end of the last answer) -> BODY (head
 * complete) -> BUSY (request received: answering, or a suspended ?wait) -> HEAD. Only HEAD
 * and BODY count against the address. A sweep thread closes connections past their
 * deadline with shutdown(2): MHD sees the end of the stream on its own thread and closes
 * the connection normally (MHD_CONNECTION_NOTIFY_CLOSED comes before MHD closes the fd, and
 * it unlinks the http_conn under the same lock, so the sweep never shuts a reused fd).
 * A connection over a limit at accept is answered 503 by writing the response on the fresh
 * socket (MHD has read and written nothing yet) and closed after SRV_REFUSED_LINGER_S. */
#include "http_int.h"

#include <arpa/inet.h>
#include <math.h>
#include <netinet/in.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/socket.h>
#include <time.h>

enum { C_HEAD, C_BODY, C_BUSY, C_REFUSED };

struct http_conn {
	struct http_conn *prev, *next;
	MHD_socket fd;
	char peer[INET6_ADDRSTRLEN];
	int peer_trusted;        /* a trusted proxy: its X-Forwarded-For names the client */
	char counted[INET6_ADDRSTRLEN]; /* the address whose `sending` counts it, "" none */
	int state;               /* C_* */
	double since;            /* when state began (srv_mono) */
	unsigned long long body; /* body bytes received in C_BODY */
	int killed;              /* shut down by the guard; MHD closes it */
};

typedef struct {
	char a[INET6_ADDRSTRLEN]; /* "" : free */
	int sending, waits, fails;
	double fail_t0;
} guard_addr;

struct http_guard {
	pthread_mutex_t lock;
	pthread_cond_t cond;
	pthread_t sweep;
	int sweep_started, stop;
	http_conn *head;
	int live;  /* connections not shut down by the guard */
	int waits; /* suspended waits in total */
	guard_addr addrs[SRV_MAX_ADDRS];
};

/* ---- Addresses -------------------------------------------------------------------------- */

/* The entry of address a, created when create is set; NULL when absent or the table is
 * full. Lock held. */
static guard_addr *guard_addr_get(http_guard *g, const char *a, int create)
{
	guard_addr *free_slot = NULL;
	for (int i = 0; i < SRV_MAX_ADDRS; i++) {
		if (g->addrs[i].a[0] == '\0') {
			if (!free_slot)
				free_slot = &g->addrs[i];
		} else if (strcmp(g->addrs[i].a, a) == 0) {
			return &g->addrs[i];
		}
	}
	if (!create || !free_slot)
		return NULL;
	memset(free_slot, 0, sizeof *free_slot);
	snprintf(free_slot->a, sizeof free_slot->a, "%s", a);
	return free_slot;
}

/* Frees the entry when nothing is counted on it any more. Lock held. */
static void guard_addr_tidy(guard_addr *e, double now)
{
	if (e && e->sending <= 0 && e->waits <= 0 &&
	    (e->fails == 0 || now - e->fail_t0 > SRV_AUTH_FAIL_WINDOW_S))
		e->a[0] = '\0';
}

/* Stops counting k against its address. Lock held. */
static void guard_uncount(http_guard *g, http_conn *k)
{
	if (!k->counted[0])
		return;
	guard_addr *e = guard_addr_get(g, k->counted, 0);
	if (e) {
		e->sending--;
		guard_addr_tidy(e, srv_mono());
	}
	k->counted[0] = '\0';
}

/* Counts k against address a; returns the count with k. Lock held. */
static int guard_count(http_guard *g, http_conn *k, const char *a)
{
	guard_uncount(g, k);
	guard_addr *e = guard_addr_get(g, a, 1);
	if (!e)
		return 0;
	e->sending++;
	snprintf(k->counted, sizeof k->counted, "%s", a);
	return e->sending;
}

/* 1 when the address a (text) is in the configured trusted_proxies. */
static int guard_trusted(const srv_config *cfg, const char *a)
{
	unsigned char bin[16];
	int fam = strchr(a, ':') ? AF_INET6 : AF_INET;
	if (cfg->nproxies == 0 || inet_pton(fam, a, bin) != 1)
		return 0;
	for (int i = 0; i < cfg->nproxies; i++) {
		if (cfg->trusted_proxies[i].family != fam)
			continue;
		int full = cfg->trusted_proxies[i].bits / 8, rem = cfg->trusted_proxies[i].bits % 8;
		const unsigned char *p = cfg->trusted_proxies[i].addr;
		if (memcmp(p, bin, (size_t)full) != 0)
			continue;
		if (rem && ((p[full] ^ bin[full]) & (0xFFu << (8 - rem)) & 0xFFu))
			continue;
		return 1;
	}
	return 0;
}

/* The text of a socket address ("" when not IP). An IPv4-mapped IPv6 address is shown as
 * IPv4 so one client has one key. */
static void guard_addr_text(const struct sockaddr *sa, char *out, size_t cap)
{
	out[0] = '\0';
	if (!sa)
		return;
	if (sa->sa_family == AF_INET) {
		inet_ntop(AF_INET, &((const struct sockaddr_in *)sa)->sin_addr, out, (socklen_t)cap);
	} else if (sa->sa_family == AF_INET6) {
		const struct in6_addr *a6 = &((const struct sockaddr_in6 *)sa)->sin6_addr;
		if (IN6_IS_ADDR_V4MAPPED(a6))
			inet_ntop(AF_INET, &a6->s6_addr[12], out, (socklen_t)cap);
		else
			inet_ntop(AF_INET6, a6, out, (socklen_t)cap);
	}
}

/* ---- Closing ------------------------------------------------------------------------------ */

/* Ends k's stream both ways; MHD closes the connection on its own thread. Lock held. */
static void guard_kill(http_guard *g, http_conn *k, const char *why)
{
	if (k->killed)
		return;
	k->killed = 1;
	g->live--;
	guard_uncount(g, k);
	shutdown(k->fd, SHUT_RDWR);
	srv_log("http", "closed=%s addr=%s", why, k->peer);
}

/* Writes a 503 on a socket MHD has not used yet and ends its sending side. */
static void guard_refuse(MHD_socket fd, const char *what)
{
	char msg[512];
	char body[300];
	int bl = snprintf(body, sizeof body,
			  "{\"error\":{\"code\":\"too_many_connections\",\"message\":\"%s; retry in "
			  "%d s\"}}",
			  what, HTTP_RETRY_AFTER_S);
	int n = snprintf(msg, sizeof msg,
			 "HTTP/1.1 %d Service Unavailable\r\nContent-Type: application/json\r\n"
			 "Retry-After: %d\r\nConnection: close\r\nCache-Control: no-store\r\n"
			 "X-Content-Type-Options: nosniff\r\nContent-Length: %d\r\n\r\n%s",
			 srv_http_status("too_many_connections"), HTTP_RETRY_AFTER_S, bl, body);
	if (n > 0 && (size_t)n < sizeof msg)
		(void)!send(fd, msg, (size_t)n, MSG_NOSIGNAL | MSG_DONTWAIT);
	shutdown(fd, SHUT_WR);
}

/* Makes room for one more connection: closes the one whose head has taken longest, if it
 * has taken at least SRV_EVICT_MIN_AGE_S. 1 when one was closed. Lock held. */
static int guard_evict(http_guard *g, double now)
{
	http_conn *old = NULL;
	for (http_conn *k = g->head; k; k = k->next)
		if (!k->killed && (k->state == C_HEAD || k->state == C_REFUSED) &&
		    now - k->since >= SRV_EVICT_MIN_AGE_S && (!old || k->since < old->since))
			old = k;
	if (old)
		guard_kill(g, old, "evicted");
	return old != NULL;
}

static void *guard_sweep(void *arg)
{
	srv_http *h = arg;
	http_guard *g = h->guard;
	const srv_config *cfg = h->cfg;
	pthread_mutex_lock(&g->lock);
	while (!g->stop) {
		struct timespec ts;
		clock_gettime(CLOCK_REALTIME, &ts);
		long ns = ts.tv_nsec + (long)(SRV_GUARD_TICK_S * 1e9);
		ts.tv_sec += ns / 1000000000L;
		ts.tv_nsec = ns % 1000000000L;
		pthread_cond_timedwait(&g->cond, &g->lock, &ts);
		double now = srv_mono();
		for (http_conn *k = g->head; k; k = k->next) {
			double age = now - k->since;
			if (k->killed)
				continue;
			if (k->state == C_HEAD && age > cfg->header_timeout_s)
				guard_kill(g, k, "header_timeout");
			else if (k->state == C_BODY && age > cfg->body_timeout_s)
				guard_kill(g, k, "body_timeout");
			else if (k->state == C_BODY && age > SRV_BODY_GRACE_S &&
				 (double)__atomic_load_n(&k->body, __ATOMIC_RELAXED) <
					 cfg->body_min_rate * (age - SRV_BODY_GRACE_S))
				guard_kill(g, k, "body_min_rate");
			else if (k->state == C_REFUSED && age > SRV_REFUSED_LINGER_S)
				guard_kill(g, k, "refused");
		}
		while (g->live > cfg->connection_limit && guard_evict(g, now))
			;
		for (int i = 0; i < SRV_MAX_ADDRS; i++)
			if (g->addrs[i].a[0])
				guard_addr_tidy(&g->addrs[i], now);
	}
	pthread_mutex_unlock(&g->lock);
	return NULL;
}

/* ---- Life of a connection ------------------------------------------------------------------ */

void http_guard_notify(void *cls, struct MHD_Connection *c, void **socket_context,
		       enum MHD_ConnectionNotificationCode code)
{
	srv_http *h = cls;
	http_guard *g = h->guard;
	http_conn *k = *socket_context;
	if (code == MHD_CONNECTION_NOTIFY_CLOSED) {
		if (!k)
			return;
		pthread_mutex_lock(&g->lock);
		guard_uncount(g, k);
		if (!k->killed)
			g->live--;
		if (k->prev)
			k->prev->next = k->next;
		else
			g->head = k->next;
		if (k->next)
			k->next->prev = k->prev;
		pthread_mutex_unlock(&g->lock);
		free(k);
		*socket_context = NULL;
		return;
	}
	k = calloc(1, sizeof *k);
	if (!k)
		return; /* not guarded: MHD's own timeout still holds */
	const union MHD_ConnectionInfo *fi = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CONNECTION_FD);
	const union MHD_ConnectionInfo *ai = MHD_get_connection_info(c, MHD_CONNECTION_INFO_CLIENT_ADDRESS);
	k->fd = fi ? fi->connect_fd : MHD_INVALID_SOCKET;
	guard_addr_text(ai ? ai->client_addr : NULL, k->peer, sizeof k->peer);
	k->peer_trusted = guard_trusted(h->cfg, k->peer);
	k->state = C_HEAD;
	k->since = srv_mono();
	const char *refused = NULL;
	pthread_mutex_lock(&g->lock);
	k->next = g->head;
	if (g->head)
		g->head->prev = k;
	g->head = k;
	g->live++;
	/* over connection_limit the slowest head makes room; the sweep trims the rest once
	 * they have had SRV_EVICT_MIN_AGE_S; only past half of the spare is a new one refused */
	if (g->live > h->cfg->connection_limit && !guard_evict(g, k->since) &&
	    g->live > h->cfg->connection_limit + SRV_CONN_SPARE / 2)
		refused = "the server has too many connections (connection_limit)";
	/* a trusted proxy's connections are counted per client once their head names it */
	if (!refused && !k->peer_trusted && k->peer[0] &&
	    guard_count(g, k, k->peer) > h->cfg->per_ip_limit)
		refused = "too many connections from this address are sending requests "
			  "(per_ip_limit)";
	if (refused) {
		guard_uncount(g, k);
		k->state = C_REFUSED;
	}
	pthread_mutex_unlock(&g->lock);
	if (refused && k->fd != MHD_INVALID_SOCKET)
		guard_refuse(k->fd, refused);
	*socket_context = k;
}

http_conn *http_guard_conn(struct MHD_Connection *c)
{
	const union MHD_ConnectionInfo *i = MHD_get_connection_info(c, MHD_CONNECTION_INFO_SOCKET_CONTEXT);
	return i ? i->socket_context : NULL;
}

int http_guard_refused(const http_conn *k)
{
	return k && k->state == C_REFUSED;
}

void http_guard_client(srv_http *h, struct MHD_Connection *c, const http_conn *k, char *out,
		       size_t cap)
{
	snprintf(out, cap, "%s", k ? k->peer : "");
	if (!k || !k->peer_trusted)
		return;
	/* the rightmost address that is not a trusted proxy: each proxy appends the address it
	 * saw, so only the part our own proxies wrote can be believed */
	const char *xff = MHD_lookup_connection_value(c, MHD_HEADER_KIND, "X-Forwarded-For");
	if (!xff)
		return;
	size_t end = strlen(xff);
	for (int hop = 0; hop < SRV_MAX_XFF_HOPS && end > 0; hop++) {
		size_t start = end;
		while (start > 0 && xff[start - 1] != ',')
			start--;
		size_t a = start, b = end;
		while (a < b && (xff[a] == ' ' || xff[a] == '\t'))
			a++;
		while (b > a && (xff[b - 1] == ' ' || xff[b - 1] == '\t'))
			b--;
		char one[INET6_ADDRSTRLEN];
		unsigned char bin[16];
		if (b - a == 0 || b - a >= sizeof one)
			return;
		memcpy(one, xff + a, b - a);
		one[b - a] = '\0';
		if (inet_pton(strchr(one, ':') ? AF_INET6 : AF_INET, one, bin) != 1)
			return; /* not an address: the last good hop stands */
		snprintf(out, cap, "%s", one);
		if (!guard_trusted(h->cfg, one))
			return;
		end = start > 0 ? start - 1 : 0;
	}
}

int http_guard_request(srv_http *h, http_conn *k, const char *client)
{
	int over = 0;
	if (!k)
		return 0;
	http_guard *g = h->guard;
	pthread_mutex_lock(&g->lock);
	if (!k->killed) {
		k->state = C_BODY;
		k->since = srv_mono();
		k->body = 0;
		if (client[0] && strcmp(client, k->counted) != 0)
			over = guard_count(g, k, client) > h->cfg->per_ip_limit;
		else if (k->counted[0])
			over = guard_addr_get(g, k->counted, 0) &&
			       guard_addr_get(g, k->counted, 0)->sending > h->cfg->per_ip_limit;
		if (over)
			guard_uncount(g, k);
	}
	pthread_mutex_unlock(&g->lock);
	return over ? -1 : 0;
}

void http_guard_body(http_conn *k, size_t n)
{
	if (k)
		__atomic_add_fetch(&k->body, (unsigned long long)n, __ATOMIC_RELAXED);
}

void http_guard_received(srv_http *h, http_conn *k)
{
	if (!k || k->state == C_BUSY)
		return;
	pthread_mutex_lock(&h->guard->lock);
	guard_uncount(h->guard, k);
	if (k->state != C_REFUSED)
		k->state = C_BUSY;
	pthread_mutex_unlock(&h->guard->lock);
}

void http_guard_idle(srv_http *h, http_conn *k)
{
	if (!k)
		return;
	pthread_mutex_lock(&h->guard->lock);
	if (!k->killed && k->state != C_REFUSED) {
		k->state = C_HEAD;
		k->since = srv_mono();
		if (!k->peer_trusted && k->peer[0])
			guard_count(h->guard, k, k->peer);
	}
	pthread_mutex_unlock(&h->guard->lock);
}

/* ---- Waits and failed keys ------------------------------------------------------------------ */

int http_guard_wait_take(srv_http *h, const char *client)
{
	int result = 0;
	http_guard *g = h->guard;
	pthread_mutex_lock(&g->lock);
	guard_addr *e = client[0] ? guard_addr_get(g, client, 1) : NULL;
	if (g->waits >= h->cfg->wait_limit)
		result = 2;
	else if (e && e->waits >= h->cfg->wait_per_ip_limit)
		result = 1;
	if (result == 0) {
		g->waits++;
		if (e)
			e->waits++;
	}
	guard_addr_tidy(e, srv_mono());
	pthread_mutex_unlock(&g->lock);
	return result;
}

void http_guard_wait_put(srv_http *h, const char *client)
{
	http_guard *g = h->guard;
	pthread_mutex_lock(&g->lock);
	guard_addr *e = client[0] ? guard_addr_get(g, client, 0) : NULL;
	g->waits--;
	if (e) {
		e->waits--;
		guard_addr_tidy(e, srv_mono());
	}
	pthread_mutex_unlock(&g->lock);
}

int http_guard_auth_blocked(srv_http *h, const char *client)
{
	int wait = 0;
	http_guard *g = h->guard;
	double now = srv_mono();
	pthread_mutex_lock(&g->lock);
	guard_addr *e = client[0] ? guard_addr_get(g, client, 0) : NULL;
	if (e && e->fails >= SRV_AUTH_FAIL_MAX && now - e->fail_t0 <= SRV_AUTH_FAIL_WINDOW_S) {
		wait = (int)ceil(e->fail_t0 + SRV_AUTH_FAIL_WINDOW_S - now);
		if (wait < 1)
			wait = 1;
	}
	pthread_mutex_unlock(&g->lock);
	return wait;
}

void http_guard_auth_failed(srv_http *h, const char *client)
{
	http_guard *g = h->guard;
	double now = srv_mono();
	pthread_mutex_lock(&g->lock);
	guard_addr *e = client[0] ? guard_addr_get(g, client, 1) : NULL;
	if (e) {
		if (e->fails == 0 || now - e->fail_t0 > SRV_AUTH_FAIL_WINDOW_S) {
			e->fails = 0;
			e->fail_t0 = now;
		}
		e->fails++;
	}
	pthread_mutex_unlock(&g->lock);
}

/* ---- Start and stop ------------------------------------------------------------------------ */

int http_guard_start(srv_http *h)
{
	http_guard *g = calloc(1, sizeof *g);
	if (!g)
		return -1;
	pthread_mutex_init(&g->lock, NULL);
	pthread_cond_init(&g->cond, NULL);
	h->guard = g;
	if (pthread_create(&g->sweep, NULL, guard_sweep, h) != 0) {
		http_guard_stop(h);
		return -1;
	}
	g->sweep_started = 1;
	return 0;
}

void http_guard_stop(srv_http *h)
{
	http_guard *g = h->guard;
	if (!g)
		return;
	if (g->sweep_started) {
		pthread_mutex_lock(&g->lock);
		g->stop = 1;
		pthread_cond_signal(&g->cond);
		pthread_mutex_unlock(&g->lock);
		pthread_join(g->sweep, NULL);
	}
	/* the daemon is stopped: every connection was notified closed */
	pthread_mutex_destroy(&g->lock);
	pthread_cond_destroy(&g->cond);
	free(g);
	h->guard = NULL;
}
