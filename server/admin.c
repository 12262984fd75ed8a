/* server/admin.c: the operator's subcommands of build/drilldyn, run next to (or without) a
 * live server on the same data directory:
 *   drilldyn keys create --role read|submit|admin [--label TEXT] [--rate N] [--max-active N]
 *                        --data DIR        prints the new key once; only its hash is stored
 *   drilldyn keys list --data DIR
 *   drilldyn keys revoke KEY_ID --data DIR
 *   drilldyn backup --data DIR OUT         online backup (sqlite3_backup) to a new file
 *   drilldyn check --data DIR              PRAGMA integrity_check
 * Each also takes --store URL (a shared PostgreSQL store instead of --data's database).
 * Exit status 0, 1 when the operation failed, 2 on a usage error. */
#include "srv.h"

#include <errno.h>
#include <nettle/sha2.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>
#include <sys/random.h>
#include <sys/stat.h>
#include <unistd.h>

void srv_key_hash(const char *key, char hex[65])
{
	struct sha256_ctx c;
	uint8_t d[SHA256_DIGEST_SIZE];
	sha256_init(&c);
	sha256_update(&c, strlen(key), (const uint8_t *)key);
	sha256_digest(&c, sizeof d, d);
	for (size_t i = 0; i < sizeof d; i++)
		snprintf(hex + 2 * i, 3, "%02x", d[i]);
}

int srv_role_rank(const char *role)
{
	if (!role)
		return 0;
	if (strcmp(role, "read") == 0)
		return 1;
	if (strcmp(role, "submit") == 0)
		return 2;
	if (strcmp(role, "admin") == 0)
		return 3;
	return 0;
}

static int admin_random_hex(char *out, size_t nbytes)
{
	unsigned char r[32];
	if (nbytes > sizeof r || getrandom(r, nbytes, 0) != (ssize_t)nbytes)
		return -1;
	for (size_t i = 0; i < nbytes; i++)
		snprintf(out + 2 * i, 3, "%02x", r[i]);
	return 0;
}

int srv_key_new(store *st, const char *role, const char *label, int rate, int max_active, char key[128],
		char id[24])
{
	char secret[65], hash[65];
	id[0] = 'k';
	if (!srv_role_rank(role) || admin_random_hex(id + 1, 6) != 0 || admin_random_hex(secret, 24) != 0)
		return -1;
	snprintf(key, 128, "ddk_%s_%s", id, secret);
	srv_key_hash(key, hash);
	if (store_key_create(st, id, hash, role, label, rate, max_active) != STORE_OK)
		return -1;
	return 0;
}

static void admin_usage(FILE *to)
{
	fprintf(to, "usage: drilldyn keys create --role read|submit|admin [--label TEXT] [--rate N]\n"
		    "                            [--max-active N] --data DIR\n"
		    "       drilldyn keys list --data DIR\n"
		    "       drilldyn keys revoke KEY_ID --data DIR\n"
		    "       drilldyn backup --data DIR OUT\n"
		    "       drilldyn check --data DIR\n"
		    "each also takes --store URL: a shared PostgreSQL store (postgresql://...)\n");
}

static void admin_print_key(void *ctx, const store_key *k, const char *label, long long created)
{
	char c[40], r[40];
	(void)ctx;
	srv_iso8601(created, c, sizeof c);
	if (k->revoked_ms)
		srv_iso8601(k->revoked_ms, r, sizeof r);
	printf("%s\t%s\t%s\trate=%d\tmax_active=%d\t%s\t%s\n", k->id, k->role, c, k->rate_per_min,
	       k->max_active, k->revoked_ms ? "revoked" : "active", label ? label : "");
	if (k->revoked_ms)
		printf("\t(revoked %s)\n", r);
}

static int admin_int(const char *s, int *out)
{
	char *end = NULL;
	errno = 0;
	long v = strtol(s, &end, 10);
	if (errno || end == s || *end || v < 0 || v > 1000000)
		return -1;
	*out = (int)v;
	return 0;
}

int srv_admin_main(int argc, char **argv)
{
	const char *data = "./var", *role = NULL, *label = NULL, *store_url = NULL;
	const char *pos[3] = {NULL, NULL, NULL};
	int npos = 0, rate = 0, max_active = 0, result = 1;
	char path[SRV_MAX_FSPATH + 64], err[512];
	store *st = NULL;

	for (int i = 1; i < argc; i++) {
		const char *a = argv[i];
		int more = i + 1 < argc;
		if (strcmp(a, "--data") == 0 && more)
			data = argv[++i];
		else if (strcmp(a, "--store") == 0 && more)
			store_url = argv[++i];
		else if (strcmp(a, "--role") == 0 && more)
			role = argv[++i];
		else if (strcmp(a, "--label") == 0 && more)
			label = argv[++i];
		else if (strcmp(a, "--rate") == 0 && more) {
			if (admin_int(argv[++i], &rate) != 0) {
				fprintf(stderr, "drilldyn: --rate needs requests per minute\n");
				return 2;
			}
		} else if (strcmp(a, "--max-active") == 0 && more) {
			if (admin_int(argv[++i], &max_active) != 0) {
				fprintf(stderr, "drilldyn: --max-active needs a number of jobs\n");
				return 2;
			}
		} else if (a[0] != '-' && npos < 3)
			pos[npos++] = a;
		else {
			admin_usage(stderr);
			return 2;
		}
	}
	int keys = strcmp(pos[0], "keys") == 0;
	if ((keys && (npos < 2 || (strcmp(pos[1], "create") != 0 && strcmp(pos[1], "list") != 0 &&
				   strcmp(pos[1], "revoke") != 0))) ||
	    (keys && strcmp(pos[1], "revoke") == 0 && npos != 3) ||
	    (keys && strcmp(pos[1], "revoke") != 0 && npos != 2) ||
	    (strcmp(pos[0], "backup") == 0 && npos != 2) || (strcmp(pos[0], "check") == 0 && npos != 1)) {
		admin_usage(stderr);
		return 2;
	}
	if (keys && strcmp(pos[1], "create") == 0 && !srv_role_rank(role)) {
		fprintf(stderr, "drilldyn: keys create needs --role read, submit or admin\n");
		return 2;
	}
	if (label && strlen(label) > SRV_MAX_LABEL_CHARS) {
		fprintf(stderr, "drilldyn: --label is longer than %d characters\n", SRV_MAX_LABEL_CHARS);
		return 2;
	}
	struct stat sb;
	if (!store_url && (stat(data, &sb) != 0 || !S_ISDIR(sb.st_mode))) {
		fprintf(stderr, "drilldyn: %s is not a data directory\n", data);
		return 1;
	}
	snprintf(path, sizeof path, "%s/drilldyn.db", data);
	if (store_open_url(store_url, data, &st, err, sizeof err) != STORE_OK) {
		fprintf(stderr, "drilldyn: %s\n", err);
		return 1;
	}
	if (keys && strcmp(pos[1], "create") == 0) {
		char id[24], key[128];
		if (srv_key_new(st, role, label, rate, max_active, key, id) != 0) {
			fprintf(stderr, "drilldyn: cannot create the key\n");
			goto out;
		}
		printf("%s\n", key);
		fprintf(stderr,
			"drilldyn: key %s (%s) created; it is shown only this once, store it "
			"now (the server keeps only its hash)\n",
			id, role);
	} else if (keys && strcmp(pos[1], "list") == 0) {
		if (store_key_list(st, admin_print_key, NULL) != STORE_OK)
			goto out;
	} else if (keys) {
		int rc = store_key_revoke(st, pos[2]);
		if (rc != STORE_OK) {
			fprintf(stderr, "drilldyn: %s: %s\n", pos[2],
				rc == STORE_ENOTFOUND ? "no such active key" : store_strerror(rc));
			goto out;
		}
		fprintf(stderr, "drilldyn: key %s revoked\n", pos[2]);
	} else if (strcmp(pos[0], "backup") == 0) {
		if (access(pos[1], F_OK) == 0) {
			fprintf(stderr, "drilldyn: %s exists; back up to a new file\n", pos[1]);
			goto out;
		}
		if (store_backup(st, pos[1], err, sizeof err) != STORE_OK) {
			fprintf(stderr, "drilldyn: %s\n", err);
			unlink(pos[1]);
			goto out;
		}
		store *chk = NULL;
		char msg[256];
		if (store_open(pos[1], &chk, err, sizeof err) != STORE_OK ||
		    store_integrity(chk, msg, sizeof msg) != STORE_OK) {
			fprintf(stderr, "drilldyn: the backup %s does not check out: %s\n", pos[1],
				chk ? msg : err);
			store_close(chk);
			goto out;
		}
		store_close(chk);
		fprintf(stderr, "drilldyn: backup of %s written to %s (integrity ok, schema %d)\n", path,
			pos[1], store_schema_version());
	} else {
		char msg[256];
		if (store_integrity(st, msg, sizeof msg) != STORE_OK) {
			printf("%s\n", msg);
			goto out;
		}
		printf("ok\n");
	}
	result = 0;
out:
	store_close(st);
	return result;
}
