#!/usr/bin/env bash
# Vendors uPlot's release files into src/report/vendor from the npm
# registry, checked against the registry's SHA-1 of the tarball, and
# records the version. The report then needs a rebuild (include_str!).
#   scripts/update-uplot.sh [VERSION]   (default: the registry's latest)
set -euo pipefail
cd "$(dirname "$0")/.."
meta=$(curl -fsS https://registry.npmjs.org/uplot)
version=${1:-$(python3 -c 'import json,sys; print(json.load(sys.stdin)["dist-tags"]["latest"])' <<<"$meta")}
read -r url sha1 < <(python3 -c 'import json,sys; d=json.load(sys.stdin)["versions"][sys.argv[1]]["dist"]; print(d["tarball"], d["shasum"])' "$version" <<<"$meta")
tmp=$(mktemp -d)
trap 'rm -rf "$tmp"' EXIT
curl -fsS "$url" -o "$tmp/uplot.tgz"
echo "$sha1  $tmp/uplot.tgz" | sha1sum -c --quiet
tar xzf "$tmp/uplot.tgz" -C "$tmp"
out=src/report/vendor
cp "$tmp/package/dist/uPlot.iife.min.js" "$tmp/package/dist/uPlot.min.css" "$out/"
cp "$tmp/package/LICENSE" "$out/uPlot-LICENSE"
echo "uplot $version sha1 $sha1" > "$out/VERSION"
echo "vendored uPlot $version into $out"
