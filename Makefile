# heatplan: the commands of the README.
#   make test   the whole test suite (Rust tests, then the wasm32 library build by wasm-pack
#               with the node tests of its API and the browser test)
#   make demo   build the wasm and serve the page on localhost
#   make eval   the paper's protocol with the exact field
#   make train  the shipped network's whole training recipe (scripts/train-heat.sh; resumable)
#   make pack   the npm package: target/npm/heatplan-<version>.tgz (prints its size)
#   make site   the page as a self-contained static folder for any host: target/site/

.PHONY: test test-rust test-wasm build eval bench train

# Every check, each step timed (scripts/timed.sh; the times are printed at the end and kept in
# target/test-times.txt). The crate is built for the host once, in the release profile with both
# CPU backends (`--features ndarray` adds burn's ndarray backend beside the default Flex one), so
# the backend test compares the two in one run; clippy's check build with `wgpu` added is the
# wgpu build check (no GPU here, so it is compiled, not run; the cuda feature's build downloads an
# LLVM bundle, which this network does not allow, so it is not checked).
test:
	@rm -f target/test-times.txt
	$(MAKE) test-rust test-browser
	@echo "== make test: step times"; cat target/test-times.txt

test-rust:
	scripts/timed.sh fmt cargo fmt --check
	scripts/timed.sh clippy cargo clippy --release --all-targets --features ndarray,wgpu -- -D warnings
	scripts/timed.sh rust-tests cargo test --release --all-targets --features ndarray

# The library alone for the browser, in the dev profile (`make wasm` builds it with wasm-pack).
test-wasm:
	rustup target list --installed | grep -qx wasm32-unknown-unknown || rustup target add wasm32-unknown-unknown
	cargo build --target wasm32-unknown-unknown --lib

build:
	cargo build --release

eval: build
	target/release/heatplan eval --field exact --on-collision reject --robust

bench: build
	target/release/heatplan bench

# The shipped network's recipe: eight runs, about four hours here, into runs/recipe (ignored by git);
# run it again after an interruption and it resumes.
train: build
	HEATPLAN=target/release/heatplan scripts/train-heat.sh

# The page.
PORT ?= 8080

.PHONY: wasm demo test-browser pack site

# Build the page's wasm into www/pkg (installs the rust target and wasm-pack if needed).
wasm:
	scripts/build-web.sh

# Build, then serve www/ on http://127.0.0.1:$(PORT)/
demo: wasm
	node scripts/serve.mjs www $(PORT)

# The npm package (the <heat-planner> element + the wasm): target/npm/heatplan-<version>.tgz,
# assembled in target/npm/heatplan/; prints the tarball's size.
pack: wasm
	scripts/pack.sh

# A self-contained static folder of the page for any static host: target/site/.
site: wasm
	scripts/site.sh

# Node tests of the wasm API's error paths, the page in Debian's chromium (playwright-core), the
# npm tarball installed into a fresh Vite app, and the static folder of `make site`.
# (pack and site run after the setup, which installs node and npm on a fresh machine.)
test-browser:
	scripts/timed.sh setup scripts/setup-web.sh --browser
	scripts/timed.sh wasm scripts/build-web.sh
	scripts/timed.sh pack scripts/pack.sh
	scripts/timed.sh site scripts/site.sh
	cd tests/browser && ../../scripts/timed.sh browser npm test
