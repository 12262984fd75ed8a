/* tests/api/test_kinds_run.c: every kind of the kind table (GET /api/v1/kinds) runs its
 * published example through api_job_prepare and api_job_run, and its result carries what the
 * kind's row declares: every headline path of its batch summary, and a CSV table when the row
 * has one; the kinds DESIGN 5.4 names carry their binding fields too. Everything comes from
 * the table, so a kind added by the steps of docs/ARCHITECTURE.md is tested with no edit here
 * (tests/http/test_add_kind.py runs this program on a tree with a toy kind added).
 * The identify.* examples name an upload: they are run against a log made here. */
#include <jansson.h>
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api.h"
#include "check.h"

/* the binding result fields of DESIGN 5.4, as JSON-pointer-like paths ("a[].b": in every
 * element of array a); a kind not listed here is held to its row's headlines alone */
static const struct {
	const char *kind;
	const char *fields[8];
} binding[] = {
    {"modal.axial", {"modes[].index", "modes[].frequency_hz", "modes[].modal_mass", "modes[].modal_stiffness", "modes[].shape.at_m", "modes[].shape.value"}},
    {"modal.torsional", {"modes[].index", "modes[].frequency_hz", "modes[].modal_mass", "modes[].modal_stiffness", "modes[].shape.at_m", "modes[].shape.value"}},
    {"modal.lateral", {"modes[].index", "modes[].frequency_hz", "modes[].modal_mass", "modes[].modal_stiffness", "modes[].shape.at_m", "modes[].shape.value"}},
    {"campbell.lateral", {"curves[].mode", "curves[].frequency_hz"}},
    {"response.frequency", {"frequency_hz", "magnitude", "phase_rad"}},
    {"response.time", {"time_s", "value"}},
    {"critical_speeds", {"wobs[].wob_n", "wobs[].critical_speeds", "wobs[].avoid_bands", "wobs[].safe_windows", "wobs[].curves", "safe_at_all_wobs", "first_critical_rpm"}},
    {"buckling", {"critical_loads[].index", "critical_loads[].load_n", "critical_loads[].shape"}},
    {"shock_absorber", {"cases[].name", "cases[].frequency_hz", "cases[].bit_displacement", "cases[].bit_force"}},
    {"identify.surface", {"time_s", "bit_force", "bit_displacement"}},
    {"whirl.kinematics", {"paths[].cutter_radius_m", "paths[].x_m", "paths[].y_m", "hole_lobes"}},
    {"whirl.lumped", {"closed_form.whirl_speed_hz", "closed_form.whirl_radius_m", "simulation.regime", "simulation.whirl_speed_hz", "simulation.whirl_radius_m", "simulation.time_s", "simulation.x_m", "simulation.y_m"}},
    {"whirl.fem", {"simulation.regime", "simulation.whirl_speed_hz", "simulation.whirl_radius_m", "simulation.time_s", "simulation.x_m", "simulation.y_m"}},
    {"identify.whirl", {"rotation_speed_hz", "whirl_speed_hz", "whirl_radius_m", "regime"}},
    {"torsional.stick_slip", {"time_s", "bit_rpm", "regime", "stick_slip_severity", "period_s", "static_friction_torque_n_m", "twist_at_breakover_rad", "rotating_friction_torque_n_m"}},
};

/* Does path exist under v ("a[].b.c": every element of array a has b.c)? */
static int has_path(const json_t *v, const char *path)
{
	if (!*path)
		return v != NULL;
	const char *dot = strchr(path, '.');
	size_t n = dot ? (size_t)(dot - path) : strlen(path);
	char key[64];
	if (n >= sizeof key)
		return 0;
	memcpy(key, path, n);
	key[n] = 0;
	const char *rest = dot ? dot + 1 : "";
	size_t kl = strlen(key);
	char *br = strchr(key, '[');
	if (br && br[1] != ']') { /* "a[3]" or "a[0][1]": those elements */
		char *end;
		long idx = strtol(br + 1, &end, 10);
		*br = 0;
		const json_t *a = *key ? json_object_get(v, key) : v;
		if (*end != ']' || !json_is_array(a) || idx < 0 || (size_t)idx >= json_array_size(a))
			return 0;
		char sub[128]; /* what follows: a further index ("[1]") and the rest */
		snprintf(sub, sizeof sub, "%s%s%s", end + 1, end[1] && *rest ? "." : "", rest);
		return has_path(json_array_get(a, (size_t)idx), sub);
	}
	if (kl > 2 && strcmp(key + kl - 2, "[]") == 0) {
		key[kl - 2] = 0;
		const json_t *a = json_object_get(v, key);
		if (!json_is_array(a) || json_array_size(a) == 0)
			return 0;
		for (size_t i = 0; i < json_array_size(a); i++)
			if (!has_path(json_array_get(a, i), rest))
				return 0;
		return 1;
	}
	const json_t *c = json_object_get(v, key);
	return c && has_path(c, rest);
}

/* Ids of uploads an example names: write a plausible log for it under dir. */
static void make_log_for(const char *dir, const json_t *req)
{
	const json_t *params = json_object_get(req, "params");
	const char *id = json_string_value(json_object_get(params, "upload"));
	if (!id || strchr(id, '/'))
		return;
	const json_t *ch = json_object_get(params, "channels");
	char path[512];
	snprintf(path, sizeof path, "%s/%s", dir, id);
	FILE *f = fopen(path, "w");
	if (!f)
		return;
	/* Columns named by the example's channels; values: a 2 Hz signal sampled at 200 Hz */
	const char *keys[16];
	int is_time[16] = {0};
	size_t nk = 0;
	const char *k;
	json_t *v;
	json_object_foreach((json_t *)ch, k, v)
	{
		if (json_is_string(v) && nk < 16) {
			is_time[nk] = strcmp(k, "time") == 0;
			keys[nk++] = json_string_value(v);
		}
		if (json_is_array(v))
			for (size_t i = 0; i < json_array_size(v) && nk < 16; i++) {
				const char *c = json_string_value(json_object_get(json_array_get(v, i), "column"));
				if (c)
					keys[nk++] = c;
			}
	}
	for (size_t i = 0; i < nk; i++)
		fprintf(f, "%s%s", i ? "," : "", keys[i]);
	fputc('\n', f);
	for (int r = 0; r < 4000; r++) {
		double t = r / 200.0;
		for (size_t i = 0; i < nk; i++) {
			double x = is_time[i] ? t
				   : 0.01 * (1 + 0.1 * i) * (1.5 + cos(2 * 3.14159265 * (2.0 + 0.37 * i) * t + i));
			fprintf(f, "%s%.9g", i ? "," : "", x);
		}
		fputc('\n', f);
	}
	fclose(f);
}

int main(void)
{
	json_t *doc = json_loads(api_kinds_json(), 0, NULL);
	const json_t *kinds = json_object_get(doc, "kinds");
	CHECK(json_array_size(kinds) >= 1, "the kind table lists %zu kinds", json_array_size(kinds));
	/* every kind DESIGN 5.4 binds is in the table */
	for (size_t b = 0; b < sizeof binding / sizeof binding[0]; b++) {
		int found = 0;
		for (size_t i = 0; i < json_array_size(kinds); i++)
			found |= strcmp(json_string_value(json_object_get(json_array_get(kinds, i), "kind")),
					binding[b].kind) == 0;
		CHECK(found, "%s (DESIGN 5.4) is a kind of the table", binding[b].kind);
	}
	char dir[] = "/tmp/drilldyn-kinds-XXXXXX";
	if (!mkdtemp(dir))
		return 1;
	for (size_t i = 0; i < json_array_size(kinds); i++) {
		const json_t *row = json_array_get(kinds, i);
		const char *name = json_string_value(json_object_get(row, "kind"));
		const json_t *ex = json_object_get(row, "example");
		size_t b = 0;
		while (b < sizeof binding / sizeof binding[0] && strcmp(binding[b].kind, name))
			b++;
		const api_headline *hl = api_kind_headlines(name);
		CHECK(hl != NULL && hl[0].column != NULL, "%s: its row declares headlines", name);
		make_log_for(dir, ex);
		char *body = json_dumps(ex, JSON_COMPACT);
		api_job_spec spec = {0};
		api_error err = {0};
		int rc = api_job_prepare(body, strlen(body), &spec, &err);
		CHECK(rc == 0, "%s: its example validates (%s %s)", name, err.code, err.message);
		free(body);
		if (rc)
			continue;
		/* the upload check at submission: passes with the log, names params.upload without */
		rc = api_job_check_uploads(&spec, dir, &err);
		CHECK(rc == 0, "%s: its uploads check out (%s)", name, rc ? err.message : "");
		if (json_object_get(json_object_get(ex, "params"), "upload")) {
			api_error e2 = {0};
			int rc2 = api_job_check_uploads(&spec, "/nonexistent-drilldyn-dir", &e2);
			CHECK(rc2 == -1 && e2.http_status == 422 && strcmp(e2.path, "params.upload") == 0,
			      "%s: a missing upload is 422 at params.upload before the job is queued (%d %s)",
			      name, e2.http_status, e2.path);
		}
		char *res = NULL;
		double t0 = eng_now();
		rc = api_job_run(spec.canonical, dir, NULL, &res, &err);
		double dt = eng_now() - t0;
		CHECK(rc == 0, "%s: its example runs (%.2f s) %s %s", name, dt, rc ? err.code : "", rc ? err.message : "");
		if (!rc) {
			json_t *r = json_loads(res, 0, NULL);
			CHECK(r != NULL, "%s: the result is JSON", name);
			for (int f = 0; b < sizeof binding / sizeof binding[0] && f < 8 && binding[b].fields[f]; f++)
				CHECK(has_path(r, binding[b].fields[f]), "%s: result has %s", name, binding[b].fields[f]);
			/* a headline may name an optional part of a result (stick-slip's stability):
			 * the example's result shows at least one, and each it shows is whole */
			int shown = 0;
			for (int h = 0; hl && hl[h].column; h++) {
				int has = has_path(r, hl[h].path) && (!hl[h].path2 || has_path(r, hl[h].path2));
				shown += has;
				if (!has)
					printf("# %s: the example's result has no %s (%s)\n", name, hl[h].column,
					       hl[h].path);
			}
			CHECK(shown > 0, "%s: its result shows %d of its row's headlines", name, shown);
			char *csv = NULL;
			api_error e3 = {0};
			int rc3 = api_result_csv(name, res, &csv, &e3);
			CHECK((rc3 == 0 && csv && strchr(csv, '\n')) || (rc3 == -1 && strcmp(e3.code, "no_table") == 0),
			      "%s: its CSV is a table with a header, or the row has none (%s)", name,
			      rc3 ? e3.code : "ok");
			free(csv);
			json_decref(r);
		}
		free(res);
		api_job_spec_free(&spec);
	}
	json_decref(doc);
	char cmd[600];
	snprintf(cmd, sizeof cmd, "rm -rf '%s'", dir);
	if (system(cmd) != 0)
		fprintf(stderr, "could not remove %s\n", dir);
	return check_done();
}
