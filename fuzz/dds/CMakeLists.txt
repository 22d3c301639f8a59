# The from_msg conversions (src/participants/framework/convert.hpp) on samples deserialised from arbitrary CDR
# bytes, the way Fast DDS hands them to a reader. A long run: build/fuzz/bin/convert_fuzz -max_total_time=3600 DIR
kart_add_fuzzer(NAME convert_fuzz SOURCES convert_fuzz.cpp LIBS kart_dds)
