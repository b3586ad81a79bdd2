# mk/fuzz.mk — `make fuzz`: libFuzzer (clang) targets for the scene/job JSON parser and validator
# (tests/fuzz/fuzz_scene.c), the HTTP request path from body to job (fuzz_request.c: server/spec.c),
# the image reader of `photon diff` (fuzz_image.c: pm_image_read), the pbrt importer's tokenizer,
# parser and converter (fuzz_pbrt.c) and the photon-map file reader (fuzz_maps.c:
# pm_photon_maps_decode) and the scene-bundle reader (fuzz_bundle.c: server/bundle.c, libarchive).
# Everything is built with
# clang, ASan+UBSan and coverage into build-fuzz/ (the normal build is untouched). First every
# kept regression input (tests/fuzz/regressions/TARGET/) is run once, then each target fuzzes for
# FUZZ_SECONDS (default 30; .ci/run uses 60) from its seed corpus (tests/fuzz/corpus/TARGET/).
# New crashes land in build-fuzz/artifacts/ and fail the run.

FUZZ_DIR     := build-fuzz
FUZZ_SECONDS ?= 30
FUZZ_SAN     := -fsanitize=address,undefined -fno-sanitize=vptr -fno-sanitize-recover=undefined -fno-omit-frame-pointer
FUZZ_TARGETS := fuzz_scene fuzz_request fuzz_image fuzz_pbrt fuzz_maps fuzz_bundle
FUZZ_SRV_OBJ := $(B)/server/spec.o $(B)/server/catalog.o $(B)/server/log.o $(B)/server/fsutil.o

.PHONY: fuzz fuzz-build fuzz-bins fuzz-regress
fuzz-build:
	@$(MAKE) --no-print-directory B=$(FUZZ_DIR) CC=clang CXX=clang++ OPT=-O1 \
	    EXTRA_CFLAGS="$(FUZZ_SAN) -fsanitize=fuzzer-no-link" EXTRA_LDFLAGS="$(FUZZ_SAN)" fuzz-bins

# Only meaningful inside the sub-make above (B=build-fuzz, CC=clang).
fuzz-bins: $(FUZZ_TARGETS:%=$(B)/fuzz/%)

$(B)/fuzz/fuzz_scene $(B)/fuzz/fuzz_image $(B)/fuzz/fuzz_pbrt $(B)/fuzz/fuzz_maps: $(B)/fuzz/%: tests/fuzz/%.c $(B)/libpmproto.a $(B)/libpmcore.a
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -fsanitize=fuzzer -o $@ $< $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS)
$(B)/fuzz/fuzz_request: tests/fuzz/fuzz_request.c $(FUZZ_SRV_OBJ) $(B)/libpmproto.a $(B)/libpmcore.a
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -Iserver -fsanitize=fuzzer -o $@ $< $(FUZZ_SRV_OBJ) $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS)

$(B)/fuzz/fuzz_bundle: tests/fuzz/fuzz_bundle.c $(B)/server/bundle.o $(B)/libpmproto.a $(B)/libpmcore.a
	@mkdir -p $(dir $@)
	$(CC) $(ALL_CFLAGS) -Iserver -fsanitize=fuzzer -o $@ $< $(B)/server/bundle.o $(B)/libpmproto.a $(B)/libpmcore.a $(LIBS)

fuzz-regress: fuzz-build
	@./tests/fuzz/run.sh --regress $(FUZZ_DIR)

fuzz: deps
	@$(MAKE) --no-print-directory fuzz-build
	@./tests/fuzz/run.sh --regress $(FUZZ_DIR)
	@./tests/fuzz/run.sh --fuzz $(FUZZ_DIR) $(FUZZ_SECONDS)
