# mk/bench.mk — the benchmark tools and targets (issue 6; docs/BENCHMARKS.md).
#   make bench          the full sweep (./tests/bench/run.sh, from the main Makefile): ~75 min,
#                       plus ~35 min for the real-geometry section (scenes/bench-real)
#   make bench-quick    a short sweep (~5 min) that exercises every part; results in
#                       tests/bench/results/quick/, never touches docs/BENCHMARKS.md
#   make references     regenerates tests/bench/ref/ (long: see docs/BENCHMARKS.md)
# Bench-only packages (nanoflann for the k-NN comparison, gnuplot for the plots) are installed
# by tests/bench/run.sh itself through deploy/install-deps.sh's PHOTON_EXTRA_PKGS.
# Tools: exr_average (averages renders into a reference), bench_curve (a render's error-vs-time
# curve against a reference), bench_kdtree (photon-map build and query rates), bench_knn (our
# k-NN against brute force and nanoflann; C++ side in knn_nanoflann.cpp), exr_compare (a render
# against its reference per layer, emitters masked: the real-geometry section).

BENCH_TOOLS := $(B)/bench/exr_average $(B)/bench/bench_curve $(B)/bench/bench_kdtree $(B)/bench/exr_compare
BENCH_KNN   := $(B)/bench/bench_knn

$(B)/bench/%: tests/bench/%.c $(B)/libpmproto.a $(B)/libpmcore.a
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -o $@ $< $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS)

$(B)/bench/knn_nanoflann.o: tests/bench/knn_nanoflann.cpp
	@mkdir -p $(dir $@)
	$(CXX) $(ALL_CXXFLAGS) -c $< -o $@

$(BENCH_KNN): tests/bench/bench_knn.c $(B)/bench/knn_nanoflann.o $(B)/libpmcore.a
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -o $@ $< $(B)/bench/knn_nanoflann.o $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS)

# exr_average, bench_curve, bench_kdtree and exr_compare need nothing beyond the base packages: built by `all`.
all: $(BENCH_TOOLS)

.PHONY: bench-tools bench-quick references
bench-tools: $(BENCH_TOOLS) $(BENCH_KNN) bin/photon

bench-quick: deps
	@$(MAKE) --no-print-directory all
	./tests/bench/run.sh --quick

references: deps
	@$(MAKE) --no-print-directory all
	./tests/bench/references.sh
