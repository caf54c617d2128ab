#!/usr/bin/env bash
# Renders the real-data feature-detection figures of issue 4 into build/figures/: per SHREC'07
# mesh the HKS field at t = 1 / lambda_2 (viridis), ground-truth extremities as white disks of
# the 5% hit radius and the detected feature points as red dots, and one contact sheet per
# category (features-<category>.png). The images derive from licensed meshes: keep them out of
# the repository. Needs a build, f3d, xvfb-run and ImageMagick's montage
# (apt-get install f3d xvfb xauth imagemagick). On shared machines run it under the build lock:
#   flock /tmp/fuzzygeo-build.lock scripts/feature_figures.sh
set -euo pipefail
cd "$(dirname "$0")/.."
out=${BUILD_DIR:-build}/figures
mkdir -p "$out/ply" "$out/png"
"${BUILD_DIR:-build}/bench/features_shrec07" --per_mesh --ply_dir="$out/ply" | tee "$out/features_shrec07.md"
render() {  # id up-axis camera-elevation
  xvfb-run -a f3d --output="$out/png/$1.png" --resolution=400,400 --scalars --comp=-2 \
    --up="$2" --camera-elevation-angle="$3" "$out/ply/$1_tf1.ply" >/dev/null 2>&1
}
sheet() {  # category ids...
  local name=$1; shift
  local files=()
  for id in "$@"; do files+=(-label "$id" "$out/png/$id.png"); done
  montage "${files[@]}" -font DejaVu-Sans -tile 5x -geometry +2+2 -background '#333' -fill white \
    "$out/features-$name.png"
}
octopus=(121 122 123 124 126 127 128 129 130 131 132 133 134 135 136 137 138 139 140)
human=($(seq 1 20))
ant=($(seq 81 100))
for id in "${octopus[@]}"; do render "$id" +Y 35; done
for id in "${human[@]}"; do render "$id" +Z 0; done
for id in "${ant[@]}"; do render "$id" +Y 0; done
sheet octopus "${octopus[@]}"
sheet human "${human[@]}"
sheet ant "${ant[@]}"
ls -1 "$out"/features-*.png
