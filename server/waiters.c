/* server/waiters.c: connections held by ?wait=S. A waiting connection is suspended (MHD
 * suspend/resume), so no HTTP thread blocks; it is resumed when its job ends (the worker
 * pool calls srv_waiters_notify right after the job's commit) or when its deadline passes
 * (a timer thread that sleeps until the earliest deadline: nothing polls). */
#include "srv.h"

#include <microhttpd.h>
#include <pthread.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <time.h>

/* Longest sleep of the timer thread with no waiter (s): it is woken by every new wait. */
#define WAITERS_IDLE_S 60.0

struct srv_waiters {
	pthread_mutex_t lock;
	pthread_cond_t cond;
	srv_waiter *head;
	int stop;
	pthread_t timer;
	int timer_started;
};

/* Unlinks and resumes every waiter matching (job_id, or all when NULL, or expired when
 * now > 0). Lock held. */
static void waiters_resume_locked(srv_waiters *w, const char *job_id, double now)
{
	srv_waiter **pp = &w->head;
	while (*pp) {
		srv_waiter *x = *pp;
		int hit = now > 0 ? x->deadline <= now : !job_id || strcmp(x->job_id, job_id) == 0;
		if (hit) {
			*pp = x->next;
			x->next = NULL;
			/* after this call MHD may run the handler and free x at any time */
			MHD_resume_connection(x->conn);
		} else {
			pp = &x->next;
		}
	}
}

/* The earliest deadline of a waiter (srv_mono seconds), or now + WAITERS_IDLE_S. Lock held. */
static double waiters_next_locked(const srv_waiters *w)
{
	double next = srv_mono() + WAITERS_IDLE_S;
	for (const srv_waiter *x = w->head; x; x = x->next)
		if (x->deadline < next)
			next = x->deadline;
	return next;
}

static void *waiters_timer(void *arg)
{
	srv_waiters *w = arg;
	pthread_mutex_lock(&w->lock);
	while (!w->stop) {
		/* CLOCK_REALTIME for the condition variable: a deadline from srv_mono moved over */
		double dt = waiters_next_locked(w) - srv_mono();
		if (dt > 0) {
			struct timespec ts;
			clock_gettime(CLOCK_REALTIME, &ts);
			long long ns = ts.tv_nsec + (long long)(dt * 1e9) + 1000000; /* +1 ms: past it */
			ts.tv_sec += (time_t)(ns / 1000000000LL);
			ts.tv_nsec = (long)(ns % 1000000000LL);
			pthread_cond_timedwait(&w->cond, &w->lock, &ts);
		}
		waiters_resume_locked(w, NULL, srv_mono());
	}
	pthread_mutex_unlock(&w->lock);
	return NULL;
}

int srv_waiters_alloc(srv_waiters **out)
{
	srv_waiters *w = calloc(1, sizeof *w);
	*out = NULL;
	if (!w)
		return -1;
	pthread_mutex_init(&w->lock, NULL);
	pthread_cond_init(&w->cond, NULL);
	if (pthread_create(&w->timer, NULL, waiters_timer, w) != 0) {
		pthread_mutex_destroy(&w->lock);
		pthread_cond_destroy(&w->cond);
		free(w);
		return -1;
	}
	w->timer_started = 1;
	*out = w;
	return 0;
}

void srv_waiters_resume_all(srv_waiters *w)
{
	if (!w)
		return;
	pthread_mutex_lock(&w->lock);
	w->stop = 1; /* and no new waits: MHD cannot stop with suspended connections */
	waiters_resume_locked(w, NULL, 0);
	pthread_mutex_unlock(&w->lock);
}

void srv_waiters_free(srv_waiters *w)
{
	if (!w)
		return;
	pthread_mutex_lock(&w->lock);
	w->stop = 1;
	waiters_resume_locked(w, NULL, 0);
	pthread_cond_signal(&w->cond);
	pthread_mutex_unlock(&w->lock);
	if (w->timer_started)
		pthread_join(w->timer, NULL);
	pthread_mutex_destroy(&w->lock);
	pthread_cond_destroy(&w->cond);
	free(w);
}

void srv_waiters_notify(srv_waiters *w, const char *job_id)
{
	if (!w)
		return;
	pthread_mutex_lock(&w->lock);
	waiters_resume_locked(w, job_id, 0);
	pthread_mutex_unlock(&w->lock);
}

int srv_waiters_suspend(srv_waiters *w, srv_waiter *slot, struct MHD_Connection *conn,
			const char *job_id, double deadline, int (*is_final)(void *), void *ctx)
{
	int suspended = 0;
	pthread_mutex_lock(&w->lock);
	/* checked under the lock: a worker stores the final state before it notifies, so
	 * either we see the state here or the notify sees this waiter */
	if (!w->stop && !is_final(ctx)) {
		memset(slot, 0, sizeof *slot);
		slot->conn = conn;
		snprintf(slot->job_id, sizeof slot->job_id, "%s", job_id);
		slot->deadline = deadline;
		slot->next = w->head;
		w->head = slot;
		MHD_suspend_connection(conn);
		suspended = 1;
		pthread_cond_signal(&w->cond); /* the timer re-arms for this deadline */
	}
	pthread_mutex_unlock(&w->lock);
	return suspended;
}
