# Decoder, position-packet parser and revolution assembly on arbitrary bytes. A short run is the `fuzz` label's
# job in CI; a long run: build-fuzz-lidar/bin/vlp16_decoder_fuzz -max_total_time=3600 -max_len=16384 CORPUS_DIR
kart_add_fuzzer(NAME vlp16_decoder_fuzz SOURCES vlp16_decoder_fuzz.cpp LIBS kart_lidar)
# A 20 s smoke run under ctest's `fuzz` label (ctest --test-dir <fuzz build> -L fuzz).
enable_testing()
add_test(NAME vlp16_decoder_fuzz_smoke COMMAND vlp16_decoder_fuzz -max_total_time=20 -max_len=16384 -seed=1)
set_tests_properties(vlp16_decoder_fuzz_smoke PROPERTIES LABELS fuzz TIMEOUT 120)
