# Web demo targets (issue 4). Other targets belong to the lead.
PORT ?= 8080

.PHONY: wasm demo test-browser

# Build the page's wasm into www/pkg (installs the rust target and wasm-pack if needed).
wasm:
	scripts/build-web.sh

# Build, then serve www/ on http://127.0.0.1:$(PORT)/
demo: wasm
	node scripts/serve.mjs www $(PORT)

# Node tests of the wasm API's error paths, then the page in Debian's chromium (playwright-core).
test-browser: wasm
	scripts/setup-web.sh --browser
	cd tests/browser && npm test
