#!/usr/bin/env bash
# Rebuilds the committed three.js bundle (three.bundle.js) and its licence (three-LICENSE)
# from the npm registry: the pinned three, bundled and minified by the pinned esbuild, only
# the names three-entry.js exports. `cargo build` never runs this; the bundle is committed.
set -euo pipefail
here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
THREE_VERSION=0.187.0
ESBUILD_VERSION=0.28.2
work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
cd "$work"
npm init -y > /dev/null
npm install --no-audit --no-fund --save-exact "three@$THREE_VERSION" "esbuild@$ESBUILD_VERSION" > /dev/null
cp "$here/three-entry.js" entry.js
npx esbuild entry.js --bundle --minify --format=esm --legal-comments=none \
    --banner:js="/* three.js $THREE_VERSION (MIT, see three-LICENSE), https://threejs.org */" \
    --outfile="$here/three.bundle.js"
cp node_modules/three/LICENSE "$here/three-LICENSE"
echo "three.bundle.js: three $THREE_VERSION, $(wc -c < "$here/three.bundle.js") bytes"
