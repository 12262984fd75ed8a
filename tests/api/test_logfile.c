/* tests/api/test_logfile.c: the streaming CSV / LAS 2.0 log parser (api/logfile.c): good files
 * inspected and read back exactly, every malformed kind refused with 422 naming line and
 * column, caps, CRLF, comments, lines across the reader's chunk boundaries. */
#include <dirent.h>
#include <jansson.h>
#include <stdint.h>
#include <stdlib.h>
#include <string.h>
#include <unistd.h>

#include "api.h"
#include "check.h"
#include "kinds.h"
#include "logfile.h"

static char dir[64];

static const char *write_file(const char *name, const char *text)
{
	static char path[256];
	snprintf(path, sizeof path, "%s/%s", dir, name);
	FILE *f = fopen(path, "wb");
	fputs(text, f);
	fclose(f);
	return path;
}

/* Inspects text and expects a 422 "invalid_log" (or code) whose message holds want. */
static void expect_bad(const char *name, const char *text, const char *code, const char *want)
{
	const char *p = write_file(name, text);
	char *js = NULL;
	api_error err;
	memset(&err, 0, sizeof err);
	int rc = api_log_inspect(p, &js, &err);
	CHECK(rc == -1 && !js && err.http_status == 422 && strcmp(err.code, code) == 0 &&
		  strstr(err.message, want),
	      "%s: 422 %s naming \"%s\" (got %d %s: %s)", name, code, want, err.http_status, err.code,
	      err.message);
	free(js);
}

static void check_csv_good(const char *name, const char *text)
{
	const char *p = write_file(name, text);
	char *js = NULL;
	api_error err;
	memset(&err, 0, sizeof err);
	int rc = api_log_inspect(p, &js, &err);
	CHECK(rc == 0 && js, "%s: inspected (%s)", name, err.message);
	json_t *root = js ? json_loads(js, 0, NULL) : NULL;
	json_t *cols = json_object_get(root, "columns");
	CHECK(root && strcmp(json_string_value(json_object_get(root, "format")), "csv") == 0 &&
		  json_integer_value(json_object_get(root, "rows")) == 3 && json_array_size(cols) == 4,
	      "%s: format csv, 3 rows, 4 columns (%s)", name, js ? js : "");
	const char *n1 = json_string_value(json_object_get(json_array_get(cols, 1), "name"));
	const char *u1 = json_string_value(json_object_get(json_array_get(cols, 1), "unit"));
	const char *u0 = json_string_value(json_object_get(json_array_get(cols, 0), "unit"));
	CHECK(n1 && u1 && u0 && strcmp(n1, "ax1") == 0 && strcmp(u1, "m/s2") == 0 && strcmp(u0, "s") == 0,
	      "%s: names and units from \"ax1 [m/s2]\" and \"time (s)\"", name);
	json_decref(root);
	free(js);

	const char *names[2] = {"AY", "time"};
	double *data[2];
	size_t nrows = 0;
	rc = api_log_read_columns(p, 2, names, NULL, 0, data, &nrows, NULL, &err);
	int exact = rc == 0 && nrows == 3 && data[0][0] == -0.25 && data[0][2] == 1.5e-3 && data[1][0] == 0 &&
		    data[1][1] == 0.001 && data[1][2] == 0.002;
	CHECK(exact, "%s: columns read back exactly, by name without case (%s)", name, err.message);
	if (rc == 0) {
		free(data[0]);
		free(data[1]);
	}
}

static const char csv_text[] = "# a whirl log\n"
			       "\n"
			       "time (s), ax1 [m/s2],ax2,ay\n"
			       "0,1.5,-2.5,-0.25\n"
			       "# a comment between rows\n"
			       "0.001, 2,3 ,4\n"
			       "   \n"
			       "0.002,5e-1,-7.25E+2,1.5e-3\n";

static char *crlf(const char *s)
{
	size_t n = strlen(s);
	char *o = malloc(2 * n + 1), *q = o;
	for (; *s; s++) {
		if (*s == '\n')
			*q++ = '\r';
		*q++ = *s;
	}
	*q = '\0';
	return o;
}

static const char las_text[] = "# LAS written by a test\n"
			       "~Version Information\n"
			       " VERS.                 2.0 :   CWLS LOG ASCII STANDARD - VERSION 2.0\n"
			       " WRAP.                  NO :   ONE LINE PER DEPTH STEP\n"
			       "~Well Information Block\n"
			       " STRT.S            0.0000  : START\n"
			       " STOP.S            0.0020  : STOP\n"
			       " STEP.S            0.0010  : STEP\n"
			       " NULL.            -999.25  : NULL VALUE\n"
			       " WELL.       TEST RIG 1: 2 : WELL\n"
			       "~Curve Information Block\n"
			       " TIME.S                    : 1  time\n"
			       " CS1 .V                    : 2  contact sensor 1\n"
			       " CS2.V                     : 3  contact sensor 2\n"
			       "~Parameter Information\n"
			       " BS  .MM     215.9         : BIT SIZE\n"
			       "~Other\n"
			       "   free text\n"
			       "~A  TIME  CS1  CS2\n"
			       "0.000   1.25   -999.25\n"
			       "0.001\t2.5    3.75\n"
			       "  0.002   4.0    5.0e-1\n";

static void check_las(void)
{
	const char *p = write_file("good.las", las_text);
	char *js = NULL;
	api_error err;
	memset(&err, 0, sizeof err);
	int rc = api_log_inspect(p, &js, &err);
	json_t *root = js ? json_loads(js, 0, NULL) : NULL;
	json_t *cols = json_object_get(root, "columns");
	const char *n1 = json_string_value(json_object_get(json_array_get(cols, 1), "name"));
	const char *u1 = json_string_value(json_object_get(json_array_get(cols, 1), "unit"));
	CHECK(rc == 0 && root && strcmp(json_string_value(json_object_get(root, "format")), "las") == 0 &&
		  json_integer_value(json_object_get(root, "rows")) == 3 && json_array_size(cols) == 3 &&
		  n1 && strcmp(n1, "CS1") == 0 && u1 && strcmp(u1, "V") == 0,
	      "LAS: ~C names and units, 3 rows (%s %s)", js ? js : "", err.message);
	json_decref(root);
	free(js);
	const char *names[2] = {"cs1", "TIME"};
	double *data[2];
	size_t nrows = 0;
	rc = api_log_read_columns(p, 2, names, NULL, 0, data, &nrows, NULL, &err);
	CHECK(rc == 0 && nrows == 3 && data[0][0] == 1.25 && data[0][2] == 4.0 && data[1][1] == 0.001,
	      "LAS: columns read back exactly (%s)", err.message);
	if (rc == 0) {
		free(data[0]);
		free(data[1]);
	}
	const char *n2[1] = {"CS2"};
	const char *paths[1] = {"params.channels.sensors[1].column"};
	rc = api_log_read_columns(p, 1, n2, paths, 0, data, &nrows, NULL, &err);
	CHECK(rc == -1 && data[0] == NULL && strstr(err.message, "line 20, column 3 (CS2): null"),
	      "LAS: a NULL in a channel read is refused naming line and column (%s)", err.message);
	const char *n3[1] = {"CS9"};
	rc = api_log_read_columns(p, 1, n3, paths, 0, data, &nrows, NULL, &err);
	CHECK(rc == -1 && err.http_status == 422 && strcmp(err.code, "invalid_value") == 0 &&
		  strcmp(err.path, paths[0]) == 0 && strstr(err.message, "TIME, CS1, CS2"),
	      "reader: a column not in the log is 422 at the request path, listing the columns (%s)",
	      err.message);

	char buf[2048];
	snprintf(buf, sizeof buf, "%s", las_text);
	char *w = strstr(buf, "WRAP.                  NO");
	memcpy(w + 23, "YES", 3); /* "NO :" -> "YES:" keeps the colon */
	w[26] = ':';
	expect_bad("wrap.las", buf, "invalid_log", "WRAP YES");
	snprintf(buf, sizeof buf, "%s", las_text);
	memcpy(strstr(buf, "2.0 :"), "3.0", 3);
	expect_bad("v3.las", buf, "invalid_log", "version \"3.0\"");
	snprintf(buf, sizeof buf, "%s", las_text);
	memcpy(strstr(buf, "2.5 "), "2x5", 3);
	expect_bad("badnum.las", buf, "invalid_log", "line 21, column 2 (CS1): \"2x5\" is not a number");
	snprintf(buf, sizeof buf, "%s", las_text);
	memcpy(strstr(buf, "4.0    5.0e-1"), "4.0          ", 13);
	expect_bad("ragged.las", buf, "invalid_log", "line 22 has 2 fields");
	snprintf(buf, sizeof buf, "%s", las_text);
	*strstr(buf, "~A") = '\0';
	expect_bad("noA.las", buf, "invalid_log", "ends before its ~A");
	expect_bad("noV.las", strstr(las_text, "~Well"), "invalid_log", "starts with its ~V");
	snprintf(buf, sizeof buf, "%s", las_text);
	memcpy(strstr(buf, " CS2.V "), " CS2 V ", 7);
	expect_bad("nodot.las", buf, "invalid_log", "line 14, column 1: a LAS header line needs a '.'");
	snprintf(buf, sizeof buf, "%s~O\nmore\n", las_text);
	expect_bad("afterA.las", buf, "invalid_log", "nothing may follow the ~A");
}

/* A log big enough to cross the reader's 64 KiB chunks many times, without a final newline. */
static void check_stream(void)
{
	char path[256];
	snprintf(path, sizeof path, "%s/big.csv", dir);
	FILE *f = fopen(path, "wb");
	fputs("t,a,b\r\n", f);
	size_t n = 150000;
	for (size_t i = 0; i < n; i++)
		fprintf(f, "%zu,%.17g,%zu%s", i, 0.001 * (double)i + 0.123456789, i % 7,
			i + 1 < n ? "\r\n" : "");
	fclose(f);
	const char *names[2] = {"b", "a"};
	double *data[2];
	size_t nrows = 0;
	api_error err;
	memset(&err, 0, sizeof err);
	int rc = api_log_read_columns(path, 2, names, NULL, 0, data, &nrows, NULL, &err);
	int ok = rc == 0 && nrows == n;
	for (size_t i = 0; ok && i < n; i++)
		ok = data[0][i] == (double)(i % 7) && data[1][i] == 0.001 * (double)i + 0.123456789;
	CHECK(ok, "150000 CRLF rows across chunk boundaries read exactly, last line unterminated (%s)",
	      err.message);
	if (rc == 0) {
		free(data[0]);
		free(data[1]);
	}
	rc = api_log_read_columns(path, 2, names, NULL, 1000, data, &nrows, NULL, &err);
	CHECK(rc == -1 && err.http_status == 422 && strcmp(err.code, "limit_exceeded") == 0 &&
		  data[0] == NULL,
	      "reader: the row cap is a 422 limit_exceeded (%s)", err.message);
	char *js = NULL;
	rc = api_log_inspect(path, &js, &err);
	CHECK(rc == 0 && js && strstr(js, "\"rows\":150000"), "inspect counts 150000 rows (%s)",
	      js ? js : err.message);
	free(js);

	/* A huge line: 2 MiB without a newline is refused, not buffered. */
	snprintf(path, sizeof path, "%s/huge.csv", dir);
	f = fopen(path, "wb");
	fputs("t,a\n0,", f);
	for (int i = 0; i < 2 * 1024 * 1024; i++)
		fputc('1', f);
	fputs("\n", f);
	fclose(f);
	rc = api_log_inspect(path, &js, &err);
	CHECK(rc == -1 && err.http_status == 422 && strcmp(err.code, "limit_exceeded") == 0 &&
		  strstr(err.message, "line 2"),
	      "a line over 1 MiB: 422 limit_exceeded naming the line (%s)", err.message);
	rc = api_log_inspect("/nonexistent/drilldyn.csv", &js, &err);
	CHECK(rc == -1 && err.http_status == 500 && strcmp(err.code, "io_error") == 0,
	      "a missing file: 500 io_error (%s)", err.message);
}

/* ---- The identify.whirl kind end to end: a log file through the parser, the engine and
 * back to result JSON (the engine's accuracy is tested in tests/engine/test_whirlid.c). ---- */
static const api_kind kind = {.name = "identify.whirl", .params = api_identify_whirl_params, .flags = API_KIND_NO_MODEL};

/* Backward whirl of sec. 7.5 test 2 by eq. 7.8 / 7.10 (accelerometers, in g, time in ms) and
 * eq. 7.23 solved for the distance (3 contact sensors, raw output v = 5 exp(-d / 2 mm) + 0.2). */
static void write_whirl_logs(double seconds)
{
	char path[256];
	snprintf(path, sizeof path, "%s/whirl-acc", dir);
	FILE *fa = fopen(path, "w");
	snprintf(path, sizeof path, "%s/whirl-con", dir);
	FILE *fc = fopen(path, "w");
	fputs("t [ms],a1,a2,a3\n", fa);
	fputs("time,c1,c2,c3\n", fc);
	double w = 2 * M_PI * 470 / 60, W = w - 2 * M_PI * 18.5, dR = 0.0032, R1 = 0.1, g = 9.80665;
	double ang[3] = {0, 87 * M_PI / 180, 182 * M_PI / 180}, Rh = 0.1032, Rb = 0.1;
	for (int i = 0; i < (int)(seconds * 1000); i++) {
		double t = i / 1000.0, psi = (w - W) * t, A = dR * W * W;
		fprintf(fa, "%.3f,%.9g,%.9g,%.9g\n", 1000 * t, (-A * cos(psi) - R1 * w * w) / g,
			(-A * cos(psi) + R1 * w * w) / g, A * sin(psi) / g);
		fprintf(fc, "%.6f", t);
		double bx = dR * cos(W * t), by = dR * sin(W * t);
		for (int k = 0; k < 3; k++) {
			double a = ang[k] + w * t, bu = bx * cos(a) + by * sin(a);
			double d = -bu + sqrt(bu * bu + Rh * Rh - dR * dR) - Rb;
			fprintf(fc, ",%.9g", 5 * exp(-d / 0.002) + 0.2);
		}
		fputc('\n', fc);
	}
	fclose(fa);
	fclose(fc);
}

/* Normalises text; on success runs it; returns the result (new) or NULL with err. */
static json_t *run_kind(const char *text, api_error *err, int *stage)
{
	json_error_t je;
	json_t *params = json_loads(text, JSON_REJECT_DUPLICATES, &je), *canon = NULL, *again = NULL;
	json_t *res = NULL;
	*stage = 0;
	if (!params) {
		snprintf(err->message, sizeof err->message, "test JSON: %s", je.text);
		return NULL;
	}
	if (api_identify_whirl_normalise(&kind, NULL, params, &canon, err) == 0) {
		*stage = 1;
		/* The canonical form is itself valid input and normalises to itself. */
		if (api_identify_whirl_normalise(&kind, NULL, canon, &again, err) == 0 &&
		    json_equal(canon, again)) {
			*stage = 2;
			api_run_ctx ctx = {NULL, dir, NULL};
			if (api_identify_whirl_run(&kind, &ctx, canon, &res, err) == 0)
				*stage = 3;
		}
	}
	json_decref(params);
	json_decref(canon);
	json_decref(again);
	return res;
}

static double jnum(const json_t *o, const char *k)
{
	const json_t *v = json_object_get(o, k);
	return json_is_number(v) ? json_number_value(v) : NAN;
}

static void expect_kind_error(const char *name, const char *text, int want_stage, const char *path,
			      const char *want)
{
	api_error err;
	int stage;
	memset(&err, 0, sizeof err);
	json_t *res = run_kind(text, &err, &stage);
	CHECK(!res && stage == want_stage && err.http_status == 422 &&
		  (!path || strcmp(err.path, path) == 0) && strstr(err.message, want),
	      "identify.whirl %s: 422 at %s naming \"%s\" (stage %d, %d %s at %s: %s)", name,
	      path ? path : "-", want, stage, err.http_status, err.code, err.path, err.message);
	json_decref(res);
}

static void check_kind(void)
{
	write_whirl_logs(6.0);
	api_error err;
	int stage;
	memset(&err, 0, sizeof err);
	const char *acc = "{\"upload\":\"whirl-acc\",\"method\":\"accelerometers\","
			  "\"channels\":{\"time\":\"t\",\"ax1\":\"a1\",\"ax2\":\"a2\",\"ay\":\"a3\","
			  "\"units\":{\"time\":\"ms\",\"ax1\":\"g\",\"ax2\":\"g\",\"ay\":\"g\"}},"
			  "\"accelerometer_radius\":\"100 mm\",\"lowpass\":\"50 Hz\",\"window\":\"2 s\"}";
	json_t *res = run_kind(acc, &err, &stage);
	double Wd = 470.0 / 60 - 18.5;
	/* A clean log: the engine's estimates are far inside 1e-3 (rotation, whirl) and 1 %. */
	CHECK(res && fabs(jnum(res, "rotation_speed_hz") - 470.0 / 60) < 1e-3 * 470 / 60 &&
		  fabs(jnum(res, "whirl_speed_hz") - Wd) < 1e-3 * fabs(Wd) &&
		  fabs(jnum(res, "whirl_radius_m") - 0.0032) < 0.01 * 0.0032 &&
		  strcmp(json_string_value(json_object_get(res, "regime")), "backward") == 0 &&
		  json_array_size(json_object_get(res, "windows")) == 3,
	      "identify.whirl accelerometers (g, ms): 7.833 Hz, %.4f Hz, 3.2 mm, backward, 3 windows "
	      "(stage %d: %s; got %.6g %.6g %.6g)",
	      Wd, stage, err.message, jnum(res, "rotation_speed_hz"), jnum(res, "whirl_speed_hz"),
	      jnum(res, "whirl_radius_m"));
	api_buf b;
	api_buf_init(&b, 1 << 20);
	int rc = res ? api_identify_whirl_csv(&kind, res, &b, &err) : -1;
	CHECK(rc == 0 && b.s && strncmp(b.s, "t_start_s,t_end_s,rotation_speed_hz", 35) == 0 &&
		  strstr(b.s, ",backward\n"),
	      "identify.whirl: the windows as CSV");
	api_buf_free(&b);
	json_decref(res);

#define CON_FMT                                                                                              \
	"{\"upload\":\"whirl-con\",\"method\":\"contact_sensors\","                                          \
	"\"channels\":{\"time\":\"time\",\"sensors\":[{\"column\":\"c1\",\"angle\":0},"                      \
	"{\"column\":\"c2\",\"angle\":\"87 deg\"},{\"column\":\"c3\",\"angle\":\"182 deg\"}]},"              \
	"\"bit_radius\":\"100 mm\",\"rotation_speed\":\"470 rpm\","                                          \
	"\"calibration\":{\"output\":[%s],\"distance\":[%s]}}"
	char outs[2048] = "", dists[2048] = "", text[8192];
	for (int i = 0; i <= 30; i++) {
		double d = 0.015 * i / 30;
		size_t lo = strlen(outs), ld = strlen(dists);
		snprintf(outs + lo, sizeof outs - lo, "%s%.12g", i ? "," : "", 5 * exp(-d / 0.002) + 0.2);
		snprintf(dists + ld, sizeof dists - ld, "%s\"%.12g mm\"", i ? "," : "", 1000 * d);
	}
	snprintf(text, sizeof text, CON_FMT, outs, dists);
	res = run_kind(text, &err, &stage);
	CHECK(res && fabs(jnum(res, "whirl_speed_hz") - Wd) < 1e-3 * fabs(Wd) &&
		  fabs(jnum(res, "whirl_radius_m") - 0.0032) < 0.01 * 0.0032 &&
		  fabs(jnum(res, "hole_radius_m") - 0.1032) < 1e-3 * 0.1032 &&
		  strcmp(json_string_value(json_object_get(res, "regime")), "backward") == 0 &&
		  json_is_true(json_object_get(res, "contact")) &&
		  fabs(jnum(json_object_get(res, "spectrum"), "hitting_frequency_hz") - 18.5) < 0.1,
	      "identify.whirl contact sensors (calibrated): %.4f Hz, 3.2 mm, hole 103.2 mm, "
	      "rolling on the wall, hitting 18.5 Hz (stage %d: %s)",
	      Wd, stage, err.message);
	json_decref(res);

	/* Through the framework: the request prepared (cache key), run from its canonical text
	 * with the uploads folder, and its windows as CSV. */
	{
		char req[9000];
		snprintf(req, sizeof req, "{\"kind\":\"identify.whirl\",\"params\":%s}", text);
		api_job_spec spec;
		char *rj = NULL, *csv = NULL;
		memset(&spec, 0, sizeof spec);
		int ok = api_job_prepare(req, strlen(req), &spec, &err) == 0 &&
			 api_job_run(spec.canonical, dir, NULL, &rj, &err) == 0 &&
			 api_result_csv("identify.whirl", rj, &csv, &err) == 0;
		json_t *jr = ok ? json_loads(rj, 0, NULL) : NULL;
		CHECK(jr && strcmp(json_string_value(json_object_get(jr, "regime")), "backward") == 0 &&
			  fabs(jnum(jr, "whirl_speed_hz") - Wd) < 1e-3 * fabs(Wd) && csv &&
			  strstr(csv, "hole_radius_m"),
		      "identify.whirl through api_job_prepare / api_job_run / api_result_csv (%s)",
		      err.message);
		json_decref(jr);
		free(rj);
		free(csv);
		api_job_spec_free(&spec);
	}

	char bad[8192];
	snprintf(bad, sizeof bad, "%s", text);
	char *third = strstr(bad, ",{\"column\":\"c3\"");
	memmove(third, strstr(third, "}]") + 1, strlen(strstr(third, "}]") + 1) + 1);
	expect_kind_error("two sensors", bad, 0, "params.channels.sensors", "between 3 and");
	snprintf(bad, sizeof bad, "%s", text);
	memcpy(strstr(bad, "\"182 deg\""), "\"447 deg\"", 9); /* 447 = 87 + 360 */
	expect_kind_error("a sensor angle repeated", bad, 0, "params.channels.sensors[2].angle",
			  "sensors[1] (447 deg); the angles must be distinct");
	snprintf(bad, sizeof bad, "%s", text);
	char *o5 = strstr(bad, "\"output\":[") + 10;
	for (int k = 0; k < 5; k++)
		o5 = strchr(o5, ',') + 1;
	memcpy(o5, "9", 1); /* an output far above its neighbours: the curve turns back */
	expect_kind_error("a calibration not monotonic", bad, 0, "params.calibration.output[5]",
			  "strictly monotonic");
	expect_kind_error("missing ay",
			  "{\"upload\":\"whirl-acc\",\"method\":\"accelerometers\",\"channels\":"
			  "{\"time\":\"t\",\"ax1\":\"a1\",\"ax2\":\"a2\"},\"accelerometer_radius\":0.1}",
			  0, "params.channels.ay", "required");
	expect_kind_error("a column not in the log",
			  "{\"upload\":\"whirl-acc\",\"method\":\"accelerometers\",\"channels\":"
			  "{\"time\":\"t\",\"ax1\":\"a1\",\"ax2\":\"a2\",\"ay\":\"a9\"},"
			  "\"accelerometer_radius\":0.1}",
			  2, "params.channels.ay", "\"a9\" is not in the log");
	expect_kind_error("a log too short for the low-pass",
			  "{\"upload\":\"whirl-acc\",\"method\":\"accelerometers\",\"channels\":"
			  "{\"time\":\"t\",\"ax1\":\"a1\",\"ax2\":\"a2\",\"ay\":\"a3\","
			  "\"units\":{\"time\":\"ms\"}},\"accelerometer_radius\":0.1,\"lowpass\":\"0.4 Hz\"}",
			  2, "params", "too short");
	expect_kind_error("an upload id with a path",
			  "{\"upload\":\"../etc/passwd\",\"method\":"
			  "\"accelerometers\",\"channels\":{\"time\":\"t\"}}",
			  0, "params.upload", "upload id");
	expect_kind_error("no such upload",
			  "{\"upload\":\"nothere\",\"method\":\"accelerometers\",\"channels\":"
			  "{\"time\":\"t\",\"ax1\":\"a1\",\"ax2\":\"a2\",\"ay\":\"a3\"},"
			  "\"accelerometer_radius\":0.1}",
			  2, "params.upload", "no such upload");
	expect_kind_error("a unit of the wrong dimension",
			  "{\"upload\":\"whirl-acc\",\"method\":\"accelerometers\",\"channels\":"
			  "{\"time\":\"t\",\"ax1\":\"a1\",\"ax2\":\"a2\",\"ay\":\"a3\","
			  "\"units\":{\"ax1\":\"mm\"}},\"accelerometer_radius\":0.1}",
			  0, "params.channels.units.ax1", "not a unit of acceleration");
	expect_kind_error("an unknown method",
			  "{\"upload\":\"whirl-acc\",\"method\":\"magic\","
			  "\"channels\":{\"time\":\"t\"}}",
			  0, "params.method", "accelerometers");
	expect_kind_error("contact sensors without a rotation speed",
			  "{\"upload\":\"whirl-con\",\"method\":\"contact_sensors\",\"channels\":"
			  "{\"time\":\"time\",\"sensors\":[{\"column\":\"c1\",\"angle\":0},{\"column\":"
			  "\"c2\",\"angle\":1.5},{\"column\":\"c3\",\"angle\":3.2}]},\"bit_radius\":0.1}",
			  0, "params.rotation_speed", "required");
}

/* api_identify_whirl_check_upload on the normalised text: 0 (want_path NULL) or a 422 at
 * want_path whose message holds want. */
static void expect_check(const char *name, const char *text, const char *want_path, const char *want)
{
	json_error_t je;
	json_t *params = json_loads(text, JSON_REJECT_DUPLICATES, &je), *canon = NULL;
	api_error err;
	memset(&err, 0, sizeof err);
	int nrc = params ? api_identify_whirl_normalise(&kind, NULL, params, &canon, &err) : -1;
	int rc = nrc == 0 ? api_identify_whirl_check_upload(&kind, canon, dir, &err) : -2;
	if (!want_path)
		CHECK(rc == 0, "check before queuing, %s: accepted (%d: %s)", name, rc, err.message);
	else
		CHECK(rc == -1 && err.http_status == 422 && strcmp(err.path, want_path) == 0 &&
			  strstr(err.message, want),
		      "check before queuing, %s: 422 at %s naming \"%s\" (%d, %d at %s: %s)", name, want_path,
		      want, rc, err.http_status, err.path, err.message);
	json_decref(params);
	json_decref(canon);
}

/* Long lines: the reader's buffer starts at 128 KiB and grows to one line (1 MiB) and a chunk;
 * a 300 KB comment and a 900 KB one are read across the growth, a 1 MiB + 1 line is refused. */
static void check_long_lines(void)
{
	size_t sizes[3] = {300000, 900000, API_LOG_MAX_LINE_BYTES + 1};
	for (int k = 0; k < 3; k++) {
		char path[256];
		snprintf(path, sizeof path, "%s/long-%d.csv", dir, k);
		FILE *f = fopen(path, "wb");
		fputs("t,v\n0,1.25\n#", f);
		for (size_t i = 1; i < sizes[k]; i++)
			fputc('x', f);
		fputs("\n1,2.5\n", f);
		fclose(f);
		const char *names[1] = {"v"};
		double *v[1] = {0};
		size_t n = 0;
		api_error err;
		memset(&err, 0, sizeof err);
		int rc = api_log_read_columns(path, 1, names, NULL, 0, v, &n, NULL, &err);
		if (k < 2)
			CHECK(rc == 0 && n == 2 && v[0][0] == 1.25 && v[0][1] == 2.5,
			      "a %zu-byte comment line is read past (%s)", sizes[k], err.message);
		else
			CHECK(rc == -1 && strcmp(err.code, "limit_exceeded") == 0 &&
				  strstr(err.message, "line 3"),
			      "a line of 1 MiB + 1 byte is refused, naming line 3 (%s)", err.message);
		free(v[0]);
	}
}

/* The head of a log (api_log_read_head) and the check a request gets before it is queued. */
static void check_head(void)
{
	/* The whirl logs of check_kind (6 s at 1 kHz): the head is the first rows of the full read,
	 * value for value, and a head longer than the log is the whole log. */
	char path[256];
	snprintf(path, sizeof path, "%s/whirl-acc", dir);
	const char *names[2] = {"a2", "t"}, *paths[2] = {"x.a2", "x.t"};
	double *full[2] = {0}, *head[2] = {0};
	size_t nf = 0, nh = 0;
	api_error err;
	memset(&err, 0, sizeof err);
	int ok = api_log_read_columns(path, 2, names, paths, 0, full, &nf, NULL, &err) == 0 &&
		 api_log_read_head(path, 2, names, paths, 37, head, &nh, &err) == 0;
	int same = ok && nh == 37;
	for (size_t i = 0; same && i < nh; i++)
		same = head[0][i] == full[0][i] && head[1][i] == full[1][i];
	CHECK(same && nf == 6000, "api_log_read_head: 37 rows, equal to the full read's first (%zu %zu %s)",
	      nh, nf, err.message);
	for (int i = 0; i < 2; i++) {
		free(full[i]);
		free(head[i]);
		head[i] = NULL;
	}
	CHECK(api_log_read_head(path, 1, names, paths, API_LOG_MAX_HEAD_ROWS, head, &nh, &err) == 0 &&
		  nh == 6000,
	      "api_log_read_head: a head longer than the log is the log (%zu rows)", nh);
	free(head[0]);
	const char *absent[1] = {"a9"}, *apath[1] = {"params.channels.ay"};
	CHECK(api_log_read_head(path, 1, absent, apath, 2, head, &nh, &err) == -1 && !head[0] &&
		  err.http_status == 422 && strcmp(err.path, "params.channels.ay") == 0,
	      "api_log_read_head: an absent column is 422 at its path (%s)", err.message);
	CHECK(api_log_read_head(path, 1, names, paths, 0, head, &nh, &err) == -1 && !head[0] &&
		  strcmp(err.code, "limit_exceeded") == 0,
	      "api_log_read_head: 0 rows asked is refused");
	/* The logs of the checks: 6000 samples at 1 kHz (whirl-acc, time in ms) and 50 (short). */
	FILE *f;
	snprintf(path, sizeof path, "%s/short-con", dir);
	f = fopen(path, "w");
	fputs("time,c1,c2,c3\n", f);
	for (int i = 0; i < 50; i++)
		fprintf(f, "%.3f,1.5,2.5,3.5\n", i / 1000.0);
	fclose(f);
#define ACC_REQ(upload, ay, extra)                                                                           \
	"{\"upload\":\"" upload                                                                              \
	"\",\"method\":\"accelerometers\",\"channels\":{\"time\":\"t\",\"ax1\":\"a1\","                      \
	"\"ax2\":\"a2\",\"ay\":\"" ay "\",\"units\":{\"time\":\"ms\"}},\"accelerometer_radius\":0.1" extra   \
	"}"
	expect_check("a good accelerometer request", ACC_REQ("whirl-acc", "a3", ""), NULL, "");
	/* 50 Hz at 1 kHz pads 60 samples a side (eng_butter_padding: ceil(3 fs / fc)); 0.4 Hz pads
	 * 7500, more than the 6000 samples. */
	expect_check("a column not in the log", ACC_REQ("whirl-acc", "a9", ""), "params.channels.ay",
		     "\"a9\" is not in the log");
	expect_check("no such upload", ACC_REQ("nothere", "a3", ""), "params.upload", "no such upload");
	expect_check("a log too short for the low-pass",
		     ACC_REQ("whirl-acc", "a3", ",\"lowpass\":\"0.4 Hz\""), "params.upload",
		     "6000 samples, too short for a 0.4 Hz low-pass (more than 15000");
	expect_check("a low-pass past the Nyquist frequency",
		     ACC_REQ("whirl-acc", "a3", ",\"lowpass\":\"600 Hz\""), "params.lowpass",
		     "below half the log's sample rate (500 Hz)");
#define CON_REQ(upload)                                                                                      \
	"{\"upload\":\"" upload "\",\"method\":\"contact_sensors\",\"channels\":{\"time\":\"time\","         \
	"\"sensors\":[{\"column\":\"c1\",\"angle\":0},{\"column\":\"c2\",\"angle\":1.5},{\"column\":\"c3\"," \
	"\"angle\":3.2}]},\"bit_radius\":0.1,\"rotation_speed\":\"470 rpm\"}"
	expect_check("a good contact-sensor request", CON_REQ("whirl-con"), NULL, "");
	expect_check("a contact log under 64 samples", CON_REQ("short-con"), "params.upload",
		     "50 samples, too short");
#undef CON_REQ
#undef ACC_REQ
}

/* The parser's fast path (Clinger) against strtod on numbers written many ways: every value
 * must be the one strtod gives, bit for bit. */
static void check_numbers(void)
{
	char path[256];
	snprintf(path, sizeof path, "%s/numbers.csv", dir);
	FILE *f = fopen(path, "wb");
	fputs("v\n", f);
	uint64_t x = 0x2545F4914F6CDD1DULL;
	enum { NNUM = 60000 };
	static char text[NNUM][40];
	for (int i = 0; i < NNUM; i++) {
		x ^= x << 13;
		x ^= x >> 7;
		x ^= x << 17;
		double v =
		    ((double)(x >> 11) / 9007199254740992.0 - 0.5) * pow(10.0, (double)((int)(x % 41) - 20));
		switch (i % 6) {
		case 0:
			snprintf(text[i], sizeof text[i], "%.6g", v);
			break;
		case 1:
			snprintf(text[i], sizeof text[i], "%.9g", v);
			break;
		case 2:
			snprintf(text[i], sizeof text[i], "%.15g", v);
			break;
		case 3:
			snprintf(text[i], sizeof text[i], "%.17g", v);
			break;
		case 4:
			snprintf(text[i], sizeof text[i], "%.3e", v);
			break;
		default:
			snprintf(text[i], sizeof text[i], "%.12f", v);
			break;
		}
		fprintf(f, "%s\n", text[i]);
	}
	fclose(f);
	const char *names[1] = {"v"};
	double *data[1];
	size_t n = 0;
	api_error err;
	int rc = api_log_read_columns(path, 1, names, NULL, 0, data, &n, NULL, &err);
	int same = rc == 0 && n == NNUM, first_bad = -1;
	for (int i = 0; same && i < NNUM; i++)
		if (memcmp(&data[0][i], &(double){strtod(text[i], NULL)}, sizeof(double)) != 0) {
			same = 0;
			first_bad = i;
		}
	CHECK(same, "60000 numbers in 6 formats parse to strtod's value bit for bit (first bad %d: %s)",
	      first_bad, first_bad >= 0 ? text[first_bad] : "");
	if (rc == 0)
		free(data[0]);
}

/* The same, with the numbers as the fields of 3-column rows (the fast path reads a field up to
 * its comma in one pass), in formats that take the other routes too: more than 19 digits
 * (zero padded, or long fractions: counted digit by digit, then Clinger or strtod), explicit
 * signs, a bare leading or trailing point. Every value must be strtod's, bit for bit, in the
 * column and row it was written to, by the reader and by the scan of uploads. */
static void check_numbers_columns(void)
{
	char path[256];
	snprintf(path, sizeof path, "%s/numbers3.csv", dir);
	FILE *f = fopen(path, "wb");
	fputs("a,b,c\n", f);
	uint64_t x = 0x9E3779B97F4A7C15ULL;
	enum { NROW = 20000, NF = 10 };
	static char text[NROW * 3][48];
	for (int i = 0; i < NROW * 3; i++) {
		x ^= x << 13;
		x ^= x >> 7;
		x ^= x << 17;
		double v =
		    ((double)(x >> 11) / 9007199254740992.0 - 0.5) * pow(10.0, (double)((int)(x % 31) - 15));
		switch (i % NF) {
		case 0:
			snprintf(text[i], sizeof text[i], "%.6g", v);
			break;
		case 1:
			snprintf(text[i], sizeof text[i], "%+.17g", v);
			break;
		case 2:
			snprintf(text[i], sizeof text[i], "%.22f", v); /* > 19 digits */
			break;
		case 3:
			snprintf(text[i], sizeof text[i], "%030.6f", v); /* zero padded: > 19 digits */
			break;
		case 4:
			snprintf(text[i], sizeof text[i], "%.3E", v);
			break;
		case 5:
			snprintf(text[i], sizeof text[i], "%.6f", v);
			break;
		case 6:
			snprintf(text[i], sizeof text[i], "%.0f.", fabs(v) * 1e6); /* "123." */
			break;
		case 7: {
			char t[40];
			snprintf(t, sizeof t, "%.8f", fabs(v) - floor(fabs(v)));
			snprintf(text[i], sizeof text[i], "%s", t + 1); /* ".12345678" */
			break;
		}
		case 8:
			snprintf(text[i], sizeof text[i], "%.19e", v); /* 20 significant digits */
			break;
		default:
			snprintf(text[i], sizeof text[i], "%llu", (unsigned long long)(x >> (x % 64)));
			break;
		}
	}
	for (int r = 0; r < NROW; r++)
		fprintf(f, "%s,%s,%s\n", text[3 * r], text[3 * r + 1], text[3 * r + 2]);
	fclose(f);
	const char *names[3] = {"a", "b", "c"};
	double *data[3];
	size_t n = 0;
	api_error err;
	int rc = api_log_read_columns(path, 3, names, NULL, 0, data, &n, NULL, &err);
	int same = rc == 0 && n == NROW, first_bad = -1;
	for (int i = 0; same && i < NROW * 3; i++)
		if (memcmp(&data[i % 3][i / 3], &(double){strtod(text[i], NULL)}, sizeof(double)) != 0) {
			same = 0;
			first_bad = i;
		}
	CHECK(same, "60000 numbers in 10 formats, 3 to a row, parse to strtod's value bit for bit "
		    "(first bad %d: %s)",
	      first_bad, first_bad >= 0 ? text[first_bad] : "");
	if (rc == 0)
		for (int k = 0; k < 3; k++)
			free(data[k]);
	api_log_info info;
	rc = api_log_scan(path, &info, &err);
	CHECK(rc == 0 && info.rows == NROW && info.ncolumns == 3, "the scan accepts the same log: %zu rows",
	      rc == 0 ? info.rows : 0);
	if (rc == 0)
		api_log_info_free(&info);
}

static void remove_dir(void)
{
	DIR *d = opendir(dir);
	struct dirent *e;
	char path[512];
	while (d && (e = readdir(d))) {
		if (strcmp(e->d_name, ".") == 0 || strcmp(e->d_name, "..") == 0)
			continue;
		snprintf(path, sizeof path, "%s/%s", dir, e->d_name);
		unlink(path);
	}
	if (d)
		closedir(d);
	rmdir(dir);
}

int main(void)
{
	snprintf(dir, sizeof dir, "/tmp/test_logfile.XXXXXX");
	if (!mkdtemp(dir))
		return 1;
	check_csv_good("good.csv", csv_text);
	char *c = crlf(csv_text);
	check_csv_good("crlf.csv", c);
	free(c);
	/* A byte order mark right before the header (spreadsheet exports). */
	char bom[sizeof csv_text + 3] = "\xEF\xBB\xBF";
	memcpy(bom + 3, strstr(csv_text, "time (s)"), strlen(strstr(csv_text, "time (s)")) + 1);
	check_csv_good("bom.csv", bom);
	expect_bad("badnum.csv", "time,ax1,ax2\n0,1,2\n# c\n0.1,1,2..5\n", "invalid_log",
		   "line 4, column 3 (ax2): \"2..5\" is not a number");
	expect_bad("nan.csv", "time,ax1\n0,nan\n", "invalid_log", "line 2, column 2 (ax1): \"nan\"");
	expect_bad("inf.csv", "time,ax1\n0,1e999\n", "invalid_log", "line 2, column 2 (ax1)");
	expect_bad("empty-value.csv", "time,ax1,ax2\n0,,1\n", "invalid_log",
		   "line 2, column 2 (ax1): empty value");
	expect_bad("ragged.csv", "time,ax1,ax2\n0,1,2\n1,2\n", "invalid_log",
		   "line 3 has 2 fields; the header (line 1) has 3");
	expect_bad("long-row.csv", "time,ax1\n0,1,2\n", "invalid_log", "line 2 has 3 fields");
	expect_bad("noheader.csv", "# numbers only\n0,1,2\n1,2,3\n", "invalid_log", "line 2: no header");
	expect_bad("empty.csv", "", "invalid_log", "empty");
	expect_bad("comments.csv", "# only\n#comments\n\n", "invalid_log", "empty");
	expect_bad("headeronly.csv", "time,ax1\n", "invalid_log", "no data rows");
	expect_bad("dup.csv", "time,ax1,AX1\n0,1,2\n", "invalid_log",
		   "column 3: the name \"AX1\" "
		   "repeats column 2");
	expect_bad("emptyname.csv", "time,,ax2\n0,1,2\n", "invalid_log",
		   "line 1, column 2: empty "
		   "column name");
	{
		/* A NUL byte inside a number. */
		char path[256];
		snprintf(path, sizeof path, "%s/nul.csv", dir);
		FILE *f = fopen(path, "wb");
		fwrite("time,ax1\n0,1\0"
		       "5\n",
		       1, 15, f);
		fclose(f);
		char *js = NULL;
		api_error err;
		memset(&err, 0, sizeof err);
		int rc = api_log_inspect(path, &js, &err);
		CHECK(rc == -1 && strstr(err.message, "line 2, column 2 (ax1): \"1?5\""),
		      "a NUL byte in a number is refused (%s)", err.message);
	}
	check_las();
	check_stream();
	check_numbers();
	check_numbers_columns();
	check_kind();
	check_head();
	check_long_lines();
	remove_dir();
	return check_done();
}
