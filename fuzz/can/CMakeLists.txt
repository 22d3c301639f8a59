kart_add_fuzzer(NAME can_codec_fuzz SOURCES can_codec_fuzz.cpp LIBS kart_can)
target_compile_definitions(can_codec_fuzz PRIVATE KART_FUZZ_DBC="${CMAKE_SOURCE_DIR}/profiles/can/kart.dbc")
