#!/bin/sh
# Regenerates the README pictures from sample_data/ with the tool itself:
#   docs/curve.png           the picture of one valid traction curve
#                            (OUT/<night>/<run>/curves/<seq>.png, with the 0-3 % inset)
#   docs/curve-rejected.png  the picture of a rejected curve (reasons in words)
#   docs/report.png          a screenshot of the campaign report (OUT/report/index.html),
#                            taken with headless Chromium (Debian package "chromium")
#   docs/kmz-legend.png      the legend packed in campaign.kmz (files/legend.png)
#   docs/foxglove-layout.json is not a picture: see trispec.reports.mcap_export.
# Usage: sh docs/make_images.sh   (from the repository root; writes only into docs/)
set -eu
OUT=$(mktemp -d)
trap 'rm -rf "$OUT"' EXIT
TP=trispec-process
[ -x .venv/bin/trispec-process ] && TP=.venv/bin/trispec-process
"$TP" run sample_data/campaign -o "$OUT/out" -q --skip clips,mcap
cp "$OUT/out/2008-10-14_hoekselijn/225815/curves/0002.png" docs/curve.png
cp "$OUT/out/2008-11-04_zeeuwselijn/234330/curves/0002.png" docs/curve-rejected.png
unzip -p "$OUT/out/campaign.kmz" files/legend.png > docs/kmz-legend.png
chromium --headless --no-sandbox --disable-gpu --disable-quic --no-first-run \
  --disable-background-networking --disable-component-update --disable-sync \
  --user-data-dir="$OUT/chromium" --hide-scrollbars --window-size=1400,2000 \
  --screenshot="$OUT/report.png" "file://$OUT/out/report/index.html" 2>/dev/null
cp "$OUT/report.png" docs/report.png
