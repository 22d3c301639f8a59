#!/usr/bin/env bash
# The `fuzz` label: builds the libFuzzer targets with clang (ASan + UBSan) in their own build folder, seeds each
# corpus from the shared captures, tracks and the project's own profiles, and runs every target for SECONDS.
# Every module is configured (the message conversions need the DDS types; KART_ONLY_MODULES is cleared in case an
# earlier configure of the same folder set it); only the fuzz targets are built.
# A crash, leak or sanitizer report fails the test. Exit 77 (skip) when clang or libFuzzer is missing.
# A long run by hand: tests/fuzz/run_fuzz.sh . build/fuzz 3600
set -euo pipefail
src=$(cd "${1:?source dir}" && pwd)
build=${2:?build dir}
seconds=${3:-20}
data=${KART_DATA_DIR:-$src/../shared/data}
# shellcheck source=../support/skip.sh
source "$src/tests/support/skip.sh"

if ! command -v clang++ >/dev/null 2>&1; then
  kart_skip fuzz_smoke "clang++ is not installed (Debian: clang, libclang-rt-14-dev)"
fi
probe=$(mktemp -d)
echo 'extern "C" int LLVMFuzzerTestOneInput(const unsigned char*, unsigned long) { return 0; }' > "$probe/p.cpp"
if ! clang++ -fsanitize=fuzzer,address,undefined "$probe/p.cpp" -o "$probe/p" 2>/dev/null; then
  rm -rf "$probe"; kart_skip fuzz_smoke "clang cannot link libFuzzer with sanitizers (Debian: libclang-rt-14-dev)"
fi
rm -rf "$probe"

cmake -S "$src" -B "$build" -G Ninja -DCMAKE_BUILD_TYPE=RelWithDebInfo -DCMAKE_C_COMPILER=clang \
  -DCMAKE_CXX_COMPILER=clang++ -DKART_BUILD_FUZZERS=ON -DKART_ONLY_MODULES="" \
  -DKART_BUILD_TESTS=OFF -DKART_BUILD_BENCHMARKS=OFF >/dev/null
targets=(vlp16_decoder_fuzz can_codec_fuzz sim_track_loader_fuzz sim_config_fuzz convert_fuzz)
cmake --build "$build" -j "$(nproc)" --target "${targets[@]}"

corpus="$build/corpus"
# The conversions' corpus starts empty: libFuzzer finds the CDR layouts of these small messages by itself.
mkdir -p "$corpus"/{vlp16,can,tracks,config,dds}
if [ -d "$data/vlp16" ]; then
  cp "$data/vlp16/einride-packet.bin" "$corpus/vlp16/" 2>/dev/null || true
  # A few whole packets of the recording, one per seed file.
  for i in 0 1 500 999; do
    dd if="$data/vlp16/einride-recording.bin" of="$corpus/vlp16/rec-$i.bin" bs=1206 skip=$i count=1 status=none || true
  done
else
  echo "note: $data/vlp16 is absent: the VLP-16 corpus starts empty"
fi
[ -d "$data/tracks" ] && find "$data/tracks" -name '*.csv' -o -name '*.yaml' | while read -r f; do
  cp "$f" "$corpus/tracks/"; done
cp "$src/profiles/can/kart.dbc" "$corpus/can/"
cp "$src"/profiles/kart/*.yaml "$corpus/config/"

run() {
  local target=$1 dir=$2
  echo "== $target for ${seconds}s (corpus $dir)"
  "$build/bin/$target" -max_total_time="$seconds" -max_len=16384 -timeout=10 -rss_limit_mb=4096 \
    -artifact_prefix="$build/$target-" "$dir" 2>&1 | tail -n 3
  return "${PIPESTATUS[0]}"
}
status=0
run vlp16_decoder_fuzz "$corpus/vlp16" || status=1
run can_codec_fuzz "$corpus/can" || status=1
run sim_track_loader_fuzz "$corpus/tracks" || status=1
run sim_config_fuzz "$corpus/config" || status=1
run convert_fuzz "$corpus/dds" || status=1
if [ $status -ne 0 ]; then echo "FAIL: a fuzzer found a problem; the input is in $build/*-crash-*"; exit 1; fi
echo "PASS: ${#targets[@]} fuzzers ran ${seconds}s each without a finding"
