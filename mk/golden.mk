# golden.mk — golden-image regression (tests/golden/). `make golden` re-renders every bundled
# scene with every integrator at the suite's fixed settings, reports and maps the differences
# against the current goldens (build/golden/diff/*.png) and replaces them: run it only after an
# intentional change of the renderer's output, and look at the diff maps first. The check itself,
# tests/integration/test_golden.sh, runs with every `make test` (and alone as `make golden-check`).
.PHONY: golden golden-check

golden: bin/photon
	./tests/golden/golden.sh update

golden-check: bin/photon
	bash tests/integration/test_golden.sh
