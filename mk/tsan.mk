# mk/tsan.mk — `make test-tsan`: the daemon built with ThreadSanitizer (-fsanitize=thread) into
# build-tsan/ and bin-tsan/ (the normal build/ and bin/ are untouched), then the daemon
# integration suite tests/integration/test_daemon.sh run against it (PHOTOND=bin-tsan/photond;
# the CLI it compares with is the normal bin/photon), then tests/stress/daemon_load.py --only
# exercise (concurrent polls, long-polls, job lists and previews of a multi-pass render whose
# curve is published after every pass, a cancel, retention sweeps). Every TSan report of every daemon the
# suite starts is written to build-tsan/reports/tsan.PID; any such file fails the run, as does a
# failing check. Suppressions (tests/tsan/tsan.supp) cover only uninstrumented libraries
# (Embree/TBB), each with its reason. First found and fixed this way: the renderer read the
# cancel flag through a volatile cast of the atomic (now atomic loads everywhere).

TSAN_DIR  := build-tsan
TSAN_BIN  := bin-tsan
TSAN_SAN  := -fsanitize=thread -fno-omit-frame-pointer
TSAN_LOGS := $(CURDIR)/$(TSAN_DIR)/reports
# ignore_noninstrumented_modules: memcpy/memcmp interceptors called from libraries that are not
# instrumented (libstdc++ inside Embree's device set-up, TBB's workers) report nothing; every
# access made by photond's own code (all of it instrumented) is still checked.
TSAN_ENV  := TSAN_OPTIONS="suppressions=$(CURDIR)/tests/tsan/tsan.supp:ignore_noninstrumented_modules=1:log_path=$(TSAN_LOGS)/tsan:history_size=4:second_deadlock_stack=1"

.PHONY: test-tsan tsan-build tsan-bins
tsan-build:
	@$(MAKE) --no-print-directory B=$(TSAN_DIR) OPT=-O1 EXTRA_CFLAGS="$(TSAN_SAN)" EXTRA_LDFLAGS="$(TSAN_SAN)" tsan-bins

# Only meaningful inside the sub-make above (B=build-tsan).
tsan-bins: $(TSAN_BIN)/photond

$(TSAN_BIN)/photond: $(SRV_OBJ) $(B)/libpmproto.a $(B)/libpmcore.a
	@mkdir -p $(TSAN_BIN)
	$(CC) $(ALL_CFLAGS) -o $@ $(SRV_OBJ) $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS)

test-tsan: deps
	@$(MAKE) --no-print-directory bin/photon bin/photond
	@$(MAKE) --no-print-directory tsan-build
	@rm -rf $(TSAN_LOGS) && mkdir -p $(TSAN_LOGS)
	@echo "== daemon integration suite against the ThreadSanitizer build"
	@$(TSAN_ENV) PHOTOND=$(CURDIR)/$(TSAN_BIN)/photond PHOTON_SANITIZED=1 bash tests/integration/test_daemon.sh
	@echo "== polls, long-polls, lists and previews of a multi-pass render, a cancel, retention (TSan)"
	@$(TSAN_ENV) PHOTON_SANITIZED=1 python3 tests/stress/daemon_load.py --only exercise --photond $(CURDIR)/$(TSAN_BIN)/photond
	@if ls $(TSAN_LOGS)/tsan.* >/dev/null 2>&1; then \
	    echo "test-tsan: ThreadSanitizer reports:"; cat $(TSAN_LOGS)/tsan.*; exit 1; \
	else echo "test-tsan: no ThreadSanitizer report"; fi
