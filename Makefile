# photond — build, test and run. `make run` and `make test` install missing Debian packages
# first (deploy/install-deps.sh), so a fresh Debian machine needs nothing else.

CC      ?= cc
CXX     ?= c++
OPT     ?= -O2
CFLAGS  ?= $(OPT) -g
CXXFLAGS ?= $(OPT) -g
PKGS    := OpenEXR OpenImageIO jansson libmicrohttpd assimp libcurl nettle libarchive
PKG_CFLAGS = $(shell pkg-config --cflags $(PKGS) 2>/dev/null)
PKG_LIBS   = $(shell pkg-config --libs $(PKGS) 2>/dev/null)
WARN    := -Wall -Wextra -Wno-unused-parameter
ALL_CFLAGS = -std=c11 -D_GNU_SOURCE $(WARN) -pthread -MMD -MP -Icore -Iproto $(PKG_CFLAGS) $(CFLAGS) $(EXTRA_CFLAGS)
ALL_CXXFLAGS = -std=c++17 $(WARN) -pthread -MMD -MP -Icore $(PKG_CFLAGS) $(CXXFLAGS) $(EXTRA_CFLAGS)
LIBS    = $(PKG_LIBS) -lembree3 -lOpenEXRCore -lstdc++ -lm -pthread $(EXTRA_LDFLAGS)
B       := build

CORE_SRC  := $(sort $(wildcard core/*.c core/*/*.c))
CORE_CXX  := $(sort $(wildcard core/*/*.cpp))
PROTO_SRC := $(sort $(wildcard proto/*.c))
CLI_SRC   := $(sort $(wildcard clients/*.c))
SRV_SRC   := $(sort $(wildcard server/*.c))
UNIT_SRC  := $(sort $(wildcard tests/unit/test_*.c))

CORE_OBJ  := $(CORE_SRC:%.c=$(B)/%.o) $(CORE_CXX:%.cpp=$(B)/%.o)
PROTO_OBJ := $(PROTO_SRC:%.c=$(B)/%.o)
CLI_OBJ   := $(CLI_SRC:%.c=$(B)/%.o)
SRV_OBJ   := $(SRV_SRC:%.c=$(B)/%.o)
UNIT_BIN  := $(UNIT_SRC:tests/unit/%.c=$(B)/tests/%)

BINS := bin/photon $(if $(SRV_SRC),bin/photond)

.PHONY: all deps test unit integration run clean bench help regen
all: $(BINS) $(UNIT_BIN)

deps:
	@./deploy/install-deps.sh

$(B)/%.o: %.c
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -c $< -o $@
$(B)/%.o: %.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(ALL_CXXFLAGS) -c $< -o $@

$(B)/libpmcore.a: $(CORE_OBJ)
	@rm -f $@; ar rcs $@ $^
$(B)/libpmproto.a: $(PROTO_OBJ)
	@rm -f $@; ar rcs $@ $^

bin/photon: $(CLI_OBJ) $(B)/libpmproto.a $(B)/libpmcore.a
	@mkdir -p bin
	$(CC) $(ALL_CFLAGS) -o $@ $(CLI_OBJ) $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS)
bin/photond: $(SRV_OBJ) $(B)/libpmproto.a $(B)/libpmcore.a
	@mkdir -p bin
	$(CC) $(ALL_CFLAGS) -o $@ $(SRV_OBJ) $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS)

$(B)/tests/%: tests/unit/%.c $(B)/libpmproto.a $(B)/libpmcore.a
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -Itests/unit -o $@ $< $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS) -lcmocka

# Every test: unit tests (cmocka), then the scripted integration suites in tests/integration.
test: deps
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory unit integration

unit: $(UNIT_BIN)
	@./tests/run-unit.sh $(UNIT_BIN)

integration: $(BINS)
	@./tests/run-integration.sh

run: deps
	@$(MAKE) --no-print-directory all
	./bin/photond --listen 127.0.0.1 --port 8080 --scenes scenes

bench: deps
	@$(MAKE) --no-print-directory all
	./tests/bench/run.sh

clean:
	rm -rf $(B) bin

help:
	@echo "make run | make test | make bench | make clean"

# Further suites and targets (sanitizers, fuzzing, farm, UI, install...) live in mk/*.mk, one
# file per concern.
-include $(sort $(wildcard mk/*.mk))

-include $(CORE_OBJ:.o=.d) $(PROTO_OBJ:.o=.d) $(CLI_OBJ:.o=.d) $(SRV_OBJ:.o=.d) $(UNIT_BIN:=.d)

# Regenerate the files derived from the parameter tables (the unit tests check they are fresh).
regen: bin/photon
	./bin/photon schema > proto/scene.schema.json
	./bin/photon docs > build/scene-docs.md
	awk 'BEGIN{skip=0} /<!-- BEGIN GENERATED -->/{print; while ((getline l < "build/scene-docs.md") > 0) print l; skip=1; next} /<!-- END GENERATED -->/{skip=0} !skip{print}' proto/scene.md > build/scene.md && mv build/scene.md proto/scene.md
