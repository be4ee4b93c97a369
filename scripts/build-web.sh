#!/usr/bin/env bash
# Build the page's wasm into www/pkg with wasm-pack (--target web), optimise it with binaryen's
# wasm-opt when it is installed, and print its size (raw and gzipped).
#
# wasm-opt runs on cargo's output, before wasm-bindgen: Debian's binaryen (108) breaks the
# externref table that wasm-bindgen adds, so the optimised module is bound again with the
# wasm-bindgen that wasm-pack installed. The result is smoke-tested in node before it replaces
# wasm-pack's output. WASM_OPT=0 skips the optimisation.
set -euo pipefail
cd "$(dirname "$0")/.."
scripts/setup-web.sh

# simd128: burn's Flex kernels and the solver vectorise; every current browser has it.
target_rustflags="${WEB_RUSTFLAGS:--C target-feature=+simd128}"
# Size (the page's budget is 3 MB with the weights): one codegen unit, fat LTO and opt-level s
# for the dependencies (burn's kernels are most of the code), opt-level 3 for this crate (the
# sampler and the heat solver run every frame). 2.36 MB at opt-level 3 -> 1.74 MB.
export CARGO_PROFILE_RELEASE_LTO="${CARGO_PROFILE_RELEASE_LTO:-fat}"
export CARGO_PROFILE_RELEASE_CODEGEN_UNITS="${CARGO_PROFILE_RELEASE_CODEGEN_UNITS:-1}"
export CARGO_PROFILE_RELEASE_OPT_LEVEL="${CARGO_PROFILE_RELEASE_OPT_LEVEL:-s}"
# Target-only rustflags (not RUSTFLAGS, which would also reach the host tools wasm-pack builds).
export CARGO_TARGET_WASM32_UNKNOWN_UNKNOWN_RUSTFLAGS="$target_rustflags"

wasm-pack build --target web --release --no-opt --no-pack --out-dir www/pkg --out-name heatplan . \
  -- --config "profile.release.package.heatplan.opt-level=${HEATPLAN_OPT_LEVEL:-3}"
rm -f www/pkg/.gitignore

wasm=www/pkg/heatplan_bg.wasm
raw_cargo="${CARGO_TARGET_DIR:-target}/wasm32-unknown-unknown/release/heatplan.wasm"
if command -v wasm-opt >/dev/null 2>&1 && [ "${WASM_OPT:-1}" != 0 ]; then
  ver=$(awk '/^name = "wasm-bindgen"$/{getline; gsub(/[^0-9.]/, ""); print; exit}' Cargo.lock)
  bindgen=$(ls -d "$HOME"/.cache/.wasm-pack/wasm-bindgen-cargo-install-"$ver"*/wasm-bindgen 2>/dev/null | head -1 || true)
  [ -z "$bindgen" ] && command -v wasm-bindgen >/dev/null 2>&1 && [ "$(wasm-bindgen --version | awk '{print $2}')" = "$ver" ] && bindgen=$(command -v wasm-bindgen)
  if [ -n "$bindgen" ]; then
    tmp=$(mktemp -d)
    if wasm-opt -O3 --enable-simd --enable-bulk-memory --enable-mutable-globals --enable-sign-ext \
         --enable-nontrapping-float-to-int --enable-reference-types --enable-multivalue \
         "$raw_cargo" -o "$tmp/opt.wasm" \
       && "$bindgen" --target web --out-dir "$tmp/pkg" --out-name heatplan "$tmp/opt.wasm" \
       && node scripts/smoke-wasm.mjs "$tmp/pkg"; then
      cp "$tmp/pkg/heatplan_bg.wasm" "$tmp/pkg/heatplan.js" "$tmp/pkg/heatplan.d.ts" "$tmp/pkg/heatplan_bg.wasm.d.ts" www/pkg/
      echo "build-web: optimised with $(wasm-opt --version)"
    else
      echo "build-web: wasm-opt pass failed; keeping wasm-pack's unoptimised module"
    fi
    rm -rf "$tmp"
  else
    echo "build-web: no wasm-bindgen $ver found for the wasm-opt pass; keeping the unoptimised module"
  fi
fi
node scripts/smoke-wasm.mjs www/pkg
# The Gaussian-diffusion baseline's weights, fetched by the page when that field is chosen.
cp pretrained/gaussian.bpk www/pkg/gaussian.bpk
raw=$(stat -c %s "$wasm")
gz=$(gzip -9 -c "$wasm" | wc -c)
awk -v f="$wasm" -v r="$raw" -v g="$gz" 'BEGIN { printf "build-web: %s %d bytes (%.2f MB), gzipped %d bytes (%.2f MB)\n", f, r, r / 1048576, g, g / 1048576 }'
