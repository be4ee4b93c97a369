# heatplan: the commands of the README.
#   make test   the whole test suite (Rust tests, then the wasm32 library build by wasm-pack
#               with the node tests of its API and the browser test)
#   make demo   build the wasm and serve the page on localhost
#   make eval   the paper's protocol with the exact field
#   make train  the shipped network's whole training recipe (scripts/train-heat.sh; resumable)
#   make pack   the npm package: target/npm/heatplan-<version>.tgz (prints its size)
#   make site   the page as a self-contained static folder for any host: target/site/

.PHONY: test test-rust test-wasm build eval bench train

test: test-rust test-browser

# Formatting and lints first (cheap, and they catch what review would); then the same model code
# on burn's ndarray backend: the shipped weights must give the Flex reference fields there too
# (tests/backend.rs); then the build with burn's wgpu GPU backend (checked, not run: no GPU here;
# the cuda feature's build downloads an LLVM bundle, which this network does not allow, so it is
# not checked); last the Rust unit, property and end-to-end tests in the release profile. Last,
# because each cargo test rebuilds target/release/heatplan with its features: so the CLI left
# behind is the default (Flex) build, not the ndarray one (which trains about 20x slower).
test-rust:
	cargo fmt --check
	cargo clippy --release --all-targets -- -D warnings
	cargo test --release --no-default-features --features ndarray --test backend
	cargo check --release --features wgpu --lib --bins
	cargo test --release --all-targets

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

# Seven runs, about 3.5 hours here; run it again after an interruption and it resumes.
train: build
	HEATPLAN=target/release/heatplan scripts/train-heat.sh

# Web demo targets (issue 4). Other targets belong to the lead.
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
test-browser: wasm
	scripts/setup-web.sh --browser
	scripts/pack.sh
	scripts/site.sh
	cd tests/browser && npm test
