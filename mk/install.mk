# install.mk — `make install PREFIX=/usr/local [DESTDIR=...]` and `make uninstall`: the binaries,
# the bundled scenes (with their models and textures), the web dashboard (web/, where photond
# finds it: BIN/../share/photond/web), the farm scripts (deploy/nginx, deploy/slurm), the docs and
# the hardened systemd unit (deploy/systemd/photond.service.in with @PREFIX@ filled in) into
# SYSTEMD_UNIT_DIR (default PREFIX/lib/systemd/system, on systemd's search path for /usr/local),
# plus /etc/default/photond when it does not exist yet. Nothing is started or enabled: after
# installing, `systemctl daemon-reload && systemctl enable --now photond`.
.PHONY: install uninstall

PREFIX ?= /usr/local
DESTDIR ?=
SYSTEMD_UNIT_DIR ?= $(PREFIX)/lib/systemd/system
DEFAULTS_DIR ?= /etc/default
PM_SHARE = $(DESTDIR)$(PREFIX)/share/photond
PM_DOC = $(DESTDIR)$(PREFIX)/share/doc/photond

install: bin/photon bin/photond
	install -d $(DESTDIR)$(PREFIX)/bin $(PM_SHARE)/scenes $(PM_SHARE)/deploy/nginx $(PM_SHARE)/deploy/slurm \
	    $(PM_DOC) $(DESTDIR)$(SYSTEMD_UNIT_DIR)
	install -m 0755 bin/photon bin/photond $(DESTDIR)$(PREFIX)/bin/
	cp -R scenes/. $(PM_SHARE)/scenes/
	@if [ -f web/index.html ]; then install -d $(PM_SHARE)/web && cp -R web/. $(PM_SHARE)/web/ && \
	    echo "install: web dashboard -> $(PM_SHARE)/web"; else echo "install: no web/ dashboard to install"; fi
	install -m 0755 deploy/nginx/gen-nginx-conf.sh $(PM_SHARE)/deploy/nginx/
	install -m 0644 deploy/nginx/photond.conf $(PM_SHARE)/deploy/nginx/
	install -m 0755 deploy/slurm/submit-frame.sh deploy/slurm/photon-maps.sbatch deploy/slurm/photon-tile.sbatch deploy/slurm/photon-merge.sbatch \
	    $(PM_SHARE)/deploy/slurm/
	install -m 0644 README.md proto/api.md proto/scene.md $(PM_DOC)/
	install -m 0644 deploy/README.md $(PM_DOC)/deploy.md
	sed 's|@PREFIX@|$(PREFIX)|g' deploy/systemd/photond.service.in >$(DESTDIR)$(SYSTEMD_UNIT_DIR)/photond.service
	chmod 0644 $(DESTDIR)$(SYSTEMD_UNIT_DIR)/photond.service
	@if [ ! -e $(DESTDIR)$(DEFAULTS_DIR)/photond ]; then install -d $(DESTDIR)$(DEFAULTS_DIR) && \
	    install -m 0644 deploy/systemd/photond.default $(DESTDIR)$(DEFAULTS_DIR)/photond; fi
	@echo "install: photond in $(DESTDIR)$(PREFIX); unit $(DESTDIR)$(SYSTEMD_UNIT_DIR)/photond.service"
	@echo "install: then: systemctl daemon-reload && systemctl enable --now photond"

# Leaves /etc/default/photond and the job store (/var/lib/photond) alone.
uninstall:
	rm -f $(DESTDIR)$(PREFIX)/bin/photon $(DESTDIR)$(PREFIX)/bin/photond $(DESTDIR)$(SYSTEMD_UNIT_DIR)/photond.service
	rm -rf $(PM_SHARE) $(PM_DOC)
