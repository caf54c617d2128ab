#!/usr/bin/env bash
# Renders pictures like the paper's Figures 1, 2, 6, 7, 9, 10 and 11 into build/figures/ from
# the SHREC'07 data, through the CLI and a server of its own (memory store, free port):
#   fig1-fuzzy-sum.png      the sum of fuzzy geodesics over an octopus's 8 tips (Figure 1)
#   fig2-sigma-*.png        one fuzzy geodesic at sigma = 0.05%, 5%, 500% of the diameter (Fig. 2)
#   fig6-octopus-top16.png  the first 16 permutations of octopus 122 -> 124 by ICD (Figure 6)
#   fig7-*.png, fig9-*.png  the first two permutations for humans, ants and hands (Figs. 7, 9)
#   fig10-*.png, fig11-*.png  beam search, armadillo and fourleg (Figures 10, 11)
# The images derive from licensed meshes: keep them out of the repository.
# Needs a build (scripts/build.sh); installs f3d, xvfb and imagemagick when missing.
set -euo pipefail
cd "$(dirname "$0")/.."
build=${BUILD_DIR:-build}
data=${FUZZYGEO_DATA:-$(cd .. && pwd)/shared/data}
d=$data/shrec07
out=$build/figures
mkdir -p "$out/ply"
need=()
for p in f3d xvfb xauth imagemagick; do dpkg -s "$p" >/dev/null 2>&1 || need+=("$p"); done
if ((${#need[@]})); then apt-get update -qq && apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null; fi

log=$(mktemp)
"$build/server/fuzzygeo-server" --listen 127.0.0.1:0 --store memory >"$log" 2>/dev/null &
server=$!
trap 'kill $server 2>/dev/null || true; rm -f "$log"' EXIT
for _ in $(seq 100); do grep -q "listening on" "$log" && break; sleep 0.1; done
addr=$(sed -n 's/^listening on //p' "$log")
cli() { "$build/client/fuzzygeo" --server "$addr" "$@"; }
rows() {  # mesh-id row... -> comma-separated vertex ids of those landmark rows
  local id=$1; shift
  local ids=()
  for r in "$@"; do ids+=("$(sed -n "$((r + 1))p" "$d/gt/$id.vts" | awk '{print $1}')"); done
  local IFS=,; echo "${ids[*]}"
}
render() {  # ply png width height [f3d options]
  local ply=$1 png=$2 w=$3 h=$4; shift 4
  xvfb-run -a f3d --output="$png" --resolution="$w,$h" --scalars --comp=-2 "$@" "$ply" >/dev/null 2>&1
}

tips=(2 4 6 8 10 12 14 16)
oct=$(rows 122 "${tips[@]}")
cli fuzzy "$d/meshes/122.off" --sum --points "$oct" --out "$out/ply/fig1.ply" >/dev/null
render "$out/ply/fig1.ply" "$out/fig1-fuzzy-sum.png" 600 500 --up=+Y --camera-elevation-angle=60 --camera-view-angle=18

for s in 0.0005 0.05 5; do
  cli fuzzy "$d/meshes/122.off" --pair "$(rows 122 2 10)" --sigma-fraction "$s" \
    --out "$out/ply/fig2-$s.ply" >/dev/null
  render "$out/ply/fig2-$s.ply" "$out/fig2-sigma-$s.png" 400 400 --up=+Y --camera-elevation-angle=60 --camera-view-angle=18
done

manifest_rows() {  # manifest field -> space-separated landmark rows
  python3 -c "import json,sys; print(' '.join(map(str, json.load(open(sys.argv[1]))[sys.argv[2]])))" \
    "$d/manifests/$1.json" "$2"
}
pair_pictures() {  # name a b count "rows"
  local name=$1 a=$2 b=$3 count=$4
  local prow
  IFS=' ' read -r -a prow <<<"$5"
  local pa pb
  pa=$(rows "$a" "${prow[@]}")
  pb=$(rows "$b" "${prow[@]}")
  local files=()
  for k in $(seq 1 "$count"); do
    cli rank "$d/meshes/$a.off" "$d/meshes/$b.off" --src-points "$pa" --dst-points "$pb" \
      --top "$count" --picture "$out/ply/$name-$k.ply" --picture-result "$k" >/dev/null
    render "$out/ply/$name-$k.ply" "$out/ply/$name-$k.png" 600 300 --up=+Y --camera-view-angle=14
    files+=("$out/ply/$name-$k.png")
  done
  montage "${files[@]}" -tile 4x -geometry +2+2 -background '#333' "$out/$name.png"
}
pair_pictures fig6-octopus-top16 122 124 16 "${tips[*]}"
pair_pictures fig7-human 1 2 2 "$(manifest_rows human-extremities points)"
pair_pictures fig7-ant 81 82 2 "$(manifest_rows ant-extremities points)"
pair_pictures fig9-hand 181 182 2 "$(manifest_rows hand-tips points)"

beam_picture() {  # name manifest a b
  local name=$1 manifest=$2 a=$3 b=$4
  local srow drow
  IFS=' ' read -r -a srow <<<"$(manifest_rows "$manifest" points)"
  IFS=' ' read -r -a drow <<<"$(manifest_rows "$manifest" target_points)"
  cli beam "$d/meshes/$a.off" "$d/meshes/$b.off" --src-points "$(rows "$a" "${srow[@]}")" \
    --dst-points "$(rows "$b" "${drow[@]}")" --top 1 --picture "$out/ply/$name.ply" >/dev/null
  render "$out/ply/$name.ply" "$out/$name.png" 800 400 --up=+Y --camera-view-angle=14
}
beam_picture fig10-armadillo armadillo-beam 281 282
beam_picture fig11-fourleg fourleg-beam 381 382
ls -1 "$out"/*.png
