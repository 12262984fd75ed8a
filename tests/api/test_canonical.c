/* tests/api/test_canonical.c: the canonical form and cache key (DESIGN 1, 4): unit
 * spellings of one value give one key, any change of value changes it, defaults filled
 * equal defaults written, the canonical text is a self-contained request of its own. */
#include <stdio.h>
#include <stdlib.h>
#include <string.h>

#include "api_int.h"
#include "check.h"

/* A request around one section whose outer diameter, length and extra model/params text
 * vary. */
static int prep(const char *body, api_job_spec *s)
{
	api_error e;
	int rc = api_job_prepare(body, strlen(body), s, &e);
	if (rc != 0)
		printf("# prepare failed: %d %s %s: %s\n", e.http_status, e.code, e.path, e.message);
	return rc;
}

static int same_key(const char *a, const char *b, int want_same, const char *name)
{
	api_job_spec sa, sb;
	int ra = prep(a, &sa), rb = prep(b, &sb);
	int same = ra == 0 && rb == 0 && strcmp(sa.cache_key, sb.cache_key) == 0;
	int same_text = ra == 0 && rb == 0 && strcmp(sa.canonical, sb.canonical) == 0;
	CHECK(ra == 0 && rb == 0 && same == want_same && same_text == same, "%s: %s key", name,
	      want_same ? "same" : "different");
	if (ra == 0)
		api_job_spec_free(&sa);
	if (rb == 0)
		api_job_spec_free(&sb);
	return same;
}

#define REQ(model_extra, section, params)                                                                    \
	"{\"kind\":\"modal.axial\",\"model\":{" model_extra "\"sections\":[" section "]},"                   \
	"\"params\":{" params "}}"
/* the bit fixed axially (any valid end condition would do) */
#define FIX	     "\"bit\":{\"axial\":\"fixed\"},"
#define SEC(len, od) "{\"length\":" len ",\"outer_diameter\":" od ",\"inner_diameter\":\"2.8 in\"}"

/* Independent SHA-256 of text through coreutils' sha256sum. */
static int sha256sum(const char *text, char hex[65])
{
	char tmpl[] = "/tmp/api-canon-XXXXXX";
	int fd = mkstemp(tmpl);
	if (fd < 0)
		return -1;
	FILE *f = fdopen(fd, "w");
	fputs(text, f);
	fclose(f);
	char cmd[128];
	snprintf(cmd, sizeof cmd, "sha256sum %s", tmpl);
	FILE *p = popen(cmd, "r");
	int ok = p && fread(hex, 1, 64, p) == 64;
	if (p)
		pclose(p);
	remove(tmpl);
	hex[64] = '\0';
	return ok ? 0 : -1;
}

int main(void)
{
	const char *base = REQ(FIX, SEC("\"400 m\"", "\"12 in\""), "\"modes\":5");

	same_key(base, REQ(FIX, SEC("\"400 m\"", "\"304.8 mm\""), "\"modes\":5"), 1, "12 in == 304.8 mm");
	same_key(base, REQ(FIX, SEC("400", "0.3048"), "\"modes\":5"), 1, "12 in == 0.3048 (SI number)");
	same_key(base, REQ(FIX, SEC("\"0.4 km\"", "\"1 ft\""), "\"modes\":5"), 1,
		 "400 m == 0.4 km and 12 in == 1 ft");
	same_key(base, REQ(FIX, SEC("\"400 m\"", "\"12in\""), "\"modes\":5"), 1, "12in == 12 in");
	same_key(base, REQ(FIX, SEC("\"400.001 m\"", "\"12 in\""), "\"modes\":5"), 0,
		 "a length 1 mm longer changes the key");
	same_key(base, REQ(FIX, SEC("\"400 m\"", "\"12 in\""), "\"modes\":6"), 0,
		 "one more mode changes the key");
	same_key(base,
		 "{\"kind\":\"modal.torsional\",\"model\":{" FIX
		 "\"top\":{\"torsional\":\"fixed\"},\"sections\":[" SEC(
		     "\"400 m\"", "\"12 in\"") "]},\"params\":{\"modes\":5}}",
		 0, "another kind changes the key");
	/* 12 significant digits: a change in the 13th is the same request, in the 12th not */
	same_key(REQ(FIX, SEC("400.0000000001", "0.3048"), "\"modes\":5"), base, 1,
		 "400.0000000001 m rounds to 400 m (13th digit)");
	same_key(REQ(FIX, SEC("400.000000001", "0.3048"), "\"modes\":5"), base, 0,
		 "400.000000001 m differs (12th digit)");
	/* what does not enter the key */
	same_key(base,
		 "{ \"params\" : {\"modes\":5}, \"label\": \"run 7\",\n \"model\":{" FIX "\"sections\":["
		 "{\"inner_diameter\":\"2.8 in\",\"outer_diameter\":\"12 in\",\"length\":\"400 m\"}]},"
		 " \"kind\":\"modal.axial\"}",
		 1, "key order, white space and label do not enter the key");
	/* defaults filled give the key of defaults written out */
	same_key(REQ(FIX, SEC("\"400 m\"", "\"12 in\""), ""),
		 REQ("\"material\":{\"youngs_modulus\":\"210 GPa\",\"shear_modulus\":\"81 GPa\","
		     "\"density\":\"7850 kg/m3\",\"poisson_ratio\":0.3,\"shear_coefficient\":0.5},"
		     "\"components\":[],\"top\":{\"axial\":\"free\",\"torsional\":{},"
		     "\"lateral\":{\"boundary\":\"free\"}},\"bit\":{\"mass\":\"0 kg\",\"inertia\":0,"
		     "\"axial\":\"fixed\",\"torsional\":{\"stiffness\":0,\"damping\":\"0 N*m*s/rad\"},"
		     "\"lateral\":\"free\"},\"mud\":null,\"damping\":{\"model\":\"none\"},"
		     "\"curvature\":null,",
		     SEC("\"400 m\"", "\"12 in\""),
		     "\"modes\":10,\"max_frequency\":null,\"shape_points\":201"),
		 1, "defaults filled == explicit defaults");
	same_key(REQ(FIX, SEC("\"400 m\"", "\"12 in\""), "\"modes\":5"),
		 REQ(FIX "\"material\":{\"density\":\"7850 kg/m3\"},", SEC("\"400 m\"", "\"12 in\""),
		     "\"modes\":5"),
		 1, "a material field equal to the default");
	same_key(REQ(FIX "\"material\":{\"density\":\"7800 kg/m3\"},", SEC("\"400 m\"", "\"12 in\""),
		     "\"modes\":5"),
		 REQ(FIX,
		     "{\"length\":\"400 m\",\"outer_diameter\":\"12 in\",\"inner_diameter\":"
		     "\"2.8 in\",\"material\":{\"density\":\"7.8 g/cm3\"}}",
		     "\"modes\":5"),
		 1, "the model's material == the same material on the section");
	same_key(base,
		 REQ(FIX "\"material\":{\"density\":\"7800 kg/m3\"},", SEC("\"400 m\"", "\"12 in\""),
		     "\"modes\":5"),
		 0, "another density changes the key");
	same_key(REQ(FIX "\"top\":{\"axial\":{\"stiffness\":\"1e7 N/m\"}},", SEC("\"400 m\"", "\"12 in\""),
		     "\"max_frequency\":\"30 Hz\""),
		 REQ(FIX "\"top\":{\"axial\":{\"stiffness\":\"10 MN/m\",\"mass\":0}},",
		     SEC("\"400 m\"", "\"12 in\""), "\"max_frequency\":\"1800 rpm\""),
		 1, "1e7 N/m == 10 MN/m and 30 Hz == 1800 rpm");
	same_key(REQ(FIX "\"top\":{\"axial\":{\"mass\":-0.0}},", SEC("\"400 m\"", "\"12 in\""), ""),
		 REQ(FIX, SEC("\"400 m\"", "\"12 in\""), ""), 1, "-0 == 0");

	/* the canonical text: a self-contained request, SI numbers, idempotent */
	{
		api_job_spec s, t;
		const char *b = REQ(FIX "\"components\":[{\"type\":\"stabilizer\",\"at\":\"10 ft\","
					"\"stiffness\":\"rigid\"}],",
				    SEC("\"400 m\"", "\"12 in\""), "\"max_frequency\":\"600 rpm\"");
		int rc = prep(b, &s);
		CHECK(rc == 0, "a request with a rigid stabilizer is accepted");
		if (rc == 0) {
			json_t *c = json_loads(s.canonical, JSON_REJECT_DUPLICATES, NULL);
			json_t *sec =
			    json_array_get(json_object_get(json_object_get(c, "model"), "sections"), 0);
			json_t *comp =
			    json_array_get(json_object_get(json_object_get(c, "model"), "components"), 0);
			CHECK(json_real_value(json_object_get(sec, "outer_diameter")) == 0.3048 &&
				  json_real_value(json_object_get(sec, "inner_diameter")) == 0.07112 &&
				  json_real_value(json_object_get(comp, "at")) == 3.048,
			      "canonical numbers are SI, rounded to 12 digits");
			CHECK(strcmp(json_string_value(json_object_get(comp, "stiffness")), "rigid") == 0,
			      "a rigid stabilizer stays \"rigid\"");
			CHECK(json_real_value(
				  json_object_get(json_object_get(c, "params"), "max_frequency")) == 10.0,
			      "600 rpm is 10 Hz in the canonical params");
			CHECK(!strstr(s.canonical, " in\"") && !strstr(s.canonical, " m\"") &&
				  !strstr(s.canonical, "\"label\"") && !strchr(s.canonical, '\n') &&
				  !strstr(s.canonical, ", "),
			      "no unit strings, no label, compact");
			CHECK(strncmp(s.canonical, "{\"kind\":", 8) == 0 &&
				  strstr(s.canonical, "\"model\":{\"bit\":"),
			      "keys are sorted");
			rc = prep(s.canonical, &t);
			CHECK(rc == 0 && strcmp(t.canonical, s.canonical) == 0 &&
				  strcmp(t.cache_key, s.cache_key) == 0,
			      "the canonical request is itself a request with the same canonical form");
			if (rc == 0)
				api_job_spec_free(&t);
			/* key = SHA-256(canonical + "\n" + version), checked with sha256sum */
			size_t n = strlen(s.canonical) + strlen(api_version()) + 2;
			char *text = malloc(n), hex[65];
			snprintf(text, n, "%s\n%s", s.canonical, api_version());
			CHECK(sha256sum(text, hex) == 0 && strcmp(hex, s.cache_key) == 0,
			      "cache key is sha256(canonical \\n version): %s", s.cache_key);
			free(text);
			CHECK(s.cost > 0 && s.cost < API_MAX_JOB_COST_S &&
				  strcmp(s.kind, "modal.axial") == 0 && s.label == NULL,
			      "spec: kind, cost %.3g s, no label", s.cost);
			json_decref(c);
			api_job_spec_free(&s);
		}
	}
	{
		api_job_spec s;
		const char *b = "{\"kind\":\"modal.axial\",\"label\":\"well 7 run 3\",\"model\":{" FIX
				"\"sections\":[" SEC("\"400 m\"", "\"12 in\"") "]}}";
		CHECK(prep(b, &s) == 0 && s.label && strcmp(s.label, "well 7 run 3") == 0,
		      "label kept aside");
		api_job_spec_free(&s);
	}
	CHECK(api_round_sig(0.1 + 0.2) == 0.3 && api_round_sig(1.0 / 3.0) == 0.333333333333 &&
		  api_round_sig(api_round_sig(2.0 / 3.0)) == api_round_sig(2.0 / 3.0),
	      "api_round_sig: 12 digits, idempotent");
	return check_done();
}
