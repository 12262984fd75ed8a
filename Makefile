# drilldyn: plain GNU Makefile. `make` builds build/drilldyn; `make test` installs what is
# missing, builds and runs every test; `make bench`; `make SANITIZE=address,undefined test`.
# sanitizer objects never mix with plain ones
BUILD    ?= build$(if $(SANITIZE),-san)
CC       ?= cc
PKGS     := libmicrohttpd jansson sqlite3 fftw3 nettle lapacke openblas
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
PKG_CFLAGS = $(shell pkg-config --cflags $(PKGS) 2>/dev/null)
PKG_LIBS   = $(shell pkg-config --libs $(PKGS) 2>/dev/null)
ENGINE_LIBS = $(shell pkg-config --libs lapacke openblas fftw3 2>/dev/null) -lm
API_LIBS    = $(shell pkg-config --libs jansson nettle 2>/dev/null)
SERVER_LIBS = $(shell pkg-config --libs libmicrohttpd sqlite3 2>/dev/null) -lpthread

ENGINE_SRC := $(wildcard engine/*.c)
API_SRC    := $(wildcard api/*.c)
SERVER_SRC := $(filter-out server/main.c,$(wildcard server/*.c))
ENGINE_OBJ := $(ENGINE_SRC:%.c=$(BUILD)/%.o)
API_OBJ    := $(API_SRC:%.c=$(BUILD)/%.o)
SERVER_OBJ := $(SERVER_SRC:%.c=$(BUILD)/%.o)

ENGINE_TESTS := $(patsubst tests/engine/%.c,$(BUILD)/tests/engine/%,$(wildcard tests/engine/test_*.c))
API_TESTS    := $(patsubst tests/api/%.c,$(BUILD)/tests/api/%,$(wildcard tests/api/test_*.c))
BENCHES      := $(patsubst bench/%.c,$(BUILD)/bench/%,$(wildcard bench/*.c))

.PHONY: all deps run test check-layering bench clean format fuzz proptest
all: $(BUILD)/drilldyn $(BUILD)/drilldyn-submit

deps:
	@sh mk/deps.sh
	@sh mk/deps-web.sh

$(BUILD)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -iquote engine -iquote api -iquote server -MMD -MP -c $< -o $@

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
$(BUILD)/tests/api/%: tests/api/%.c $(BUILD)/libapi.a $(BUILD)/libengine.a tests/check.h
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -iquote engine -iquote api -iquote tests -o $@ $< $(BUILD)/libapi.a $(BUILD)/libengine.a $(LDFLAGS) $(API_LIBS) $(ENGINE_LIBS)
$(BUILD)/bench/%: bench/%.c $(BUILD)/libapi.a $(BUILD)/libengine.a
	@mkdir -p $(dir $@)
	$(CC) $(CFLAGS) $(PKG_CFLAGS) -iquote engine -iquote api -iquote tests -o $@ $< $(BUILD)/libapi.a $(BUILD)/libengine.a $(LDFLAGS) $(API_LIBS) $(ENGINE_LIBS)

# engine/ sees no HTTP, JSON or SQLite; api/ sees no HTTP or SQLite (DESIGN 2).
check-layering:
	@if grep -nE '#include *[<"](microhttpd|jansson|sqlite3)' engine/*.[ch]; then \
	  echo "layering: engine/ must not include microhttpd, jansson or sqlite3"; exit 1; fi
	@if grep -nE '#include *[<"](microhttpd|sqlite3)' api/*.[ch]; then \
	  echo "layering: api/ must not include microhttpd or sqlite3"; exit 1; fi
	@echo "layering ok"

test: deps
	@$(MAKE) --no-print-directory all-tests
	@SANITIZE="$(SANITIZE)" sh tests/run.sh $(BUILD)

all-tests: check-layering $(BUILD)/drilldyn $(BUILD)/drilldyn-submit $(ENGINE_TESTS) $(API_TESTS)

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
