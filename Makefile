# drilldyn: plain GNU Makefile. `make` builds build/drilldyn; `make test` installs what is
# missing, builds and runs every test; `make bench`; `make SANITIZE=address,undefined test`.
# sanitizer objects never mix with plain ones
BUILD    ?= build$(if $(SANITIZE),-san)
CC       ?= cc
PKGS     := libmicrohttpd jansson sqlite3 fftw3 nettle lapacke openblas gnutls
WARN     := -Wall -Wextra -Wshadow -Wstrict-prototypes -Wmissing-prototypes -Wformat=2 \
            -Wno-unused-parameter
ifdef CI
WARN     += -Werror
endif
OPT      ?= -O2 -g
CFLAGS   += -std=c11 -D_GNU_SOURCE $(OPT) $(WARN) -fno-strict-aliasing -pthread
ifdef SANITIZE
CFLAGS   += -fsanitize=$(SANITIZE) -fno-omit-frame-pointer -O1
LDFLAGS  += -fsanitize=$(SANITIZE)
endif
# PostgreSQL (the shared store, server/store_pg.c) when libpq-dev is installed; without it
# the build has the embedded store only and the PostgreSQL tests say loudly that they skip.
HAVE_LIBPQ := $(shell pkg-config --exists libpq 2>/dev/null && echo 1)
ifeq ($(HAVE_LIBPQ),1)
PKGS     += libpq
CFLAGS   += -DSTORE_HAVE_PG
endif
PKG_CFLAGS = $(shell pkg-config --cflags $(PKGS) 2>/dev/null)
PKG_LIBS   = $(shell pkg-config --libs $(PKGS) 2>/dev/null)
ENGINE_LIBS = $(shell pkg-config --libs lapacke openblas fftw3 2>/dev/null) -lm
API_LIBS    = $(shell pkg-config --libs jansson nettle 2>/dev/null)
SERVER_LIBS = $(shell pkg-config --libs libmicrohttpd sqlite3 gnutls $(if $(HAVE_LIBPQ),libpq) 2>/dev/null) -lpthread

ENGINE_SRC := $(wildcard engine/*.c)
API_SRC    := $(wildcard api/*.c)
SERVER_SRC := $(filter-out server/main.c,$(wildcard server/*.c))
ENGINE_OBJ := $(ENGINE_SRC:%.c=$(BUILD)/%.o)
API_OBJ    := $(API_SRC:%.c=$(BUILD)/%.o)
SERVER_OBJ := $(SERVER_SRC:%.c=$(BUILD)/%.o)

ENGINE_TESTS := $(patsubst tests/engine/%.c,$(BUILD)/tests/engine/%,$(wildcard tests/engine/test_*.c))
API_TESTS    := $(patsubst tests/api/%.c,$(BUILD)/tests/api/%,$(wildcard tests/api/test_*.c))
STORE_TESTS  := $(BUILD)/tests/store/test_store
BENCHES      := $(patsubst bench/%.c,$(BUILD)/bench/%,$(wildcard bench/*.c))

VENDOR := static/vendor/uPlot.iife.min.js static/vendor/uPlot.min.css
.PHONY: all deps run test check-layering check-funclen bench clean format fuzz install test-programs proptest
all: $(BUILD)/drilldyn $(BUILD)/drilldyn-submit $(VENDOR)

# The dashboard's charting library: the pinned uPlot of package-lock.json, copied into
# static/vendor/ where the server serves it (server/static.c). A plain `make` makes them,
# running `npm ci` only when node_modules lacks them (`make deps` installs npm itself).
static/vendor/%: node_modules/uplot/dist/%
	@mkdir -p static/vendor
	cp $< $@
node_modules/uplot/dist/%: | node_modules/uplot/package.json ;
.PRECIOUS: node_modules/uplot/dist/%
node_modules/uplot/package.json:
	@command -v npm >/dev/null 2>&1 || { echo "make: npm is missing: run 'make deps' (Debian: apt-get install npm)"; exit 1; }
	npm ci --no-audit --no-fund --ignore-scripts --prefer-offline --loglevel=error

# make install [PREFIX=/usr/local] [DESTDIR=]: binaries in PREFIX/bin, the dashboard with
# its vendored uPlot in PREFIX/share/drilldyn/static (the server looks there next to its
# binary, server/main.c), the README in PREFIX/share/doc/drilldyn, the systemd units in
# SYSTEMDDIR and the configuration in SYSCONFDIR/drilldyn (never over an edited one), all
# with PREFIX written into the paths they name.
PREFIX     ?= /usr/local
SYSCONFDIR ?= /etc
SYSTEMDDIR ?= /etc/systemd/system
STATIC_FILES := static/index.html static/app.js static/style.css
STATIC_MODULES := $(wildcard static/js/*.js)
UNITS := deploy/drilldyn.service deploy/drilldyn-backup.service deploy/drilldyn-backup.timer
install: all
	install -d $(DESTDIR)$(PREFIX)/bin $(DESTDIR)$(PREFIX)/share/drilldyn/static/vendor \
	  $(DESTDIR)$(PREFIX)/share/drilldyn/static/js \
	  $(DESTDIR)$(PREFIX)/share/doc/drilldyn $(DESTDIR)$(SYSTEMDDIR) $(DESTDIR)$(SYSCONFDIR)/drilldyn
	install -m 755 $(BUILD)/drilldyn $(BUILD)/drilldyn-submit $(DESTDIR)$(PREFIX)/bin/
	install -m 644 $(STATIC_FILES) $(DESTDIR)$(PREFIX)/share/drilldyn/static/
	install -m 644 $(VENDOR) $(DESTDIR)$(PREFIX)/share/drilldyn/static/vendor/
	install -m 644 $(STATIC_MODULES) $(DESTDIR)$(PREFIX)/share/drilldyn/static/js/
	install -m 644 README.md deploy/drilldyn.conf.example deploy/nginx.conf.example $(DESTDIR)$(PREFIX)/share/doc/drilldyn/
	for u in $(UNITS); do sed -e 's|/usr/local|$(PREFIX)|g' -e 's|/etc/drilldyn|$(SYSCONFDIR)/drilldyn|g' $$u \
	  >$(DESTDIR)$(SYSTEMDDIR)/$$(basename $$u) && chmod 644 $(DESTDIR)$(SYSTEMDDIR)/$$(basename $$u) || exit 1; done
	@c=$(DESTDIR)$(SYSCONFDIR)/drilldyn/drilldyn.conf; if [ -e $$c ]; then echo "install: keeping $$c"; else \
	  sed 's|^static = .*|static = $(PREFIX)/share/drilldyn/static|' deploy/drilldyn.conf.example >$$c && chmod 644 $$c; fi

deps:
	@sh mk/deps.sh
	@sh mk/deps-web.sh

# Each layer's include path holds only itself and the layers below it (DESIGN 2), so an
# include that climbs a layer does not compile; `make check-layering` checks every include.
$(BUILD)/engine/%.o: LAYER_INC := -iquote engine
$(BUILD)/api/%.o:    LAYER_INC := -iquote engine -iquote api
$(BUILD)/server/%.o: LAYER_INC := -iquote engine -iquote api -iquote server
$(BUILD)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(PKG_CFLAGS) $(LAYER_INC) -MMD -MP -c $< -o $@

$(BUILD)/libengine.a: $(ENGINE_OBJ)
	@rm -f $@; ar rcs $@ $^
$(BUILD)/libapi.a: $(API_OBJ)
	@rm -f $@; ar rcs $@ $^
$(BUILD)/libserver.a: $(SERVER_OBJ)
	@rm -f $@; ar rcs $@ $^

$(BUILD)/drilldyn: $(BUILD)/server/main.o $(BUILD)/libserver.a $(BUILD)/libapi.a $(BUILD)/libengine.a
	$(CC) $(CFLAGS) -o $@ $^ $(LDFLAGS) $(SERVER_LIBS) $(API_LIBS) $(ENGINE_LIBS)

# the field engineers' command-line client: plain sockets and jansson
$(BUILD)/drilldyn-submit: client/submit.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(shell pkg-config --cflags jansson) -o $@ $< $(LDFLAGS) $(shell pkg-config --libs jansson)

$(BUILD)/tests/engine/%: tests/engine/%.c $(BUILD)/libengine.a tests/check.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -iquote engine -iquote tests -o $@ $< $(BUILD)/libengine.a $(LDFLAGS) $(ENGINE_LIBS)
# the thesis cases (tests/cases) by absolute path, so a test finds them from any directory
TEST_CASES_DEF = -DDRILLDYN_TEST_CASES='"$(abspath tests/cases)"'
$(BUILD)/tests/api/%: tests/api/%.c $(BUILD)/libapi.a $(BUILD)/libengine.a tests/check.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(PKG_CFLAGS) $(TEST_CASES_DEF) -iquote engine -iquote api -iquote tests -o $@ $< $(BUILD)/libapi.a $(BUILD)/libengine.a $(LDFLAGS) $(API_LIBS) $(ENGINE_LIBS)
# the store conformance suite links the server library: both backends behind store.h
$(BUILD)/tests/store/%: tests/store/%.c $(BUILD)/libserver.a $(BUILD)/libapi.a $(BUILD)/libengine.a tests/check.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -iquote server -iquote engine -iquote api -iquote tests -o $@ $< $(BUILD)/libserver.a $(BUILD)/libapi.a $(BUILD)/libengine.a $(LDFLAGS) $(SERVER_LIBS) $(API_LIBS) $(ENGINE_LIBS)
$(BUILD)/bench/bench_store: bench/bench_store.c $(BUILD)/libserver.a $(BUILD)/libapi.a $(BUILD)/libengine.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -iquote server -iquote engine -iquote api -o $@ $< $(BUILD)/libserver.a $(BUILD)/libapi.a $(BUILD)/libengine.a $(LDFLAGS) $(SERVER_LIBS) $(API_LIBS) $(ENGINE_LIBS)
$(BUILD)/bench/%: bench/%.c $(BUILD)/libapi.a $(BUILD)/libengine.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -iquote engine -iquote api -iquote tests -o $@ $< $(BUILD)/libapi.a $(BUILD)/libengine.a $(LDFLAGS) $(API_LIBS) $(ENGINE_LIBS)

# Every #include of every file against the layers (mk/layering.sh says what each may use).
check-layering:
	@sh mk/layering.sh

# No function over 120 lines in engine/, api/, server/ unless its comment says why it is one
# piece (mk/funclen.sh lists them; `sh mk/funclen.sh` alone prints without failing).
check-funclen:
	@sh mk/funclen.sh --check

test: deps
	@$(MAKE) --no-print-directory all-tests
	@SANITIZE="$(SANITIZE)" sh tests/run.sh $(BUILD)

# The independent OpenAPI 3.1 validator of tests/http/test_openapi.py: a devDependency pinned
# in package-lock.json, installed by the same `npm ci` as uPlot when node_modules lacks it.
OPENAPI_VALIDATOR := node_modules/@seriousme/openapi-schema-validator/package.json
all-tests: check-layering check-funclen all $(ENGINE_TESTS) $(API_TESTS) $(STORE_TESTS) $(OPENAPI_VALIDATOR)
$(OPENAPI_VALIDATOR):
	@command -v npm >/dev/null 2>&1 || { echo "make: npm is missing: run 'make deps' (Debian: apt-get install npm)"; exit 1; }
	npm ci --no-audit --no-fund --ignore-scripts --prefer-offline --loglevel=error
# the engine and api test programs alone (tests/http/test_clean_clone.py builds them in a copy)
test-programs: $(ENGINE_TESTS) $(API_TESTS)

run: deps
	@$(MAKE) --no-print-directory all
	mkdir -p var
	exec $(BUILD)/drilldyn --listen 127.0.0.1:8080 --data ./var

# The property tests (tests/engine/test_prop_*) on many more seeded strings than make test's.
PROPTEST_SEEDS ?= 5000
proptest: deps
	@$(MAKE) --no-print-directory $(BUILD)/tests/engine/test_prop_bar $(BUILD)/tests/engine/test_prop_lateral
	PROPTEST_SEEDS=$(PROPTEST_SEEDS) $(BUILD)/tests/engine/test_prop_bar
	PROPTEST_SEEDS=$(PROPTEST_SEEDS) $(BUILD)/tests/engine/test_prop_lateral

bench: deps
	@$(MAKE) --no-print-directory OPT="-O2 -g -DNDEBUG" $(BUILD)/drilldyn $(BENCHES)
	@sh bench/run.sh $(BUILD)

format:
	clang-format -i engine/*.[ch] api/*.[ch] server/*.[ch] client/*.c tests/*.h tests/*/*.c

# libFuzzer targets for the request and log parsers (tests/fuzz); make test runs each for
# 20 s, this runs them for FUZZ_SECONDS each.
FUZZ_SECONDS ?= 600
fuzz: deps
	@sh tests/fuzz/run.sh $(BUILD) $(FUZZ_SECONDS)

clean:
	rm -rf build build-*

-include $(ENGINE_OBJ:.o=.d) $(API_OBJ:.o=.d) $(SERVER_OBJ:.o=.d) $(BUILD)/server/main.d
