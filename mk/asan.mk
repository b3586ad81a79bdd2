# mk/asan.mk — `make test-asan`: the whole tree built with AddressSanitizer + UndefinedBehavior-
# Sanitizer (and LeakSanitizer, part of ASan) into build-asan/ and bin-asan/, so the normal
# build/ and bin/ are untouched; then the unit tests and the integration suites run against the
# sanitized binaries (PHOTOND=bin-asan/photond, PHOTON=bin-asan/photon). Any sanitizer report
# fails the run (halt_on_error, -fno-sanitize-recover). Suppressions for leaks inside uninstrumented
# system libraries live in tests/asan/lsan.supp.

ASAN_DIR    := build-asan
ASAN_BIN    := bin-asan
ASAN_SAN    := -fsanitize=address,undefined -fno-sanitize-recover=undefined -fno-omit-frame-pointer
ASAN_ENV    := ASAN_OPTIONS=detect_leaks=1:halt_on_error=1:abort_on_error=0:detect_stack_use_after_return=0:strict_string_checks=1:check_initialization_order=1 \
               UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
               LSAN_OPTIONS=suppressions=$(CURDIR)/tests/asan/lsan.supp:print_suppressions=0

.PHONY: test-asan asan-build asan-bins
asan-build:
	@$(MAKE) --no-print-directory B=$(ASAN_DIR) OPT=-O1 EXTRA_CFLAGS="$(ASAN_SAN)" EXTRA_LDFLAGS="$(ASAN_SAN)" asan-bins

# Only meaningful inside the sub-make above (B=build-asan): every object and library below then
# lives in build-asan/.
asan-bins: $(ASAN_BIN)/photon $(ASAN_BIN)/photond $(UNIT_BIN)

$(ASAN_BIN)/photon: $(CLI_OBJ) $(B)/libpmproto.a $(B)/libpmcore.a
	@mkdir -p $(ASAN_BIN)
	$(CC) $(ALL_CFLAGS) -o $@ $(CLI_OBJ) $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS)
$(ASAN_BIN)/photond: $(SRV_OBJ) $(B)/libpmproto.a $(B)/libpmcore.a
	@mkdir -p $(ASAN_BIN)
	$(CC) $(ALL_CFLAGS) -o $@ $(SRV_OBJ) $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS)

test-asan: deps
	@$(MAKE) --no-print-directory all
	@$(MAKE) --no-print-directory asan-build
	@echo "== unit tests (ASan+UBSan)"
	@$(ASAN_ENV) ./tests/run-unit.sh $(UNIT_SRC:tests/unit/%.c=$(ASAN_DIR)/tests/%)
	@echo "== integration tests (ASan+UBSan)"
	@$(ASAN_ENV) PHOTOND=$(CURDIR)/$(ASAN_BIN)/photond PHOTON=$(CURDIR)/$(ASAN_BIN)/photon PHOTON_SANITIZED=1 \
	    PM_STRESS=$(CURDIR)/$(ASAN_DIR)/stress/pm_stress ./tests/run-integration.sh
	@echo "== 200 jobs through the sanitized daemon, then SIGTERM: LeakSanitizer must report nothing"
	@$(ASAN_ENV) python3 tests/stress/faults.py --only soak --photond $(CURDIR)/$(ASAN_BIN)/photond --asan-log
