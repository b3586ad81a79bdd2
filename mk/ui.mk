# mk/ui.mk — `make test-ui`: end-to-end tests of the web dashboard (web/) in headless Chromium
# (tests/ui/run.mjs). Installs what it needs: Debian's chromium (and Debian's node/npm only if
# there is no node) through deploy/install-deps.sh, and playwright-core from npm into
# tests/ui/node_modules with `npm ci` from the committed package-lock.json. No browser is ever
# downloaded (playwright-core drives /usr/bin/chromium). Screenshots: tests/ui/artifacts/.
.PHONY: test-ui ui-deps

UI_DIR := tests/ui

ui-deps:
	@pkgs=chromium; command -v node >/dev/null 2>&1 && command -v npm >/dev/null 2>&1 || pkgs="$$pkgs nodejs npm"; \
	    PHOTON_EXTRA_PKGS="$$pkgs" ./deploy/install-deps.sh
	@if ! cmp -s $(UI_DIR)/package-lock.json $(UI_DIR)/node_modules/.photond-lock; then \
	    echo "test-ui: npm ci in $(UI_DIR)"; \
	    cd $(UI_DIR) && PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 npm ci --no-audit --no-fund --loglevel=error && \
	    cp package-lock.json node_modules/.photond-lock; \
	fi

test-ui: ui-deps
	@$(MAKE) --no-print-directory bin/photond
	@PLAYWRIGHT_SKIP_BROWSER_DOWNLOAD=1 node $(UI_DIR)/run.mjs
