# farm.mk — `make test-farm`: the render farm for real on this machine (run as root): installs
# nginx, slurm-wlm and munge through deploy/install-deps.sh, builds, then tests/farm/run.sh runs
# tests/integration/test_farm.sh (tiles merged across three daemons; also in `make test`),
# tests/farm/test_nginx.sh (three daemons behind nginx: cache affinity, routing by job id, a
# node killed), tests/farm/test_maps_farm.sh (photon maps from another node: --peers through
# nginx and directly, a lying peer rejected, a shared --cache-dir), tests/farm/test_slurm.sh (a frame as a job array and a merge job on a one-node
# Slurm cluster) and tests/farm/test_install.sh (`make install`, the systemd unit).
.PHONY: test-farm farm-deps

FARM_PKGS := nginx slurm-wlm munge

farm-deps:
	@PHOTON_EXTRA_PKGS="$(FARM_PKGS)" ./deploy/install-deps.sh

test-farm: farm-deps
	@$(MAKE) --no-print-directory bin/photon bin/photond
	@./tests/farm/run.sh
