#!/usr/bin/env bash
# The npm package: the <heat-planner> element, its modules and the wasm, assembled from the files
# that `make wasm` and www/ already have into target/npm/heatplan/, then `npm pack` into
# target/npm/heatplan-<version>.tgz (the version is the crate's, from Cargo.toml). Prints the
# tarball's size. Run `make wasm` first (`make pack` does).
#
# Layout (the same relative paths as www/, so every `new URL('...', import.meta.url)` of the
# modules resolves in the package as it does on the page, and bundlers copy the assets):
#   heat-planner.js, heat-planner.d.ts   the element (package entry ".")
#   js/*.js                              its modules and the workers (not the page's own app.js,
#                                        address.js and files.js)
#   css/teach.css                        the teaching views' styles (the view attribute)
#   pkg/heatplan.js, .d.ts, _bg.wasm     wasm-pack's output (entry "./wasm"); the learned U-net's
#                                        weights are embedded in the wasm
#   pkg/gaussian.bpk                     the Gaussian-diffusion baseline's weights, fetched by
#                                        js/wasm.js the first time field="learned-gaussian" is chosen
#   README.md, package.json              from scripts/npm/
set -euo pipefail
cd "$(dirname "$0")/.."

command -v npm >/dev/null 2>&1 || { echo "pack: npm is needed (scripts/setup-web.sh --browser installs it)" >&2; exit 1; }
version=$(awk -F'"' '/^version = /{print $2; exit}' Cargo.toml)
out=target/npm
stage=$out/heatplan
for f in heatplan.js heatplan.d.ts heatplan_bg.wasm heatplan_bg.wasm.d.ts gaussian.bpk; do
  [ -f "www/pkg/$f" ] || { echo "pack: www/pkg/$f is missing; run make wasm first" >&2; exit 1; }
done

rm -rf "$stage"
mkdir -p "$stage/js" "$stage/pkg" "$stage/css"
cp www/css/teach.css "$stage/css/"
cp www/heat-planner.js scripts/npm/heat-planner.d.ts scripts/npm/README.md "$stage/"
for f in www/js/*.js; do
  case "$(basename "$f")" in app.js | address.js | files.js) ;; *) cp "$f" "$stage/js/" ;; esac
done
cp www/pkg/heatplan.js www/pkg/heatplan.d.ts www/pkg/heatplan_bg.wasm www/pkg/heatplan_bg.wasm.d.ts \
  www/pkg/gaussian.bpk "$stage/pkg/"
sed "s/\"version\": \"0.0.0-cargo\"/\"version\": \"$version\"/" scripts/npm/package.json >"$stage/package.json"
grep -q "\"version\": \"$version\"" "$stage/package.json" || { echo "pack: could not set the version" >&2; exit 1; }

# Every module the element imports must be in the package (a missing one would only show in a
# consumer's build).
node --input-type=module -e '
  import fs from "node:fs"; import path from "node:path";
  const root = process.argv[1]; const seen = new Set(); const todo = ["heat-planner.js", "js/worker.js"];
  while (todo.length) {
    const f = todo.pop(); if (seen.has(f)) continue; seen.add(f);
    const p = path.join(root, f);
    if (!fs.existsSync(p)) { console.error(`pack: ${f} is imported but not in the package`); process.exit(1); }
    if (!f.endsWith(".js")) continue;
    const src = fs.readFileSync(p, "utf8");
    for (const m of src.matchAll(/(?:from\s+|import\s*\(\s*|new URL\(\s*)["\x27](\.{1,2}\/[^"\x27]+)["\x27]/g))
      todo.push(path.normalize(path.join(path.dirname(f), m[1])));
  }
' "$stage"

# The README and the types name every attribute the element reads.
node --input-type=module -e '
  import fs from "node:fs";
  const [el, readme, dts] = process.argv.slice(1).map((f) => fs.readFileSync(f, "utf8"));
  const attrs = new Set([...el.matchAll(/(?:getAttribute|hasAttribute)\(\s*["\x27]([a-z-]+)["\x27]/g)].map((m) => m[1]));
  for (const m of el.matchAll(/observedAttributes\(\)\s*\{\s*return\s*\[([^\]]*)\]/g)) for (const a of m[1].matchAll(/[a-z-]+/g)) attrs.add(a[0]);
  const missing = [...attrs].filter((a) => !readme.includes("| `" + a + "` |") || !new RegExp(`\\b${a}\\?:`).test(dts));
  if (!attrs.size || missing.length) { console.error(`pack: attributes missing from scripts/npm/README.md or heat-planner.d.ts: ${missing.join(", ") || "(none found)"}`); process.exit(1); }
' www/heat-planner.js scripts/npm/README.md scripts/npm/heat-planner.d.ts

rm -f "$out"/heatplan-*.tgz
tgz=$( (cd "$out" && npm pack ./heatplan --pack-destination . --silent) | tail -1)
tgz="$out/$tgz"
bytes=$(stat -c %s "$tgz")
unpacked=$(du -sb "$stage" | awk '{print $1}')
files=$(tar -tzf "$tgz" | wc -l)
awk -v f="$tgz" -v b="$bytes" -v u="$unpacked" -v n="$files" 'BEGIN {
  printf "pack: %s %d bytes (%.2f MB), %d files, %d bytes unpacked\n", f, b, b / 1048576, n, u }'
# What the size is made of (compressed alone, as the tarball compresses them).
for f in pkg/heatplan_bg.wasm pkg/gaussian.bpk; do
  gz=$(gzip -9 -c "$stage/$f" | wc -c)
  echo "pack:   $f $(stat -c %s "$stage/$f") bytes, $gz gzipped"
done
