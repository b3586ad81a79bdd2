# mk/stress.mk — `make stress`: the long robustness suites of issue 9 (docs/ROBUSTNESS.md):
# numerical stability over every case at full size (tests/stress/numeric.py --full), load with
# wrk while a render uses every core, a 1,000-job burst, kill -9 in every phase, an unwritable
# and a full data dir, slow and half-open connections, 64 pollers + 8 preview clients on a
# 2048x2048 render and a 10,000-job retention soak (tests/stress/test_load.sh; the last two alone:
# `make stress-daemon [ONLY=latency]`, tests/stress/daemon_load.py). The fast
# subsets run in `make test` (tests/integration/test_stress_quick.sh, test_hostile.sh).
# Also builds the probe tests/stress/pm_stress.c (in-process renders + pixel checks), which the
# integration suites need, so `make integration` builds it first.

STRESS_TOOL := $(B)/stress/pm_stress

$(STRESS_TOOL): tests/stress/pm_stress.c $(B)/libpmproto.a $(B)/libpmcore.a
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -o $@ $< $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS)

integration: $(STRESS_TOOL)
asan-bins: $(STRESS_TOOL)

.PHONY: stress stress-numeric stress-faults stress-daemon
stress: deps
	@$(MAKE) --no-print-directory all $(STRESS_TOOL)
	@bash tests/stress/test_load.sh

# one part alone: make stress-numeric, make stress-faults [FAULTS=kill9,wrk]
stress-numeric: $(STRESS_TOOL)
	@python3 tests/stress/numeric.py --full --tool $(STRESS_TOOL) --table build/stress/numeric.md
stress-faults: $(BINS) $(STRESS_TOOL)
	@python3 tests/stress/faults.py --full --tool $(STRESS_TOOL) $(if $(FAULTS),--only $(FAULTS)) --table build/stress/faults.md
# the daemon's locks and retention alone (tests/stress/daemon_load.py; ONLY=latency,soak,retention)
stress-daemon: $(BINS)
	@python3 tests/stress/daemon_load.py $(if $(ONLY),--only $(ONLY))
