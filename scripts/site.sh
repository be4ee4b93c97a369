#!/usr/bin/env bash
# A self-contained static folder of the demo for any static host: target/site/ holds the page
# (index.html), the iframe page (embed.html), the <heat-planner> element, js/, css/ and the
# built pkg/ (the wasm and the Gaussian baseline's weights), nothing else (no node_modules, no
# type declarations). Every path in it is relative: copy the folder anywhere, under any base path;
# the host must send .wasm as application/wasm. Run `make wasm` first (`make site` does).
set -euo pipefail
cd "$(dirname "$0")/.."

site=target/site
for f in heatplan.js heatplan_bg.wasm gaussian.bpk; do
  [ -f "www/pkg/$f" ] || { echo "site: www/pkg/$f is missing; run make wasm first" >&2; exit 1; }
done
rm -rf "$site"
mkdir -p "$site/pkg"
cp www/index.html www/embed.html www/heat-planner.js "$site/"
cp -r www/js www/css "$site/"
cp www/pkg/heatplan.js www/pkg/heatplan_bg.wasm www/pkg/gaussian.bpk "$site/pkg/"

# Every relative reference of the pages and modules must be in the folder.
node --input-type=module -e '
  import fs from "node:fs"; import path from "node:path";
  const root = process.argv[1]; let bad = 0;
  const walk = (d) => fs.readdirSync(d, { withFileTypes: true }).flatMap((e) => e.isDirectory() ? walk(path.join(d, e.name)) : [path.join(d, e.name)]);
  for (const p of walk(root)) {
    if (!/\.(html|js|css)$/.test(p)) continue;
    const src = fs.readFileSync(p, "utf8");
    const refs = [...src.matchAll(/(?:\b(?:src|href)=["\x27]|from\s+["\x27]|import\s*\(\s*["\x27]|new URL\(\s*["\x27]|url\(\s*["\x27]?)([^"\x27)\s]+)/g)].map((m) => m[1]);
    for (const r of refs) {
      if (/^(?:[a-z]+:|#|\/\/|\$\{)/i.test(r) || r === "") continue;
      const t = path.join(path.dirname(p), r.split(/[?#]/)[0]);
      if (!fs.existsSync(t)) { console.error(`site: ${path.relative(root, p)} refers to ${r}, which is not in the folder`); bad++; }
    }
  }
  process.exit(bad ? 1 : 0);
' "$site"
echo "site: $site ($(find "$site" -type f | wc -l) files, $(du -sb "$site" | awk '{print $1}') bytes); copy it to any static host"
