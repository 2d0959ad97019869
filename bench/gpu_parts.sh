#!/usr/bin/env bash
# Packs the GPU host's wheels (warp-lang, mujoco 4, mujoco-warp, metaworld, gymnasium) into three
# parts that fit the device tool's 64 MiB per call next to what each call of gpu_session.sh carries:
#   bash bench/gpu_parts.sh        # writes .gpu/p1 .gpu/p2 .gpu/p3 and .gpu/gpu (the install script)
# It stages with ../shared/gpu/stage, then drops warp's CPU compiler (warp-clang.so, 67 MB: the GPU
# host runs Warp on CUDA only) and its examples, which brings four parts down to three.
set -euo pipefail
cd "$(dirname "$0")/.."
tmp=$(mktemp -d); trap 'rm -rf "$tmp"' EXIT
bash ../shared/gpu/stage "$tmp/stage" >&2
cat "$tmp"/stage/p*/part.* | tar -C "$tmp" -xf - --wildcards '*.whl'
( mkdir "$tmp/wl" && cd "$tmp/wl" && unzip -q "$tmp"/warp_lang-*.whl && rm -rf warp/bin/warp-clang.so warp/examples &&
  grep -v 'warp/bin/warp-clang.so\|warp/examples/' warp_lang-*.dist-info/RECORD > R && mv R warp_lang-*.dist-info/RECORD &&
  w=$(ls "$tmp"/warp_lang-*.whl) && rm "$w" && zip -q -9 -r "$w" . )
( cd "$tmp" && tar cf all.tar ./*.whl )
rm -rf .gpu && mkdir -p .gpu/p1 .gpu/p2 .gpu/p3 && cp -r ../shared/gpu .gpu/gpu
head -c 54000000 "$tmp/all.tar" > .gpu/p1/part.000
tail -c +54000001 "$tmp/all.tar" | head -c 63000000 > .gpu/p2/part.001
tail -c +117000001 "$tmp/all.tar" > .gpu/p3/part.002
printf 'parts 3\nsha256 %s\n' "$(sha256sum "$tmp/all.tar" | cut -d' ' -f1)" > .gpu/p1/MANIFEST
(cd "$tmp" && ls ./*.whl | sed 's|^\./||') > .gpu/p1/WHEELS
du -b .gpu/p*/part.* >&2
