/* bench/bench_get.c: an HTTP/1.1 GET load generator for make bench (bench_result_http.py): C
 * connections keep-alive, one request in flight each, epoll, for S seconds; prints requests/s.
 *
 * bench_get HOST PORT PATH CONNECTIONS SECONDS [IF-NONE-MATCH]
 * Prints one line: "requests N seconds S rate R errors E statuses 200:n 304:n other:n".
 * Answers are framed by Content-Length (what drilldyn and nginx send for a result or a static
 * file); a chunked or unframed answer counts as an error and its connection is reopened. Run
 * with no arguments (as make bench's loop over build/bench/ does) it prints a usage line. */
#include <arpa/inet.h>
#include <errno.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <strings.h>
#include <sys/epoll.h>
#include <sys/socket.h>
#include <time.h>
#include <unistd.h>

#define MAX_CONNS 1024
#define BUF_BYTES (1u << 20) /* one answer's head and as much body as a read gives */

typedef struct {
	int fd;
	size_t have;	   /* bytes of the current answer read so far */
	long long need;	   /* its total (head + Content-Length), -1 until the head is in */
	char head[8192];   /* the head of the current answer */
	size_t head_len;
} conn;

static double now_s(void)
{
	struct timespec t;
	clock_gettime(CLOCK_MONOTONIC, &t);
	return (double)t.tv_sec + 1e-9 * (double)t.tv_nsec;
}

static int open_conn(const struct sockaddr_in *a)
{
	int fd = socket(AF_INET, SOCK_STREAM, 0);
	int one = 1;
	if (fd < 0)
		return -1;
	setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
	if (connect(fd, (const struct sockaddr *)a, sizeof *a) != 0) {
		close(fd);
		return -1;
	}
	return fd;
}

static int send_all(int fd, const char *s, size_t n)
{
	while (n > 0) {
		ssize_t w = send(fd, s, n, MSG_NOSIGNAL);
		if (w < 0 && errno == EINTR)
			continue;
		if (w <= 0)
			return -1;
		s += w;
		n -= (size_t)w;
	}
	return 0;
}

/* The status and the total length of the answer whose head is in c->head; -1 unframed. */
static long long framed(const conn *c, int *status)
{
	const char *end = strstr(c->head, "\r\n\r\n");
	const char *cl = NULL;
	*status = (int)strtol(c->head + 9, NULL, 10);
	for (const char *p = strstr(c->head, "\r\n"); p && p < end; p = strstr(p + 2, "\r\n"))
		if (strncasecmp(p + 2, "Content-Length:", 15) == 0)
			cl = p + 17;
	if (*status == 304 || *status == 204)
		return (long long)(end - c->head) + 4;
	if (!cl)
		return -1;
	return (long long)(end - c->head) + 4 + strtoll(cl, NULL, 10);
}

int main(int argc, char **argv)
{
	if (argc < 6) {
		printf("bench_get: usage: bench_get HOST PORT PATH CONNECTIONS SECONDS [IF-NONE-MATCH] "
		       "(run by bench/bench_result_http.py)\n");
		return 0;
	}
	struct sockaddr_in a = {.sin_family = AF_INET, .sin_port = htons((unsigned short)atoi(argv[2]))};
	inet_pton(AF_INET, argv[1], &a.sin_addr);
	int n = atoi(argv[4]);
	double secs = atof(argv[5]);
	char req[1024];
	if (n < 1 || n > MAX_CONNS)
		n = 64;
	int rl = snprintf(req, sizeof req, "GET %s HTTP/1.1\r\nHost: %s\r\n%s%s%sAccept: */*\r\n\r\n", argv[3],
			  argv[1], argc > 6 ? "If-None-Match: " : "", argc > 6 ? argv[6] : "",
			  argc > 6 ? "\r\n" : "");
	static conn cs[MAX_CONNS];
	static char buf[BUF_BYTES];
	int ep = epoll_create1(0);
	long long done = 0, errors = 0, s200 = 0, s304 = 0, other = 0;
	int other_status = 0;
	for (int i = 0; i < n; i++) {
		cs[i].fd = open_conn(&a);
		cs[i].need = -1;
		if (cs[i].fd < 0 || send_all(cs[i].fd, req, (size_t)rl) != 0) {
			fprintf(stderr, "bench_get: cannot connect\n");
			return 1;
		}
		struct epoll_event ev = {.events = EPOLLIN, .data.u32 = (unsigned)i};
		epoll_ctl(ep, EPOLL_CTL_ADD, cs[i].fd, &ev);
	}
	double t0 = now_s(), end = t0 + secs;
	struct epoll_event evs[256];
	while (now_s() < end) {
		int k = epoll_wait(ep, evs, 256, 100);
		for (int e = 0; e < k; e++) {
			conn *c = &cs[evs[e].data.u32];
			ssize_t r = recv(c->fd, buf, sizeof buf, 0);
			int reopen = r <= 0;
			if (r > 0) {
				if (c->need < 0) {
					size_t take = (size_t)r < sizeof c->head - 1 - c->head_len
							  ? (size_t)r : sizeof c->head - 1 - c->head_len;
					memcpy(c->head + c->head_len, buf, take);
					c->head_len += take;
					c->head[c->head_len] = '\0';
					int st = 0;
					if (strstr(c->head, "\r\n\r\n")) {
						c->need = framed(c, &st);
						if (c->need < 0)
							reopen = 1;
						else if (st == 200)
							s200++;
						else if (st == 304)
							s304++;
						else {
							other++;
							other_status = st;
						}
					}
				}
				c->have += (size_t)r;
				if (!reopen && c->need >= 0 && (long long)c->have >= c->need) {
					if ((long long)c->have > c->need)
						reopen = 1; /* more than one answer: not ours */
					else
						done++;
					c->have = c->head_len = 0;
					c->need = -1;
					if (!reopen && send_all(c->fd, req, (size_t)rl) != 0)
						reopen = 1;
				}
			}
			if (reopen) {
				errors++;
				epoll_ctl(ep, EPOLL_CTL_DEL, c->fd, NULL);
				close(c->fd);
				c->have = c->head_len = 0;
				c->need = -1;
				c->fd = open_conn(&a);
				if (c->fd < 0 || send_all(c->fd, req, (size_t)rl) != 0) {
					fprintf(stderr, "bench_get: cannot reconnect\n");
					return 1;
				}
				struct epoll_event ev = {.events = EPOLLIN, .data.u32 = evs[e].data.u32};
				epoll_ctl(ep, EPOLL_CTL_ADD, c->fd, &ev);
			}
		}
	}
	double dt = now_s() - t0;
	printf("requests %lld seconds %.3f rate %.1f errors %lld statuses 200:%lld 304:%lld other:%lld (%d)\n",
	       done, dt, (double)done / dt, errors, s200, s304, other, other_status);
	for (int i = 0; i < n; i++)
		close(cs[i].fd);
	close(ep);
	return 0;
}
