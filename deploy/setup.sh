#!/usr/bin/env bash
# Installs what the engine needs from the system and is idempotent: fonts for
# CJK and Arabic words (the repo embeds Latin, Arabic and small CJK subsets;
# the full CJK fonts come from Debian), and tesseract with the five scripts'
# language packs (`mst eval` reads results back with it), and lavapipe (a
# software Vulkan adapter the wgpu renderer is tested on). Nothing is
# fetched at run time.
set -euo pipefail

need=()
[ -f /usr/share/fonts/opentype/noto/NotoSansCJK-Bold.ttc ] || need+=(fonts-noto-cjk)
[ -f /usr/share/fonts/truetype/noto/NotoSansArabic-Bold.ttf ] || need+=(fonts-noto-core)
[ -d /usr/share/fonts/truetype/nanum ] || need+=(fonts-nanum)
command -v fc-list >/dev/null || need+=(fontconfig)
command -v tesseract >/dev/null || need+=(tesseract-ocr)
# The wgpu renderer's tests run on lavapipe, Mesa's software Vulkan.
[ -f /usr/share/vulkan/icd.d/lvp_icd.x86_64.json ] || need+=(mesa-vulkan-drivers)
ldconfig -p 2>/dev/null | grep -q 'libvulkan.so.1 ' || need+=(libvulkan1)
tessdata=/usr/share/tesseract-ocr/5/tessdata
for lang in eng chi_sim jpn kor ara; do
  [ -f "$tessdata/$lang.traineddata" ] || need+=("tesseract-ocr-${lang//_/-}")
done

if [ ${#need[@]} -gt 0 ]; then
  echo "setup: installing ${need[*]}"
  SUDO=""; [ "$(id -u)" -eq 0 ] || SUDO="sudo"
  $SUDO apt-get update -qq
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -qq --no-install-recommends "${need[@]}" >/dev/null
fi
echo "setup: system fonts, tesseract and lavapipe ready"
